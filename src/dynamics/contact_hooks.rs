//! The one extension point into rapier's solver: per-pair-kind restitution and friction, and
//! (mode `Full`) the tangential outcome of the study's soft contact on new contacts.

use super::ColliderKind;
use crate::scenario::{ContactLaw, Contacts, HookMode};
use rapier3d::prelude::*;

/// Sets e_n and mu_p on every manifold from the pair kind (grain/grain, grain/plate,
/// grain/wall). Rapier imposes the restitution at the velocity level on new contacts;
/// resting contacts get none (see README).
///
/// With [`HookMode::Full`], a contact that bore no load in the previous step (rapier's own
/// test for "new, bouncy", so exactly the contacts that get restitution) also gets the
/// tangential outcome of a rigid collision with the study's e_t and mu_p (Walton's model):
/// with v_n, v_t the approach speed and relative contact-point tangential velocity at the start
/// of the step, the target outgoing tangential velocity is
/// v_t' = v_t - min((1 + e_t) |v_t|, (m_eff / m_t) mu_p (1 + e_n) v_n) v_t / |v_t|
/// (m_eff / m_t = 7/2 for solid spheres), i.e. -e_t v_t when the contact sticks and the
/// Coulomb impulse mu_p J_n when it slides. It is imposed through `tangent_velocity = -v_t'`
/// (rapier's friction drives the relative tangential velocity to -tangent_velocity), with the
/// friction cap raised to `fresh_friction_margin` mu_p (1 + e_n): rapier caps friction with the
/// normal impulse of the substeps, which at best stops the approach (m v_n, less when a
/// speculative contact closes part of the gap) and never includes the restitution impulse
/// applied after them, so the plain cap is mu_p / (1 + e_n) of Coulomb's or less in sliding
/// impacts (measured in the README's "Contact fidelity" section).
///
/// Resting contacts keep mu_p and no tangent velocity, so sustained friction is Coulomb's.
#[derive(Debug, Clone)]
pub struct ContactHooks {
    pub grain_grain: ContactLaw,
    pub grain_plate: ContactLaw,
    /// The y walls: frictionless, grain/grain restitution.
    pub grain_wall: ContactLaw,
    /// What the hook sets (`Off` is handled by not running the hook at all).
    pub mode: HookMode,
    /// Friction cap on new contacts in mode `Full`, as a multiple of mu_p (1 + e_n)
    /// (see [`FRESH_FRICTION_MARGIN`]).
    pub fresh_friction_margin: f64,
    /// The time step dt, in sqrt(d/g) (for the impact-time normal of new sphere contacts).
    pub dt: f64,
    /// When set, every hook call adds its wall time here (nanoseconds, summed over threads):
    /// the cost breakdown of `bench-scale`. None in ordinary runs (no clock reads).
    pub timer: Option<std::sync::Arc<std::sync::atomic::AtomicU64>>,
    /// Whether grain/grain pairs get the `Full` tangential outcome (false with `hook_pairs:
    /// Plate`, where the only hooked grain/grain pairs are those across the periodic seam, and
    /// they are treated like the unhooked ones: e_n, mu_p and the seam's corrections only).
    pub full_grain_grain: bool,
    /// Least approach speed |v_n| of a new contact treated as an impact, in sqrt(g d) (0: all;
    /// `Solver::impact_speed`).
    pub impact_speed: f64,
    /// The same for grain/plate contacts, the larger of the two applying to them
    /// (`Solver::plate_impact_speed`).
    pub plate_impact_speed: f64,
    /// The contacts were rebuilt without their history (a relay's unpack,
    /// `pipeline::prepare::relay`): on this one step a contact closing slower than
    /// [`REBUILT_IMPACT_SPEED`] is taken as a lasting one (no restitution, plain mu_p, no
    /// impact treatment), the others as the new contacts they are.
    pub contacts_rebuilt: bool,
    /// Whether a new contact's restitution is taken at the moment it closes within the step
    /// (`Solver::restitution_at_impact`).
    pub restitution_at_impact: bool,
    /// The body force per unit mass of the step being taken (gravity and, with the body-force
    /// drive, the plate frame's inertial force), in g: set before each step.
    pub body_force: Vector,
}

/// A ball collider as the hook sees it (world frame).
struct BallState {
    centre: Vector,
    radius: Real,
    vel: Vector,
    /// On a dynamic body (a grain), not a fixed or kinematic one (a bump).
    free: bool,
    /// Mass of the body, in m (used only when `free`).
    mass: Real,
}

impl BallState {
    /// Inverse mass and inverse moment of inertia (solid sphere, 2/5 m r^2); zero if not free.
    fn inverse_mass(&self) -> (Real, Real) {
        if self.free && self.mass > 0.0 {
            (
                1.0 / self.mass,
                1.0 / (0.4 * self.mass * self.radius * self.radius),
            )
        } else {
            (0.0, 0.0)
        }
    }
}

