//! The pouring lattice and the walled box the protocol pours it into.

use crate::dynamics::ColliderKind;
use crate::geometry::Sphere;
use crate::pipeline::simulation::Simulation;
use crate::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rapier3d::prelude::*;

/// Half thickness of the x walls, in d.
pub(super) const WALL_HALF: f64 = 2.5;

/// The pouring lattice: a simple cubic lattice of step `lattice_step` between the walls, filled
/// layer by layer from the bottom, each site kept with probability `occupancy`, until `n` grains.
/// Diameters uniform in [diameter_min, diameter_max]. Returns the grains and the top layer's height.
pub fn pour_lattice(s: &Scenario, n: usize, gap: f64) -> (Vec<Sphere>, f64) {
    let p = &s.preparation;
    let der = crate::scenario::Derived::of(s);
    let (dmin, dmax) = (s.grains.diameter_min, s.grains.diameter_max);
    let margin = dmax / 2.0 + 0.01 * dmax;
    let step = p.lattice_step;
    let nx = (((gap - 2.0 * margin) / step).floor() as i64 + 1).max(1);
    let ny = (((s.domain.ly - 2.0 * margin) / step).floor() as i64 + 1).max(1);
    let x0 = -((nx - 1) as f64) * step / 2.0;
    let y0 = s.domain.ly / 2.0 - ((ny - 1) as f64) * step / 2.0;
    let z0 = der.plate_top + margin + 0.05 * dmax;
    let mut rng = Pcg64::seed_from_u64(s.seed ^ 0x5eed_0f_9a11);
    let mut out = Vec::with_capacity(n);
    let mut k = 0i64;
    let mut top = z0;
    while out.len() < n {
        let z = z0 + k as f64 * step;
        for j in 0..ny {
            for i in 0..nx {
                if out.len() < n && rng.random_bool(p.occupancy) {
                    let d = if dmax > dmin {
                        rng.random_range(dmin..dmax)
                    } else {
                        dmin
                    };
                    out.push(Sphere {
                        centre: [x0 + i as f64 * step, y0 + j as f64 * step, z],
                        radius: d / 2.0,
                    });
                    top = z;
                }
            }
        }
        k += 1;
    }
    (out, top)
}

/// Adds the two x walls (kinematic, faces at +/-gap/2) and y walls tall enough for the lattice.
pub(super) fn add_walls(sim: &mut Simulation, gap: f64, top: f64) -> [RigidBodyHandle; 2] {
    let s = &sim.scenario;
    let (ly, half_lx) = (s.domain.ly, s.domain.lx / 2.0);
    let half_z = (top + 20.0) / 2.0;
    let hooks = if s.solver.hooks {
        ActiveHooks::MODIFY_SOLVER_CONTACTS
    } else {
        ActiveHooks::empty()
    };
    let w = &mut sim.scene.world;
    let mut bodies = [RigidBodyHandle::invalid(); 2];
    for (i, sign) in [-1.0f64, 1.0].into_iter().enumerate() {
        let rb = RigidBodyBuilder::kinematic_position_based()
            .translation(Vector::new(
                (sign * (gap / 2.0 + WALL_HALF)) as Real,
                0.0,
                0.0,
            ))
            .build();
        let h = w.bodies.insert(rb);
        let c =
            ColliderBuilder::cuboid(WALL_HALF as Real, (ly / 2.0 + 3.0) as Real, half_z as Real)
                .translation(Vector::new(0.0, (ly / 2.0) as Real, (half_z - 3.0) as Real))
                .user_data(ColliderKind::Wall as u128)
                .active_hooks(hooks);
        w.colliders.insert_with_parent(c.build(), h, &mut w.bodies);
        bodies[i] = h;
    }
    // The scene's y walls reach z = 1.5 lz; the pour starts higher. Frictionless like them.
    for y in [-WALL_HALF, ly + WALL_HALF] {
        let c = ColliderBuilder::cuboid(half_lx as Real, WALL_HALF as Real, half_z as Real)
            .translation(Vector::new(0.0, y as Real, half_z as Real))
            .user_data(ColliderKind::Wall as u128);
        w.colliders.insert(c.build());
    }
    bodies
}

/// The copy of `s` the protocol runs: its own frictionless y walls (the periodic y boundary is
/// not combined with preparation yet), stepped with the settling solver (`settle.dt`, else
/// `solver.dt`; the default's step where the run's is the time-step rule's: `settling`).
pub(super) fn walled(s: &Scenario) -> Scenario {
    let mut walled = s.clone();
    walled.domain.y_boundary = crate::scenario::YBoundary::Walls;
    walled.solver = crate::scenario::settling::solver(s);
    walled.settle.dt = None;
    walled
}
