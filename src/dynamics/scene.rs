//! Builds the rapier world of a scenario: grains, plate (bumps on a thick backing, or a thick
//! flat slab) and the frictionless y walls.

use super::periodic::{self, PeriodicY};
use super::ColliderKind;
use crate::geometry::{heap, plate, Sphere};
use crate::scenario::{DriveMethod, HookPairs, Scenario, YBoundary};
use rapier3d::prelude::*;

/// Half thickness of the plate's backing slab and of the walls, in d. Thick, so that no grain
/// can tunnel through in one step.
const SLAB_HALF: f64 = 2.5;

/// One grain's rapier body and its size.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct GrainBody {
    pub body: RigidBodyHandle,
    /// Radius, in d.
    pub radius: f32,
    /// Mass m = rho 4/3 pi r^3, in m.
    pub mass: f32,
}

impl GrainBody {
    /// Moment of inertia of a solid sphere, 2/5 m r^2.
    pub fn inertia(&self) -> f32 {
        0.4 * self.mass * self.radius * self.radius
    }
}

/// The rapier world of a scenario and what grainspread needs to know about it (all of it goes
/// into a checkpoint: `pipeline::checkpoint`).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Scene {
    pub world: PhysicsWorld,
    pub grains: Vec<GrainBody>,
    /// Bumps of the plate in the plate frame (empty for a smooth plate).
    pub bumps: Vec<Sphere>,
    /// The kinematic body carrying the plate (only with `DriveMethod::KinematicPlate`).
    pub plate_body: Option<RigidBodyHandle>,
    /// A grain centre below this height (plate frame, in d) has leaked through the plate.
    pub leak_height: f64,
    /// The periodic-y ghosts (`YBoundary::Periodic`), or None between walls.
    pub periodic: Option<PeriodicY>,
}

/// The hook flags of a grain's collider: the hook on every pair, or (`hook_pairs: Plate`) only on
/// the plate's and walls' colliders (a pair is hooked if either collider is).
pub fn grain_hooks(s: &Scenario) -> ActiveHooks {
    if s.solver.hooks && s.solver.hook_pairs == HookPairs::All {
        ActiveHooks::MODIFY_SOLVER_CONTACTS
    } else {
        ActiveHooks::empty()
    }
}

/// rapier's integration parameters for a scenario's solver settings.
pub fn integration_parameters(s: &Scenario) -> IntegrationParameters {
    let v = &s.solver;
    let mut p = IntegrationParameters {
        dt: v.dt as Real,
        ..Default::default()
    };
    p.num_solver_iterations = v.substeps as usize;
    p.num_internal_stabilization_iterations = v.stabilization_iterations as usize;
    p.num_internal_pgs_iterations = v.pgs_iterations as usize;
    p.contact_softness.natural_frequency *= v.contact_stiffness as Real;
    p.static_contact_softness.natural_frequency *= v.contact_stiffness as Real;
    p.contact_softness.damping_ratio = v.contact_damping as Real;
    p.static_contact_softness.damping_ratio = v.contact_damping as Real;
    p.normalized_allowed_linear_error = v.allowed_overlap as Real;
    p.normalized_prediction_distance = v.prediction_distance as Real;
    // Only the periodic ghosts' joints exist; warm-started like the contacts.
    p.warmstart_joints = s.domain.y_boundary == YBoundary::Periodic;
    p
}

impl Scene {
    /// The scene of a scenario, with the generated (unsettled) heap.
    pub fn build(s: &Scenario) -> Scene {
        let grains = heap::grains(s);
        Scene::with_grains(s, &grains)
    }

    /// The scene of a scenario with the given grains (positions in the plate frame at rest).
    pub fn with_grains(s: &Scenario, grains: &[Sphere]) -> Scene {
        Scene::with_plate(s, grains, plate::bumps(s))
    }