/// The tangential contact-point velocity change that rapier's end-of-step restitution impulse
/// (e_n times the approach-stopping impulse, along n) adds when the lever arms dp1, dp2 are not
/// parallel to n. Rapier's friction runs before that impulse and never sees it, so the hook
/// subtracts it from the friction target.
fn restitution_spin_error(
    s1: &BallState,
    s2: &BallState,
    dp1: Vector,
    dp2: Vector,
    n: Vector,
    e_n: Real,
) -> Vector {
    let (im1, ii1) = s1.inverse_mass();
    let (im2, ii2) = s2.inverse_mass();
    let f = -n;
    let (t1, t2) = (dp1.cross(f), dp2.cross(-f));
    let k = im1 + im2 + t1.length_squared() * ii1 + t2.length_squared() * ii2;
    if k <= 0.0 {
        return Vector::ZERO;
    }
    let v = s1.vel - s2.vel;
    let approach = v.dot(n).max(0.0);
    // Impulse of the restitution stage on body 1 along f (rapier's force_dir1).
    let lambda = e_n * approach / k;
    let (w1, w2) = (t1 * (ii1 * lambda), t2 * (ii2 * lambda));
    let dv = w1.cross(dp1) - w2.cross(dp2);
    dv - n * dv.dot(n)
}

