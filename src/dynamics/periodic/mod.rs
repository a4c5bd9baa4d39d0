//! The periodic boundary in y (period L_y = `box.ly`): split ghosts joined by a rigid
//! translation constraint.
//!
//! rapier has no periodic boundaries. A grain whose centre lies within `band_on` of y = 0 is
//! simulated as two rapier bodies: its primary at y and a ghost at y + L_y, each carrying half of
//! the grain's mass and moment of inertia, joined by an impulse joint that locks all six relative
//! degrees of freedom with both anchors at the centres (so the joint's rows are exactly
//! v_ghost = v_primary and w_ghost = w_primary: no lever arm, no position bias). Inside rapier's
//! solver the pair is one rigid grain of the full mass with contacts on both sides of the seam,
//! so load crosses the seam within the same solver sweep as in the bulk. Ghosts touch only real
//! grains and the real plate (collision groups), so every pair across the seam is seen once.
//!
//! Around each step: `prepare` wraps centres into [-h, L_y + h), creates or removes ghosts as
//! grains enter or leave the band, and copies each primary's state into its ghost; `merge`
//! replaces the primary's state by the pair's mass-weighted mean (exact momentum).
//!
//! What the solver does not know about the joint is corrected in the contact hook
//! ([`split_mass_ratio`]): rapier's end-of-step restitution impulse is computed with the half
//! mass and is not passed on through the joint, so e_n is scaled by the ratio of the true to the
//! split effective mass; the contact's softness (stiffness proportional to the projected mass) is
//! corrected the same way by scaling the penetration depth the solver sees.

//!
//! Files: here the collision groups, the image bumps, the boundary's state and the contact-hook
//! corrections; `ghosts` the ghosts' creation, removal and mass sharing around each step (it
//! works on the scene's grain bodies).

mod ghosts;

use crate::geometry::Sphere;
use rapier3d::prelude::*;

/// Collider `user_data` bit: the collider's body carries half of a grain (it has a twin).
pub const SPLIT_FLAG: u128 = 1 << 8;
/// Collider `user_data` bit: an image (ghost grain or image bump) at y + L_y.
pub const IMAGE_FLAG: u128 = 1 << 9;

const REAL_GRAIN: Group = Group::GROUP_1;
const GHOST: Group = Group::GROUP_2;
const PLATE: Group = Group::GROUP_3;
const IMAGE_PLATE: Group = Group::GROUP_4;
const SLAB: Group = Group::GROUP_5;

fn groups(m: Group, f: Group) -> InteractionGroups {
    InteractionGroups::new(m, f, InteractionTestMode::And)
}

/// Collision groups of a real grain: touches everything.
pub fn real_grain_groups() -> InteractionGroups {
    groups(REAL_GRAIN, REAL_GRAIN | GHOST | PLATE | IMAGE_PLATE | SLAB)
}

/// A ghost grain: touches real grains and the real plate, never other images.
pub fn ghost_groups() -> InteractionGroups {
    groups(GHOST, REAL_GRAIN | PLATE)
}

/// A real bump of the plate.
pub fn plate_groups() -> InteractionGroups {
    groups(PLATE, REAL_GRAIN | GHOST)
}

/// An image bump at y + L_y: touches real grains only.
pub fn image_plate_groups() -> InteractionGroups {
    groups(IMAGE_PLATE, REAL_GRAIN)
}

/// The plate's backing slab (y-invariant): real grains only, ghosts would count it twice.
pub fn slab_groups() -> InteractionGroups {
    groups(SLAB, REAL_GRAIN)
}

/// Images at y + L_y of the bumps near y = 0 that a grain near y = L_y can reach.
pub fn image_bumps(bumps: &[Sphere], ly: f64, d_max: f64) -> Vec<Sphere> {
    let r_bump = bumps.iter().map(|b| b.radius).fold(0.0, f64::max);
    let reach = d_max / 2.0 + r_bump + 2.0 * MARGIN as f64;
    bumps
        .iter()
        .filter(|b| b.centre[1] < reach)
        .map(|b| Sphere {
            centre: [b.centre[0], b.centre[1] + ly, b.centre[2]],
            radius: b.radius,
        })
        .collect()
}

/// Extra reach beyond d_max (rapier's prediction distance, motion within a step), in d.
const MARGIN: f32 = 0.1;

/// One grain's ghost.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct Ghost {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// Set on the step the ghost is created (its collider has no contact pairs yet): the
    /// ghost's share of the mass for that step.
    fresh: Option<f32>,
}

/// The periodic-y bookkeeping of a scene.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PeriodicY {
    /// Period L_y, in d.
    pub ly: f32,
    /// A grain gets a ghost when its centre is below this y, in d ...
    band_on: f32,
    /// ... and loses it above this one.
    band_off: f32,
    /// Centres are wrapped into [-h, L_y + h) (hysteresis against flip-flopping), in d.
    hysteresis: f32,
    /// Grain density rho (the ghost and the primary get rho / 2 each).
    density: f32,
    ghosts: Vec<Option<Ghost>>,
    /// Hook flags of both halves of a split grain (the hook corrects their contacts) ...
    split_hooks: ActiveHooks,
    /// ... and of a whole grain's collider.
    whole_hooks: ActiveHooks,
    /// Ghosts created and removed so far (for reports).
    pub created: u64,
    pub removed: u64,
}