    /// The scene with the given grains on the given plate spheres (a prepared heap's or an
    /// imported file's own plate; plate frame, centres at z = 0 for the scenario's plate).
    pub fn with_plate(s: &Scenario, grains: &[Sphere], bumps: Vec<Sphere>) -> Scene {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -1.0);
        world.integration_parameters = integration_parameters(s);
        let plate_hooks = if s.solver.hooks {
            ActiveHooks::MODIFY_SOLVER_CONTACTS
        } else {
            ActiveHooks::empty()
        };
        let hooks = grain_hooks(s);
        // Unhooked grain/grain pairs: the collider coefficients give e_n and mu_p (average of
        // two equal values); hooked pairs have theirs set by the hook.
        let gg = s.contacts.grain_grain;
        let coefficients = |b: ColliderBuilder| match s.solver.hook_pairs {
            HookPairs::Plate => b.restitution(gg.e_n as Real).friction(gg.mu_p as Real),
            HookPairs::All => b,
        };
        let rho = s.grains.density as Real;
        let periodic_y = s.domain.y_boundary == YBoundary::Periodic;
        let grain_bodies = grains
            .iter()
            .map(|g| {
                let [x, y, z] = g.centre;
                let rb = RigidBodyBuilder::dynamic()
                    .translation(Vector::new(x as Real, y as Real, z as Real))
                    .can_sleep(false)
                    .ccd_enabled(s.solver.ccd)
                    .soft_ccd_prediction(s.solver.soft_ccd as Real);
                let r = g.radius as Real;
                let mut col = coefficients(ColliderBuilder::ball(r))
                    .density(rho)
                    .user_data(ColliderKind::Grain as u128)
                    .active_hooks(hooks);
                if periodic_y {
                    col = col.collision_groups(periodic::real_grain_groups());
                }
                let (body, _) = world.insert(rb, col);
                let mass = world.bodies[body].mass();
                GrainBody {
                    body,
                    radius: r,
                    mass,
                }
            })
            .collect();
        let plate_rb = match s.drive.method {
            DriveMethod::BodyForce => RigidBodyBuilder::fixed(),
            DriveMethod::KinematicPlate => RigidBodyBuilder::kinematic_position_based(),
        };
        let plate_body = world.bodies.insert(plate_rb.build());
        let plate_col = |b: ColliderBuilder| {
            b.user_data(ColliderKind::Plate as u128)
                .active_hooks(plate_hooks)
        };
        let (half_x, ly, lz) = (s.domain.lx / 2.0, s.domain.ly, s.domain.lz);
        let backing_top = plate::backing_top(&s.plate);
        // Periodic: the y-invariant slab reaches past the seam and only real grains touch it.
        let slab_half_y = if periodic_y {
            ly / 2.0 + 2.0 * SLAB_HALF
        } else {
            ly / 2.0
        };
        let mut slab = plate_col(ColliderBuilder::cuboid(
            half_x as Real,
            slab_half_y as Real,
            SLAB_HALF as Real,
        ))
        .translation(Vector::new(
            0.0,
            (ly / 2.0) as Real,
            (backing_top - SLAB_HALF) as Real,
        ));
        if periodic_y {
            slab = slab.collision_groups(periodic::slab_groups());
        }
        world
            .colliders
            .insert_with_parent(slab.build(), plate_body, &mut world.bodies);
        let images = if periodic_y {
            periodic::image_bumps(&bumps, ly, s.grains.diameter_max)
        } else {
            Vec::new()
        };
        let real = bumps.iter().map(|b| (b, false));
        for (b, image) in real.chain(images.iter().map(|b| (b, true))) {
            let [x, y, z] = b.centre;
            let mut c = plate_col(ColliderBuilder::ball(b.radius as Real))
                .translation(Vector::new(x as Real, y as Real, z as Real));
            if image {
                c = c
                    .collision_groups(periodic::image_plate_groups())
                    .user_data(ColliderKind::Plate as u128 | periodic::IMAGE_FLAG);
            } else if periodic_y {
                c = c.collision_groups(periodic::plate_groups());
            }
            world
                .colliders
                .insert_with_parent(c.build(), plate_body, &mut world.bodies);
        }
        let walls = if periodic_y {
            vec![]
        } else {
            vec![-SLAB_HALF, ly + SLAB_HALF]
        };
        // A frictionless wall: a box of half sizes `half`, centred at `at` (plate frame).
        let wall_col = |half: [f64; 3], at: [f64; 3]| {
            ColliderBuilder::cuboid(half[0] as Real, half[1] as Real, half[2] as Real)
                .translation(Vector::new(at[0] as Real, at[1] as Real, at[2] as Real))
                .user_data(ColliderKind::Wall as u128)
                .active_hooks(plate_hooks)
        };
        // The x walls (`box.x_walls`): on the plate body, reaching past the periodic seam.
        if let Some(xw) = s.domain.x_walls {
            for sign in [-1.0, 1.0] {
                let mut wall = wall_col(
                    [SLAB_HALF, slab_half_y, lz],
                    [sign * (xw + SLAB_HALF), ly / 2.0, lz / 2.0],
                );
                // y-invariant like the slab: only the real part of a seam grain touches it.
                if periodic_y {
                    wall = wall.collision_groups(periodic::slab_groups());
                }
                world
                    .colliders
                    .insert_with_parent(wall.build(), plate_body, &mut world.bodies);
            }
        }
        for y in walls {
            let wall = wall_col([half_x, SLAB_HALF, lz], [0.0, y, lz / 2.0]);
            world.colliders.insert(wall.build());
        }
        Scene {
            world,
            grains: grain_bodies,
            bumps,
            plate_body: (s.drive.method == DriveMethod::KinematicPlate).then_some(plate_body),
            leak_height: 0.0,
            periodic: periodic_y.then(|| {
                PeriodicY::new(ly, s.grains.diameter_max, s.grains.density, grains.len())
                    .with_hooks(plate_hooks, hooks)
            }),
        }
    }
}
