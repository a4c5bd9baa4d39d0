//! Fast impacts: one grain shot at a target at a given speed and time step.

use super::cases::wall_us;
use super::scenarios::base;
use crate::analysis::overlap::Overlaps;
use crate::dynamics::scene::Scene;
use crate::geometry::Sphere;
use crate::pipeline::simulation::{SimError, Simulation};
use crate::scenario::{Heap, Plate};
use rapier3d::prelude::*;
use std::time::Instant;

/// What a fast grain hits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The smooth plate (e_n = grain/plate).
    Smooth,
    /// The top of a bump of a lambda = 1 plate.
    Bump,
    /// The top of a settled heap of this many grains.
    Heap(u64),
}

/// A grain thrown straight down.
#[derive(Debug, Clone)]
pub struct Impact {
    pub error: Option<SimError>,
    /// Outgoing over incoming normal speed (plate targets; gravity off), or NaN.
    pub restitution: f64,
    /// Deepest the projectile's centre went below the target's surface + its radius
    /// (plates: its overlap; heap: how far into the heap it went), in d.
    pub penetration: f64,
    /// Deepest overlaps during the impact, in d.
    pub overlap: Overlaps,
    /// Kinetic energy of the whole system after the impact over before.
    pub energy_ratio: f64,
    pub us_per_grain_step: f64,
}

/// Throws a grain of radius 0.5 at `speed` onto `target` with time step `dt` and `ccd`.
pub fn impact(target: Target, speed: f64, dt: f64, ccd: bool) -> Impact {
    let mut s = base("impact", 300);
    s.solver.dt = dt;
    s.solver.ccd = ccd;
    s.domain.lx = 60.0;
    s.domain.lz = 200.0;
    let r = 0.5;
    let (mut sim, surface, gravity) = match target {
        Target::Smooth | Target::Bump => {
            if target == Target::Smooth {
                s.plate = Plate::Smooth;
            }
            let probe = Scene::with_grains(&s, &[]);
            let ly = s.domain.ly;
            let (cx, cy, top) = probe
                .bumps
                .iter()
                .min_by(|a, b| {
                    let da = a.centre[0].powi(2) + (a.centre[1] - ly / 2.0).powi(2);
                    let db = b.centre[0].powi(2) + (b.centre[1] - ly / 2.0).powi(2);
                    da.total_cmp(&db)
                })
                .map(|b| (b.centre[0], b.centre[1], b.centre[2] + b.radius))
                .unwrap_or((0.0, ly / 2.0, 0.0));
            let g = Sphere {
                centre: [cx, cy, top + r + 0.3],
                radius: r,
            };
            let sim = Simulation::from_scene(&s, Scene::with_grains(&s, &[g]));
            (sim, top, Vector::ZERO)
        }
        Target::Heap(n) => {
            s.grains.heap = Heap::Count(n);
            s.domain.lx = 200.0; // room for a deflected projectile
            let mut heap = Simulation::new(&s);
            let _ = heap.settle(|_, _| {});
            let mut grains: Vec<Sphere> = heap
                .scene
                .grains
                .iter()
                .map(|g| {
                    let p = heap.scene.world.bodies[g.body].translation();
                    Sphere {
                        centre: [p.x as f64, p.y as f64, p.z as f64],
                        radius: g.radius as f64,
                    }
                })
                .collect();
            let ly = s.domain.ly;
            let surface = grains
                .iter()
                .filter(|g| g.centre[0].abs() < 1.5)
                .map(|g| g.centre[2] + g.radius)
                .fold(0.0, f64::max);
            grains.push(Sphere {
                centre: [0.0, ly / 2.0, surface + r + 0.3],
                radius: r,
            });
            let mut sim = Simulation::from_scene(&s, Scene::with_grains(&s, &grains));
            // Copy the settled velocities (small) so the heap starts at rest as settled.
            for (a, b) in sim.scene.grains.iter().zip(heap.scene.grains.iter()) {
                let v = heap.scene.world.bodies[b.body].linvel();
                sim.scene.world.bodies[a.body].set_linvel(v, true);
            }
            (sim, surface, Vector::new(0.0, 0.0, -1.0))
        }
    };
    let proj = *sim.scene.grains.last().expect("a projectile");
    sim.scene.world.bodies[proj.body].set_linvel(Vector::new(0.0, 0.0, -speed as Real), true);
    let ke0 = sim.frame().kinetic_energy_per_grain();
    sim.watchdog.set_reference(ke0);
    let mut out = Impact {
        error: None,
        restitution: f64::NAN,
        penetration: 0.0,
        overlap: Overlaps::default(),
        energy_ratio: f64::NAN,
        us_per_grain_step: 0.0,
    };
    let time = match target {
        Target::Heap(_) => 3.0,
        _ => 0.3 / speed + 1.0,
    };
    let steps = (time / dt).ceil() as u64;
    let t0 = Instant::now();
    for k in 1..=steps {
        sim.raw_step(gravity, None);
        let z = sim.scene.world.bodies[proj.body].translation().z as f64;
        out.penetration = out.penetration.max(surface + r - z);
        if let Err(e) = sim.check(k, k as f64 * dt) {
            out.error = Some(e);
            break;
        }
    }
    out.us_per_grain_step = wall_us(t0.elapsed().as_secs_f64(), steps, sim.n_grains());
    out.overlap = sim.watchdog.state.peaks;
    if gravity == Vector::ZERO {
        out.restitution = sim.scene.world.bodies[proj.body].linvel().z as f64 / speed;
    }
    out.energy_ratio = sim.frame().kinetic_energy_per_grain() / ke0;
    out
}
