//! The ghosts around each step: `PeriodicY::prepare` (wrap, create or remove ghosts, copy each
//! primary's state into its ghost) and `PeriodicY::merge` (the pair's mass-weighted mean), with
//! how the two halves share the grain's mass.

use super::{fraction, ghost_groups, with_fraction, Ghost, PeriodicY, IMAGE_FLAG, SPLIT_FLAG};
use crate::dynamics::scene::GrainBody;
use crate::dynamics::ColliderKind;
use rapier3d::prelude::*;

impl PeriodicY {
    /// Before a step: wrap centres, create/remove ghosts by band, copy primaries into ghosts.
    pub fn prepare(&mut self, world: &mut PhysicsWorld, grains: &[GrainBody]) {
        let (ly, h) = (self.ly, self.hysteresis);
        for (i, g) in grains.iter().enumerate() {
            let mut p = world.bodies[g.body].translation();
            let shift = if p.y < -h {
                ly
            } else if p.y >= ly + h {
                -ly
            } else {
                0.0
            };
            // Share of the new ghost: none of its pairs exist yet. Crossing L_y + h upwards,
            // the ghost takes over the primary's pairs with real colliders (the image ones stay
            // with the primary); a grain entering the band from above has none on the ghost
            // side (the ghost is d_max + 3 h above L_y); on the first step nothing is known.
            let mut fresh = FRESH_GHOST_SHARE;
            if shift != 0.0 {
                if shift < 0.0 && ADAPTIVE_SPLIT {
                    fresh = pre_wrap_ghost_share(world, g);
                }
                self.remove_ghost(world, i, g);
                p.y += shift;
                world.bodies[g.body].set_translation(p, true);
            }
            let has = self.ghosts[i].is_some();
            if !has && p.y < self.band_on {
                self.add_ghost(world, i, g, fresh);
            } else if has && p.y > self.band_off {
                self.remove_ghost(world, i, g);
            }
        }
        for (i, g) in grains.iter().enumerate() {
            if let Some(gh) = self.ghosts[i] {
                if ADAPTIVE_SPLIT {
                    self.share_mass(world, g, gh);
                    if let Some(gh) = self.ghosts[i].as_mut() {
                        gh.fresh = None;
                    }
                }
                let rb = &world.bodies[g.body];
                let (t, r, v, w) = (rb.translation(), *rb.rotation(), rb.linvel(), rb.angvel());
                let gb = &mut world.bodies[gh.body];
                gb.set_translation(Vector::new(t.x, t.y + ly, t.z), false);
                gb.set_rotation(r, false);
                gb.set_linvel(v, false);
                gb.set_angvel(w, false);
            }
        }
    }

    /// After a step: each primary takes its pair's mass-weighted mean state (exact momentum;
    /// both halves have the grain's radius, so the same weights give the angular momentum).
    pub fn merge(&mut self, world: &mut PhysicsWorld, grains: &[GrainBody]) {
        let ly = self.ly;
        for (i, g) in grains.iter().enumerate() {
            if let Some(gh) = self.ghosts[i] {
                let gb = &world.bodies[gh.body];
                let (gt, gv, gw, gm) = (gb.translation(), gb.linvel(), gb.angvel(), gb.mass());
                let rb = &mut world.bodies[g.body];
                let (t, v, w, m) = (rb.translation(), rb.linvel(), rb.angvel(), rb.mass());
                let (a, b) = (m / (m + gm), gm / (m + gm));
                let gt = Vector::new(gt.x, gt.y - ly, gt.z);
                rb.set_translation(a * t + b * gt, false);
                rb.set_linvel(a * v + b * gv, false);
                rb.set_angvel(a * w + b * gw, false);
            }
        }
    }

    /// Gives each half of a grain a share of its mass proportional to the contacts on its side
    /// of the seam (last step's), so that an impact on one side meets nearly the whole grain.
    fn share_mass(&self, world: &mut PhysicsWorld, g: &GrainBody, gh: Ghost) {
        let Some(&pc) = world.bodies[g.body].colliders().first() else {
            return;
        };
        let count = |c: ColliderHandle| {
            world
                .narrow_phase
                .contact_pairs_with(c)
                .map(|p| {
                    if p.has_any_active_contact() {
                        1.0
                    } else {
                        0.25
                    }
                })
                .sum::<f32>()
        };
        let f_ghost = match gh.fresh {
            Some(f) => f,
            None => {
                let (np, ng) = (count(pc), count(gh.collider));
                ((ng + 0.002) / (np + ng + 0.004)).clamp(MIN_SHARE, 1.0 - MIN_SHARE)
            }
        };
        for (c, f) in [(pc, 1.0 - f_ghost), (gh.collider, f_ghost)] {
            let co = &mut world.colliders[c];
            if (fraction(co.user_data) - f).abs() > 1e-3 {
                co.set_density(self.density * f);
                co.user_data = with_fraction(co.user_data, f);
            }
        }
    }

