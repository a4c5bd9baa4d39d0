//! grainspread's side of `bench-basal`: the scenario's model and solver on the layer's data
//! file, stepped directly (no log), measured every step.
//!
//! The plate's force on the grains is the momentum balance of each step (as
//! `analysis::basal_friction`): F = (dP - J_walls)/dt + M g z_hat, lab frame, J_walls the x
//! walls' impulse on the grains (normal: they are frictionless), so that it is the force of the
//! plate's spheres and slab alone, as the peer's (the force on its plate atoms). A grain/plate contact is each
//! point of a grain/bump solver manifold with a normal impulse this step. Its |F_t| / (mu_p F_n)
//! is the ratio of its friction impulse to mu_p times its normal impulse in the step's last
//! substep (rapier keeps no total of the friction impulse; the cap applies per substep); it
//! slides when that friction is at the manifold's cap (the coefficient the hook left, mu_p or
//! the raised one). A pair is new when it bore no load the step before; the hook raised its cap
//! when the manifold's coefficient is above mu_p.

use super::stats::{Accum, Grain, Measure, PHASES, SLIDING};
use crate::dynamics::ColliderKind;
use crate::pipeline::start;
use crate::scenario::{Scenario, Start};
use rapier3d::prelude::*;
use std::collections::HashSet;
use std::path::Path;

/// Runs `s` (its drive, contacts and solver) from the data file for `periods` periods.
pub fn run(
    s: &Scenario,
    data: &Path,
    work: &Path,
    m: &Measure,
    periods: f64,
    mut tick: impl FnMut(f64),
) -> Result<Accum, String> {
    let mut s = s.clone();
    s.start = Start::LammpsData(data.display().to_string());
    let (mut sim, _) =
        start::simulation(&s, work, &Default::default()).map_err(|e| e.to_string())?;
    let mu_p = sim.scenario.contacts.grain_plate.mu_p;
    let dt = sim.scenario.solver.dt;
    sim.start_drive();
    let mut acc = Accum::default();
    let end = periods * m.period;
    let mut next_snap = 0usize;
    let snap_dt = m.period / PHASES as f64;
    let mut loaded: HashSet<(ColliderHandle, ColliderHandle)> = HashSet::new();
    let mut now: HashSet<(ColliderHandle, ColliderHandle)> = HashSet::new();
    let mut last_tick = 0.0;
    while sim.t < end - dt / 2.0 {
        if sim.t >= next_snap as f64 * snap_dt - dt / 2.0 {
            let t = next_snap as f64 * snap_dt;
            acc.snapshot(m, t, &grains(&sim.frame()));
            next_snap += 1;
        }
        let (p0, mass) = sim.lab_momentum();
        sim.step().map_err(|e| e.to_string())?;
        let (p1, _) = sim.lab_momentum();
        let t_mid = sim.t - dt / 2.0;
        let w = &sim.scene.world;
        now.clear();
        let mut wall_x = 0.0;
        for pair in w.narrow_phase.contact_pairs() {
            let (Some(c1), Some(c2)) = (
                w.colliders.get(pair.collider1),
                w.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let kinds = (
                ColliderKind::from_user_data(c1.user_data),
                ColliderKind::from_user_data(c2.user_data),
            );
            if !pair.has_any_active_contact() {
                continue;
            }
            // The x walls (frictionless: their impulse is normal, along x from the wall to the
            // grain) push the layer too; their part is taken out of the momentum balance.
            match kinds {
                (ColliderKind::Grain, ColliderKind::Wall)
                | (ColliderKind::Wall, ColliderKind::Grain) => {
                    let (g, wl) = if kinds.0 == ColliderKind::Grain {
                        (c1, c2)
                    } else {
                        (c2, c1)
                    };
                    let dir = (g.translation().x - wl.translation().x).signum() as f64;
                    wall_x += dir * pair.total_impulse_magnitude() as f64;
                    continue;
                }
                (ColliderKind::Grain, ColliderKind::Plate)
                | (ColliderKind::Plate, ColliderKind::Grain) => {}
                _ => continue,
            }
            let key = (pair.collider1, pair.collider2);
            let new = !loaded.contains(&key);
            let mut any = false;
            for man in pair.solver_manifolds() {
                for p in &man.points {
                    let jn = p.data.impulse as f64;
                    if jn <= 0.0 {
                        continue;
                    }
                    any = true;
                    // The last substep's impulses (rapier keeps no total of the friction's):
                    // its friction is capped at the manifold's coefficient times its normal one.
                    let (wn, wt) = (
                        p.data.warmstart_impulse as f64,
                        p.data.warmstart_tangent_world.length() as f64,
                    );
                    if wn <= 0.0 {
                        continue;
                    }
                    let cap = man.data.friction as f64;
                    acc.contact(
                        m,
                        t_mid,
                        wt / (mu_p * wn),
                        wt >= SLIDING * cap * wn,
                        new,
                        cap > mu_p * 1.001,
                    );
                }
            }
            if any {
                now.insert(key);
            }
        }
        std::mem::swap(&mut loaded, &mut now);
        acc.force(
            m,
            t_mid,
            (p1[0] - p0[0] - wall_x) / dt,
            (p1[2] - p0[2]) / dt + mass,
        );
        if sim.t - last_tick >= m.period {
            last_tick = sim.t;
            tick(sim.t / m.period);
        }
    }
    Ok(acc)
}

fn grains(f: &crate::analysis::frame::Frame) -> Vec<Grain> {
    (0..f.len())
        .map(|i| Grain {
            x: f.positions[i].map(|c| c as f64),
            v: f.velocities[i].map(|c| c as f64),
            w: f.spins[i].map(|c| c as f64),
            r: f.radii[i] as f64,
            m: f.masses[i] as f64,
        })
        .collect()
}
