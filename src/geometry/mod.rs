//! Geometry of a scene: where grains and plate bumps are, before any physics.

pub mod heap;
pub mod plate;

/// A sphere: centre (x, y, z) and radius, in d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub centre: [f64; 3],
    pub radius: f64,
}