    fn add_ghost(&mut self, world: &mut PhysicsWorld, i: usize, g: &GrainBody, fresh: f32) {
        let rb = &world.bodies[g.body];
        let t = rb.translation();
        let ghost_rb = RigidBodyBuilder::dynamic()
            .translation(Vector::new(t.x, t.y + self.ly, t.z))
            .linvel(rb.linvel())
            .angvel(rb.angvel())
            .can_sleep(false)
            .soft_ccd_prediction(rb.soft_ccd_prediction())
            .build();
        let (restitution, friction) = rb
            .colliders()
            .first()
            .map(|c| {
                (
                    world.colliders[*c].restitution(),
                    world.colliders[*c].friction(),
                )
            })
            .unwrap_or((0.0, 0.5));
        let hooks = self.split_hooks;
        let rot = *rb.rotation();
        let half = 0.5 * self.density;
        let col = ColliderBuilder::ball(g.radius)
            .density(half)
            .restitution(restitution)
            .friction(friction)
            .user_data(with_fraction(
                ColliderKind::Grain as u128 | SPLIT_FLAG | IMAGE_FLAG,
                0.5,
            ))
            .collision_groups(ghost_groups())
            .active_hooks(hooks);
        let (body, collider) = world.insert(ghost_rb, col);
        world.bodies[body].set_rotation(rot, false);
        for c in world.bodies[g.body].colliders().to_vec() {
            let co = &mut world.colliders[c];
            co.set_density(half);
            co.user_data = with_fraction(co.user_data | SPLIT_FLAG, 0.5);
            if co.active_hooks() != hooks {
                co.set_active_hooks(hooks);
            }
        }
        let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_FIXED_AXES)
            .contacts_enabled(false)
            .softness(SpringCoefficients::new(0.0, 1.0))
            .build();
        world.insert_impulse_joint(g.body, body, joint);
        self.ghosts[i] = Some(Ghost {
            body,
            collider,
            fresh: Some(fresh),
        });
        self.created += 1;
    }

    fn remove_ghost(&mut self, world: &mut PhysicsWorld, i: usize, g: &GrainBody) {
        if let Some(gh) = self.ghosts[i].take() {
            world.remove_body(gh.body);
            for c in world.bodies[g.body].colliders().to_vec() {
                let co = &mut world.colliders[c];
                co.set_density(self.density);
                co.user_data = with_fraction(co.user_data & !SPLIT_FLAG, 1.0);
                if co.active_hooks() != self.whole_hooks {
                    co.set_active_hooks(self.whole_hooks);
                }
            }
            self.removed += 1;
        }
    }
}

/// Whether the halves share the mass by contacts (else equal halves).
pub const ADAPTIVE_SPLIT: bool = true;

/// The smallest share of a grain's mass either half carries.
const MIN_SHARE: f32 = 0.001;

/// A new ghost's share when nothing says otherwise (see [`PeriodicY::prepare`]). Equal halves
/// here made a grain that hit the plate on its ghost's first step come out with half the spin
/// and its tangential velocity reversed (rapier's joint does not pass the impact on within
/// the step, see [`super::compensate`]).
const FRESH_GHOST_SHARE: f32 = MIN_SHARE;

/// Before an upward wrap (centre at y >= L_y + h, no ghost): the share of the grain's contact
/// pairs with real colliders, which its new ghost at the same place will take over (pairs with
/// images, i.e. other grains' ghosts and image bumps, go to the primary at y - L_y).
fn pre_wrap_ghost_share(world: &PhysicsWorld, g: &GrainBody) -> f32 {
    let Some(&pc) = world.bodies[g.body].colliders().first() else {
        return FRESH_GHOST_SHARE;
    };
    let (mut real, mut image) = (0.0f32, 0.0f32);
    for p in world.narrow_phase.contact_pairs_with(pc) {
        let other = if p.collider1 == pc {
            p.collider2
        } else {
            p.collider1
        };
        let w = if p.has_any_active_contact() {
            1.0
        } else {
            0.25
        };
        // Images, and the y-invariant slab (not a ball), stay with the primary.
        let is_image = world
            .colliders
            .get(other)
            .is_some_and(|c| c.user_data & IMAGE_FLAG != 0 || c.shape().as_ball().is_none());
        if is_image {
            image += w;
        } else {
            real += w;
        }
    }
    ((real + 0.002) / (real + image + 0.004)).clamp(MIN_SHARE, 1.0 - MIN_SHARE)
}
