//! Rolling resistance (the study's variant, opt-in: `contacts.rolling`): at every contact a
//! torque opposing the relative rolling of the two bodies, limited to mu_r R_eff F_n.
//!
//! The study's model is the elastic-plastic spring-dashpot (EPSD) rolling torque (Ai et al.
//! 2011, LAMMPS `rolling sds`): a rolling spring M = -k_r theta_r on the accumulated relative
//! rolling angle plus a viscous torque, the sum capped at the plastic limit mu_r R_eff F_n.
//! grainspread's contacts are rigid, so this is that model in its rigid limit (k_r -> infinity),
//! the same limit rapier's friction is of a tangential spring:
//! - below the limit (static regime) the relative rolling velocity of the contact is stopped:
//!   the elastic rolling angle of EPSD (|theta_r| <= mu_r R_eff F_n / k_r) is zero here and its
//!   dashpot, which damps oscillations of that spring, has nothing to damp;
//! - at the limit (plastic regime, every rolling grain) the torque is mu_r R_eff F_n against
//!   the relative rolling, exactly EPSD's plastic branch.
//!
//! It is solved as a velocity constraint, like rapier's friction, before each rapier step:
//! for every touching contact pair with mu_r > 0, an angular impulse on the tangential part of
//! the relative angular velocity w1 - w2, accumulated over a few projected Gauss-Seidel sweeps
//! and clamped to |lambda| <= mu_r R_eff F_n dt. F_n is the pair's normal impulse of the
//! previous step over dt (so the torque lags the normal force by one step, and a collision's
//! torque acts in the step after it). Rapier's contact solve then turns the changed spin into
//! the rolling motion (a sphere rolling on the plate decelerates at 5/7 mu_r g).
//! No twisting (normal-axis) resistance; y walls (frictionless) get none.

use super::ColliderKind;
use crate::scenario::Rolling;
use rapier3d::prelude::*;
use std::collections::HashMap;

/// Projected Gauss-Seidel sweeps over the rolling constraints per step.
pub const SWEEPS: usize = 4;

/// One contact's rolling constraint within a step.
struct Row {
    /// Indices into the step's body arrays; None for a fixed or kinematic body, whose spin the
    /// constraint does not change.
    b1: Option<usize>,
    b2: Option<usize>,
    /// Angular velocity of the non-dynamic side (the plate: 0), in rad / sqrt(d/g).
    w_fixed: Vector,
    /// Contact normal (unit).
    n: Vector,
    /// Angular impulse limit mu_r R_eff F_n dt, in m d^2 / sqrt(d/g).
    limit: Real,
    /// Accumulated angular impulse on body 1 (body 2 gets the opposite), tangent to n.
    lambda: Vector,
}

/// The rolling-resistance solver of a scenario (see the module docs). Reuses its buffers.
#[derive(Debug, Clone)]
pub struct RollingResistance {
    /// mu_r of grain/grain contacts (dimensionless).
    pub grain_grain: f64,
    /// mu_r of grain/plate contacts (dimensionless).
    pub grain_plate: f64,
    index: HashMap<RigidBodyHandle, usize>,
    bodies: Vec<RigidBodyHandle>,
    angvel: Vec<Vector>,
    inv_inertia: Vec<AngularInertia>,
}

/// Radius of a ball collider, or None (the flat slab: R_eff is the other side's radius).
fn ball_radius(c: &Collider) -> Option<Real> {
    c.shape().as_ball().map(|b| b.radius)
}

impl RollingResistance {
    /// The solver of a scenario's rolling section, or None when it is off.
    pub fn of(r: &Rolling) -> Option<RollingResistance> {
        r.is_on().then(|| RollingResistance {
            grain_grain: r.grain_grain,
            grain_plate: r.grain_plate,
            index: HashMap::new(),
            bodies: Vec::new(),
            angvel: Vec::new(),
            inv_inertia: Vec::new(),
        })
    }

    fn mu_r(&self, a: ColliderKind, b: ColliderKind) -> f64 {
        use ColliderKind::*;
        match (a, b) {
            (Grain, Grain) => self.grain_grain,
            (Wall, _) | (_, Wall) => 0.0,
            _ => self.grain_plate,
        }
    }