/// For two balls about to touch: the unit normal from 1 to 2 when they touch, moving on straight
/// lines at their current velocities, within two steps `dt`, the gap along it now, and o = (v2 - v1) t
/// (the relative displacement until impact; t < 0 if they touched during the previous step and
/// overlap now). `None` if they are not approaching or touch more than one step away: rapier's
/// normal is kept.
fn impact_normal(s1: &BallState, s2: &BallState, dt: f64) -> Option<(Vector, Real, Vector)> {
    let d = s2.centre - s1.centre;
    let w = s2.vel - s1.vel;
    let r = s1.radius + s2.radius;
    let (a, b, c) = (w.dot(w), 2.0 * d.dot(w), d.dot(d) - r * r);
    if b >= 0.0 || a <= 0.0 {
        return None;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    // The first root: within two steps (rapier's speculative contact may already act when the
    // impact is a little more than a step away), or (overlapping) in the previous step.
    let t = (-b - disc.sqrt()) / (2.0 * a);
    if !(t as f64 >= -dt && t as f64 <= 2.0 * dt) {
        return None;
    }
    let o = w * t;
    let n = (d + o) / r;
    Some((n, d.dot(n) - r, o))
}

/// When a contact with gap `gap` (d; <= 0: touching) closes, approaching at `v_n` > 0 with
/// acceleration `a_n` along its normal (both positive towards each other): the least tau >= 0 with
/// v_n tau + a_n tau^2 / 2 = gap, in sqrt(d/g); None if it does not close within `dt`.
pub fn closing_time(gap: f64, v_n: f64, a_n: f64, dt: f64) -> Option<f64> {
    if gap <= 0.0 {
        return Some(0.0);
    }
    let tau = if a_n.abs() < 1e-12 {
        gap / v_n
    } else {
        let disc = v_n * v_n + 2.0 * a_n * gap;
        if disc < 0.0 {
            return None;
        }
        // The stable root of a_n tau^2 / 2 + v_n tau - gap = 0.
        2.0 * gap / (v_n + disc.sqrt())
    };
    (tau <= dt).then_some(tau)
}

/// Default of [`ContactHooks::fresh_friction_margin`]: the cap only has to exceed the Walton
/// impulse, which the target velocity already bounds; the margin covers substep normal
/// impulses smaller than m v_n (measured by `grainspread bench contacts`).
pub const FRESH_FRICTION_MARGIN: f64 = 2.0;

/// Least approach speed |v_n| of a rebuilt contact (`ContactHooks::contacts_rebuilt`) taken as an
/// impact, in sqrt(g d): well above what a lasting contact reaches in a step, (1 + Gamma) g dt
/// (0.05 in the preparation's shake at Gamma 4.38, dt 0.01).
pub const REBUILT_IMPACT_SPEED: f64 = 0.1;

/// m_eff / m_t for two solid spheres (or a solid sphere and a fixed body) touching at their
/// surfaces: 1 + m_eff sum(r_i^2 / I_i) = 7/2.
const TANGENTIAL_MASS_RATIO: f64 = 3.5;

impl ContactHooks {
    /// The hooks of a scenario's contact laws, in mode `Full`.
    pub fn new(c: &Contacts) -> ContactHooks {
        ContactHooks {
            grain_grain: c.grain_grain,
            grain_plate: c.grain_plate,
            grain_wall: ContactLaw {
                e_n: c.grain_grain.e_n,
                e_t: 0.0,
                mu_p: 0.0,
            },
            mode: HookMode::Full,
            fresh_friction_margin: FRESH_FRICTION_MARGIN,
            dt: 0.01,
            timer: None,
            full_grain_grain: true,
            impact_speed: 0.0,
            plate_impact_speed: 0.0,
            contacts_rebuilt: false,
            restitution_at_impact: false,
            body_force: Vector::new(0.0, 0.0, -1.0),
        }
    }

    /// The same laws with the time step of the solver.
    pub fn with_dt(mut self, dt: f64) -> ContactHooks {
        self.dt = dt;
        self
    }

    /// The same laws with another mode.
    pub fn with_mode(mut self, mode: HookMode) -> ContactHooks {
        self.mode = mode;
        self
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

    /// The least approach speed of a new contact treated as an impact for a pair of collider
    /// kinds, in sqrt(g d): `impact_speed`, or for grain/plate pairs the larger of it and
    /// `plate_impact_speed` (the pair kinds as in [`Self::law`]).
    pub fn impact_speed(&self, a: ColliderKind, b: ColliderKind) -> f64 {
        use ColliderKind::*;
        match (a, b) {
            (Grain, Grain) | (Wall, _) | (_, Wall) => self.impact_speed,
            _ => self.impact_speed.max(self.plate_impact_speed),
        }
    }
}

impl PhysicsHooks for ContactHooks {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        match &self.timer {
            None => self.modify(ctx),
            Some(t) => {
                let t0 = std::time::Instant::now();
                self.modify(ctx);
                let ns = t0.elapsed().as_nanos() as u64;
                t.fetch_add(ns, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }
}

impl ContactHooks {
    /// The hook proper (see the type's doc). rapier calls it for every manifold of a hooked
    /// pair, also those with no solver contact or only lasting ones: it returns at once without
    /// a solver contact, and sets the pair's law before it builds the balls' states, which only
    /// a new contact needs.
    fn modify(&self, ctx: &mut ContactModificationContext) {
        let bodies = ctx.bodies;
        let colliders = ctx.colliders;
        let (c1, c2) = (ctx.collider1, ctx.collider2);
        let (b1, b2) = (ctx.rigid_body1, ctx.rigid_body2);
        let Some(m) = ctx.rigid_mut() else {
            return;
        };
        // A pair inside the broad phase's margins but beyond the prediction distance: the solver
        // sees no contact of it, so there is nothing to set.
        if m.solver_contacts.is_empty() {
            return;
        }
        let (u1, u2) = (colliders[c1].user_data, colliders[c2].user_data);
        let (k1, k2) = (
            ColliderKind::from_user_data(u1),
            ColliderKind::from_user_data(u2),
        );
        let law = *self.law(k1, k2);
        let full = self.mode == HookMode::Full
            && (self.full_grain_grain || (k1, k2) != (ColliderKind::Grain, ColliderKind::Grain));
        // Periodic y: a body carrying part of a grain (see dynamics::periodic); 1 otherwise.
        let split = super::periodic::split_mass_ratio(bodies, [u1, u2], [b1, b2]);
        *m.restitution = law.e_n as Real;
        *m.friction = law.mu_p as Real;
        if split != 1.0 {
            super::periodic::compensate(m, split);
        }
        let vel = |h: Option<RigidBodyHandle>, p: Vector| {
            h.and_then(|h| bodies.get(h))
                .map_or(Vector::ZERO, |b| b.velocity_at_point(p))
        };
        if self.contacts_rebuilt {
            // rapier takes a contact without a stored impulse as new: one that closes slower than
            // a lasting contact can is a lasting one (no restitution, plain mu_p).
            let n = *m.normal;
            let lasting = m.solver_contacts.iter().all(|c| {
                let v_n = (vel(b1, c.anchor1) - vel(b2, c.anchor2)).dot(n);
                (v_n.abs() as f64) < REBUILT_IMPACT_SPEED
            });
            if lasting {
                *m.restitution = 0.0;
                return;
            }
        }
        // A contact is new when it bore no load in the previous step (rapier's own test).
        let is_new = |c: &SolverContact| {
            m.manifold
                .points
                .get(c.contact_indices()[0] as usize)
                .is_none_or(|p| p.data.impulse == 0.0)
        };
        if !m.solver_contacts.iter().any(is_new) {
            return;
        }
        if self.restitution_at_impact && *m.restitution > 0.0 {
            // The pair's relative acceleration along the normal: the body force moves free
            // bodies only, so grain/grain pairs have none and a grain meets the plate with it.
            let free = |h: Option<RigidBodyHandle>| {
                h.and_then(|h| bodies.get(h))
                    .is_some_and(|b| b.is_dynamic())
            };
            let f = |h| {
                if free(h) {
                    self.body_force
                } else {
                    Vector::ZERO
                }
            };
            let n = *m.normal;
            let a_n = (f(b1) - f(b2)).dot(n) as f64;
            // The fastest new contact's approach speed at the step's start and when it closes.
            let mut fastest: Option<(f64, f64)> = None;
            for c in m.solver_contacts.iter().filter(|c| is_new(c)) {
                let v_n = (vel(b1, c.anchor1) - vel(b2, c.anchor2)).dot(n) as f64;
                if v_n <= 0.0 || fastest.is_some_and(|(v, _)| v >= v_n) {
                    continue;
                }
                if let Some(tau) = closing_time(c.dist as f64, v_n, a_n, self.dt) {
                    fastest = Some((v_n, v_n + a_n * tau));
                }
            }
            if let Some((v_n, v_impact)) = fastest {
                *m.restitution *= (v_impact / v_n).max(0.0) as Real;
            }
        }
        if !full {
            return;
        }
        let ball = |h: ColliderHandle| {
            let co = &colliders[h];
            let r = co.shape().as_ball()?.radius;
            let centre = co.translation();
            let body = co.parent().and_then(|b| bodies.get(b));
            Some(BallState {
                centre,
                radius: r,
                vel: body.map_or(Vector::ZERO, |b| b.velocity_at_point(centre)),
                free: body.is_some_and(|b| b.is_dynamic()),
                // The whole grain's mass when the body carries part of it (periodic seam).
                mass: body.map_or(0.0, |b| b.mass()) / super::periodic::fraction(co.user_data),
            })
        };
        let mut spin_error = Vector::ZERO;
        // Two spheres (grain/grain, grain/bump): the normal of a new contact is taken at the time
        // of impact within the step (centres moving on straight lines), not from the positions
        // at the start of the step, which in oblique impacts are offset by v_t times up to dt.
        if m.solver_contacts.len() == 1 {
            if let (Some(s1), Some(s2)) = (ball(c1), ball(c2)) {
                if let Some((n, gap, o)) = impact_normal(&s1, &s2, self.dt) {
                    // Lever point: exact for the free body when the other is fixed, the offset
                    // o split in half between two free grains.
                    let lambda = match (s1.free, s2.free) {
                        (true, false) => 0.0,
                        (false, true) => -1.0,
                        _ => -0.5,
                    };
                    let p = s1.centre + n * s1.radius + o * lambda;
                    spin_error = restitution_spin_error(
                        &s1,
                        &s2,
                        p - s1.centre,
                        p - s2.centre,
                        n,
                        law.e_n as Real,
                    );
                    let c = &mut m.solver_contacts[0];
                    c.anchor1 = p - n * (0.5 * gap);
                    c.anchor2 = p + n * (0.5 * gap);
                    c.dist = gap;
                    *m.normal = n;
                }
            }
        }
        let n = *m.normal;
        let impact_speed = self.impact_speed(k1, k2);
        let mut fresh = false;
        let slide = law.mu_p * (1.0 + law.e_n) * TANGENTIAL_MASS_RATIO;
        for c in m.solver_contacts.iter_mut() {
            if !is_new(c) {
                continue;
            }
            let v = vel(b1, c.anchor1) - vel(b2, c.anchor2);
            let v_n = v.dot(n);
            if (v_n.abs() as f64) < impact_speed {
                continue;
            }
            fresh = true;
            let v_t = v - n * v_n;
            let speed = v_t.length() as f64;
            if speed > 0.0 {
                let impulse = ((1.0 + law.e_t) * speed).min(slide * v_n.abs() as f64);
                let out = v_t * (1.0 - impulse / speed) as Real;
                c.tangent_velocity = spin_error - out;
            }
        }
        if fresh {
            *m.friction = (self.fresh_friction_margin * law.mu_p * (1.0 + law.e_n)) as Real;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::closing_time;

    #[test]
    fn the_closing_time_solves_the_gap_under_constant_acceleration_within_the_step() {
        // Touching: at once. No acceleration: gap / v.
        assert_eq!(closing_time(-1e-3, 0.1, 1.0, 0.01), Some(0.0));
        assert!((closing_time(5e-4, 0.1, 0.0, 0.01).unwrap() - 5e-3).abs() < 1e-12);
        // Falling: 0.05 tau + tau^2 / 2 = 2e-4 gives tau = 0.003823.
        let tau = closing_time(2e-4, 0.05, 1.0, 0.01).unwrap();
        assert!((0.05 * tau + 0.5 * tau * tau - 2e-4).abs() < 1e-15, "{tau}");
        // Decelerating so that the gap never closes, or closing after the step: none.
        assert_eq!(closing_time(1e-3, 0.01, -1.0, 0.01), None);
        assert_eq!(closing_time(1e-3, 0.05, 0.0, 0.01), None);
    }
}