impl PeriodicY {
    /// Bookkeeping for `n` grains of diameters up to `d_max` in a period `ly` (>= 2.5 d_max).
    pub fn new(ly: f64, d_max: f64, density: f64, n: usize) -> PeriodicY {
        let h = MARGIN;
        let reach = d_max as f32 + MARGIN;
        PeriodicY {
            ly: ly as f32,
            band_on: reach + 2.0 * h,
            band_off: reach + 3.0 * h,
            hysteresis: h,
            density: density as f32,
            ghosts: vec![None; n],
            split_hooks: ActiveHooks::MODIFY_SOLVER_CONTACTS,
            whole_hooks: ActiveHooks::MODIFY_SOLVER_CONTACTS,
            created: 0,
            removed: 0,
        }
    }

    /// The hook flags of split grains' halves and of whole grains (`solver.hook_pairs`).
    pub fn with_hooks(mut self, split: ActiveHooks, whole: ActiveHooks) -> PeriodicY {
        self.split_hooks = split;
        self.whole_hooks = whole;
        self
    }

    /// Grains that have a ghost now.
    pub fn n_ghosts(&self) -> usize {
        self.ghosts.iter().filter(|g| g.is_some()).count()
    }

    /// y wrapped into [0, L_y).
    pub fn wrap(&self, y: f32) -> f32 {
        let w = y.rem_euclid(self.ly);
        if w >= self.ly {
            0.0
        } else {
            w
        }
    }
}

/// The fraction of its grain's mass a collider's body carries, stored in `user_data` bits 16..32.
pub fn fraction(user_data: u128) -> f32 {
    if user_data & SPLIT_FLAG == 0 {
        return 1.0;
    }
    ((user_data >> 16) & 0xffff) as f32 / 65535.0
}

fn with_fraction(user_data: u128, f: f32) -> u128 {
    let bits = ((f.clamp(0.0, 1.0) * 65535.0).round() as u128) << 16;
    (user_data & !(0xffff << 16)) | bits
}

/// For a contact involving a split body (primary or ghost carrying half a grain): the ratio of
/// the pair's true effective mass (whole grains) to the one rapier's solver uses (half grains),
/// >= 1; 1 for any other pair. Normal contact between spheres: no lever arm, linear masses only.
/// `user_data` and `bodies` are the two colliders' user data and parent bodies.
pub fn split_mass_ratio(
    set: &RigidBodySet,
    user_data: [u128; 2],
    bodies: [Option<RigidBodyHandle>; 2],
) -> Real {
    let (f1, f2) = (fraction(user_data[0]), fraction(user_data[1]));
    if f1 == 1.0 && f2 == 1.0 {
        return 1.0;
    }
    let inv_mass = |b: Option<RigidBodyHandle>| {
        b.map(|h| &set[h])
            .filter(|rb| rb.is_dynamic() && rb.mass() > 0.0)
            .map(|rb| 1.0 / rb.mass())
            .unwrap_or(0.0)
    };
    let (a, b) = (inv_mass(bodies[0]), inv_mass(bodies[1]));
    // the whole grain's inverse mass is f / m_half
    let true_sum = a * f1 + b * f2;
    if true_sum > 0.0 {
        (a + b) / true_sum
    } else {
        1.0
    }
}

/// Corrects a manifold of a split body for the solver's use of the part mass (`ratio` = true over
/// split effective mass, >= 1). Within rapier's substeps the joint couples the halves (the
/// approach is stopped on the whole grain), but rapier's end-of-step restitution impulse acts on
/// the contact's half alone and merge then averages it with the other half: the restitution
/// velocity target is raised to e' = ratio e on new contacts, so that the merged grain leaves
/// with e times the approach speed. (The earlier e' = ratio (1 + e) - 1 assumed no coupling in
/// the substeps: a grain on the plate inside the seam band came out with e_n 0.81 for 0.80.)
/// mu' = ratio mu only if [`FRICTION_COMPENSATION`] (measured worse, off); the penetration
/// depth the soft contact sees is scaled by `ratio` (rapier's stiffness is proportional to the
/// projected mass).
pub fn compensate(m: &mut ModifiableManifold, ratio: Real) {
    let is_new = m
        .solver_contacts
        .iter()
        .any(|c| c.contact_id[0] & NEW_CONTACT_BIT != 0);
    if is_new && *m.restitution > 0.0 {
        *m.restitution *= ratio;
    }
    if FRICTION_COMPENSATION {
        *m.friction *= ratio;
    }
    for c in m.solver_contacts.iter_mut() {
        if c.dist < 0.0 {
            c.dist *= ratio;
        }
    }
}

/// Whether [`compensate`] scales mu_p (a switch for measuring its effect). Measured on the settled
/// heap of tests/periodic.rs: on, the seam slab's max overlap across the seam was 1.2 x the bulk
/// maximum (2.18e-4 against 1.78e-4); off, 0.85 x (1.54e-4 against 1.82e-4).
pub const FRICTION_COMPENSATION: bool = false;