    fn body_slot(&mut self, world: &PhysicsWorld, h: Option<RigidBodyHandle>) -> Option<usize> {
        let h = h?;
        let b = world.bodies.get(h)?;
        if !b.is_dynamic() {
            return None;
        }
        Some(*self.index.entry(h).or_insert_with(|| {
            self.bodies.push(h);
            self.angvel.push(b.angvel());
            self.inv_inertia
                .push(b.mass_properties().effective_world_inv_inertia);
            self.bodies.len() - 1
        }))
    }

    /// Applies one step's rolling resistance (angular impulses) to the bodies' spins, from the
    /// contacts and normal impulses rapier left after its previous step. Call just before
    /// the step.
    pub fn apply(&mut self, world: &mut PhysicsWorld) {
        self.index.clear();
        self.bodies.clear();
        self.angvel.clear();
        self.inv_inertia.clear();
        let mut rows = Vec::new();
        let w: &PhysicsWorld = world;
        for pair in w.narrow_phase.contact_pairs() {
            let (Some(c1), Some(c2)) = (
                w.colliders.get(pair.collider1),
                w.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let mu_r = self.mu_r(
                ColliderKind::from_user_data(c1.user_data),
                ColliderKind::from_user_data(c2.user_data),
            );
            if mu_r <= 0.0 || !pair.has_any_active_contact() {
                continue;
            }
            let impulse = pair.total_impulse_magnitude();
            let Some(m) = pair.solver_manifolds().first() else {
                continue;
            };
            if impulse <= 0.0 {
                continue;
            }
            let r_eff = match (ball_radius(c1), ball_radius(c2)) {
                (Some(a), Some(b)) => a * b / (a + b),
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => continue,
            };
            let (h1, h2) = (m.data.rigid_body1, m.data.rigid_body2);
            let n = m.data.normal;
            let b1 = self.body_slot(w, h1);
            let b2 = self.body_slot(w, h2);
            if b1.is_none() && b2.is_none() {
                continue;
            }
            let fixed = |h: Option<RigidBodyHandle>| {
                h.and_then(|h| w.bodies.get(h))
                    .map_or(Vector::ZERO, |b| b.angvel())
            };
            // The non-dynamic side's spin (kinematic plate: zero; it never rotates).
            let w_fixed = if b1.is_none() {
                fixed(h1)
            } else if b2.is_none() {
                fixed(h2)
            } else {
                Vector::ZERO
            };
            rows.push(Row {
                b1,
                b2,
                w_fixed,
                n,
                // rapier's stored impulse is the whole step's normal impulse, F_n dt (measured:
                // m g dt for a grain resting on the plate, at 4 substeps).
                limit: mu_r as Real * r_eff * impulse,
                lambda: Vector::ZERO,
            });
        }
        if rows.is_empty() {
            return;
        }
        for _ in 0..SWEEPS {
            for row in rows.iter_mut() {
                let w1 = row.b1.map_or(row.w_fixed, |i| self.angvel[i]);
                let w2 = row.b2.map_or(row.w_fixed, |i| self.angvel[i]);
                let rel = w1 - w2;
                let wt = rel - row.n * rel.dot(row.n);
                let speed = wt.length();
                if speed <= 0.0 {
                    continue;
                }
                let t = wt / speed;
                let k = row.b1.map_or(0.0, |i| t.dot(self.inv_inertia[i] * t))
                    + row.b2.map_or(0.0, |i| t.dot(self.inv_inertia[i] * t));
                if k <= 0.0 {
                    continue;
                }
                let mut lambda = row.lambda - wt / k;
                lambda -= row.n * lambda.dot(row.n);
                let len = lambda.length();
                if len > row.limit {
                    lambda *= row.limit / len;
                }
                let delta = lambda - row.lambda;
                row.lambda = lambda;
                if let Some(i) = row.b1 {
                    self.angvel[i] += self.inv_inertia[i] * delta;
                }
                if let Some(i) = row.b2 {
                    self.angvel[i] -= self.inv_inertia[i] * delta;
                }
            }
        }
        for (h, w) in self.bodies.iter().zip(&self.angvel) {
            world.bodies[*h].set_angvel(*w, false);
        }
    }
}
