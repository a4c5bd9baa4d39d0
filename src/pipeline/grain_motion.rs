//! A simulation's motion as the relays carry it (`prepare::relay`, `run_relay`): each grain's
//! radius, pose (centre and orientation), velocity v and spin w, rapier's own f32 values, in d,
//! sqrt(g d), sqrt(g/d); the time t, the steps, the phase and the watchdog's state.

use super::simulation::Simulation;
use super::watchdog::WatchdogState;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// What a relay keeps of a simulation (the fields in this order, which the relays' files hold).
#[derive(Serialize, Deserialize)]
pub struct SimMotion {
    /// The simulation's time t (sqrt(d/g)), steps and phase (`Simulation::t`, `steps`, `driven`).
    pub t: f64,
    pub steps: u64,
    pub driven: bool,
    pub watchdog: WatchdogState,
    /// Each grain's radius, in d.
    pub radii: Vec<f32>,
    pub grains: Vec<GrainMotion>,
}

impl SimMotion {
    pub fn of(sim: &Simulation) -> SimMotion {
        SimMotion {
            t: sim.t,
            steps: sim.steps,
            driven: sim.driven,
            watchdog: sim.watchdog.state(),
            radii: sim.scene.grains.iter().map(|g| g.radius).collect(),
            grains: of(sim),
        }
    }

    /// The first grain of `sim` (built from these radii) whose radius is not the relayed one.
    pub fn radius_mismatch(&self, sim: &Simulation) -> Option<String> {
        if self.radii.len() != sim.scene.grains.len() {
            return Some(format!(
                "it holds {} grains' radii; the rebuilt scene has {} grains",
                self.radii.len(),
                sim.scene.grains.len()
            ));
        }
        let i = (0..self.radii.len()).find(|&i| sim.scene.grains[i].radius != self.radii[i])?;
        Some(format!(
            "grain {i} has radius {} d; rebuilt, {} d",
            self.radii[i], sim.scene.grains[i].radius
        ))
    }

    /// Puts this motion into `sim` (the grains in the scene's order, t, steps, phase, watchdog).
    pub fn restore(&self, sim: &mut Simulation) {
        set(sim, &self.grains);
        sim.t = self.t;
        sim.steps = self.steps;
        sim.driven = self.driven;
        sim.watchdog.restore(&self.watchdog);
    }
}

/// One grain's pose, v and w.
pub type GrainMotion = (Pose, Vector, AngVector);

/// Every grain's motion, in the scene's order.
pub fn of(sim: &Simulation) -> Vec<GrainMotion> {
    let bodies = &sim.scene.world.bodies;
    sim.scene
        .grains
        .iter()
        .map(|g| {
            let rb = &bodies[g.body];
            (*rb.position(), rb.linvel(), rb.angvel())
        })
        .collect()
}

/// Gives every grain of `sim` its motion from `motions` (the scene's order).
pub fn set(sim: &mut Simulation, motions: &[GrainMotion]) {
    for (g, (pose, v, w)) in sim.scene.grains.iter().zip(motions) {
        let rb = &mut sim.scene.world.bodies[g.body];
        rb.set_position(*pose, true);
        rb.set_linvel(*v, true);
        rb.set_angvel(*w, true);
    }
}

/// The motions as rows for tools and tests: centre (3), orientation quaternion (x, y, z, w),
/// v (3) and w (3).
pub fn rows(motions: &[GrainMotion]) -> Vec<[f32; 13]> {
    motions
        .iter()
        .map(|(p, v, w)| {
            let (c, q) = (p.translation, p.rotation);
            [
                c.x, c.y, c.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z,
            ]
        })
        .collect()
}
