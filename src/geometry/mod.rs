//! Geometry of a scene: where grains and plate bumps are, before any physics.

pub mod heap;
pub mod plate;
pub mod plate_floor;

/// A sphere: centre (x, y, z) and radius, in d.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sphere {
    pub centre: [f64; 3],
    pub radius: f64,
}

/// Mass of a grain of radius `radius` (f32, as logged) and density `density`, in m: rho 4/3 pi r^3,
/// computed the same way from a run and from its log, so that both analyse identical frames.
pub fn grain_mass(density: f64, radius: f32) -> f32 {
    (density * 4.0 / 3.0 * std::f64::consts::PI * (radius as f64).powi(3)) as f32
}
