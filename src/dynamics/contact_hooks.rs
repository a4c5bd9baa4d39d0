//! The one extension point into rapier's solver: per-pair-kind restitution and friction.

use super::ColliderKind;
use crate::scenario::{ContactLaw, Contacts};
use rapier3d::prelude::*;

/// Sets e_n and mu_p on every manifold from the pair kind (grain/grain, grain/plate,
/// grain/wall). Rapier imposes the restitution at the velocity level on new contacts;
/// resting contacts get none (see README).
#[derive(Debug, Clone)]
pub struct ContactHooks {
    pub grain_grain: ContactLaw,
    pub grain_plate: ContactLaw,
    /// The y walls: frictionless, grain/grain restitution.
    pub grain_wall: ContactLaw,
}

impl ContactHooks {
    pub fn new(c: &Contacts) -> ContactHooks {
        ContactHooks {
            grain_grain: c.grain_grain,
            grain_plate: c.grain_plate,
            grain_wall: ContactLaw {
                e_n: c.grain_grain.e_n,
                e_t: 0.0,
                mu_p: 0.0,
            },
        }
    }

    /// The law for a pair of collider kinds.
    pub fn law(&self, a: ColliderKind, b: ColliderKind) -> &ContactLaw {
        use ColliderKind::*;
        match (a, b) {
            (Grain, Grain) => &self.grain_grain,
            (Wall, _) | (_, Wall) => &self.grain_wall,
            _ => &self.grain_plate,
        }
    }
}

impl PhysicsHooks for ContactHooks {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let k1 = ColliderKind::from_user_data(ctx.colliders[ctx.collider1].user_data);
        let k2 = ColliderKind::from_user_data(ctx.colliders[ctx.collider2].user_data);
        let law = *self.law(k1, k2);
        // Periodic y: a body carrying part of a grain (see dynamics::periodic); 1 otherwise.
        let split = super::periodic::split_mass_ratio(ctx);
        if let Some(m) = ctx.rigid_mut() {
            *m.restitution = law.e_n as Real;
            *m.friction = law.mu_p as Real;
            if split != 1.0 {
                super::periodic::compensate(m, split);
            }
        }
    }
}
