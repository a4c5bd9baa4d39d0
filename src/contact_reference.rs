//! The measuring stick for single collisions: the study's soft-sphere contact (linear
//! spring-dashpot, tangential spring with history, Coulomb cap, rotation) integrated with a tiny
//! step for ONE binary collision. Not a second simulator: one function, [`collide`], used by the
//! contact-fidelity tests and `grainspread bench contacts` to say what rapier's rigid contacts
//! plus the hooks should produce.
//!
//! Model (study, see `droplet-study.md`), for grain a against partner b, n the unit vector from
//! b to a, overlap delta = r_a + r_b - |x_a - x_b| (or r_a - z_a on the flat plate z = 0):
//! - normal force on a: F_n = k_n delta - gamma_n v_n (v_n = relative normal velocity, < 0 when
//!   approaching); not clipped at zero, so the contact ends when delta returns to 0, after
//!   t_n = pi (k_n/m_eff - (gamma_n/(2 m_eff))^2)^(-1/2), with e_n = exp(-gamma_n t_n/(2 m_eff))
//!   exactly;
//! - tangential force on a: F_t = -(k_t xi + gamma_t v_t), xi = integral of the contact-point
//!   tangential velocity v_t (kept in the tangent plane), truncated so |F_t| <= mu_p |F_n|
//!   (xi is then reset to the truncated force, Cundall-Strack / LAMMPS style);
//! - 7 k_t (pi^2 + ln(e_n)^2) = 2 k_n (pi^2 + ln(e_t)^2) (equal normal and tangential contact
//!   times), and gamma_t chosen, as the study leaves it open, so that the tangential oscillator
//!   of effective mass m_t = (1/m_a + 1/m_b + r_a^2/I_a + r_b^2/I_b)^(-1) = 2/7 m_eff has
//!   restitution e_t over that time: a sticking contact leaves with v_t = -e_t v_t(in);
//! - gamma_n and gamma_t are set per pair from its m_eff, so e_n and e_t are the scenario's
//!   values for every pair (a polydisperse choice the study does not spell out).
//!
//! Units: d = m = g = 1; no gravity during the collision (the collision lasts ~5e-3).

use nalgebra::Vector3;
use std::f64::consts::PI;

type V3 = Vector3<f64>;

/// The study's soft contact law for one pair kind.
#[derive(Debug, Clone, Copy)]
pub struct SoftLaw {
    /// Normal stiffness k_n, in m g / d (study: 2e5).
    pub k_n: f64,
    /// Normal restitution e_n.
    pub e_n: f64,
    /// Tangential restitution e_t.
    pub e_t: f64,
    /// Coulomb friction mu_p.
    pub mu_p: f64,
}

/// A solid sphere of the reference collision (moment of inertia 2/5 m r^2).
#[derive(Debug, Clone, Copy)]
pub struct Ball {
    /// Radius, in d.
    pub radius: f64,
    /// Mass, in m.
    pub mass: f64,
    /// Centre, in d.
    pub pos: V3,
    /// Velocity, in sqrt(g d).
    pub vel: V3,
    /// Angular velocity, in sqrt(g/d).
    pub spin: V3,
}

/// What grain a collides with.
#[derive(Debug, Clone, Copy)]
pub enum Partner {
    /// Another free grain.
    Grain(Ball),
    /// A fixed sphere (a plate bump): infinite mass, no rotation.
    Bump { radius: f64, pos: V3 },
    /// The flat plate z = 0 (fixed).
    Flat,
}

/// The outcome of one collision.
#[derive(Debug, Clone, Copy)]
pub struct Outcome {
    /// Grain a after the collision.
    pub a: Ball,
    /// The partner after the collision (unchanged if fixed).
    pub b: Partner,
    /// Unit normal from b to a at separation.
    pub normal: V3,
    /// Relative normal velocity (a - b) . n at separation, > 0 separating, in sqrt(g d).
    pub v_n: f64,
    /// Relative contact-point tangential velocity of a against b at separation, in sqrt(g d).
    pub v_t: V3,
    /// Contact duration, in sqrt(d/g).
    pub duration: f64,
    /// Whether the Coulomb cap was hit at some point of the contact.
    pub slid: bool,
}

/// Relative contact geometry and velocities of a against b: (n, overlap, v_rel at the contact
/// point, lever arm of a, lever arm of b).
fn contact(a: &Ball, b: &Partner) -> (V3, f64, V3, V3, V3) {
    let (n, delta, rb, vb, wb) = match b {
        Partner::Grain(g) => {
            let d = a.pos - g.pos;
            let l = d.norm();
            (d / l, a.radius + g.radius - l, g.radius, g.vel, g.spin)
        }
        Partner::Bump { radius, pos } => {
            let d = a.pos - pos;
            let l = d.norm();
            (
                d / l,
                a.radius + radius - l,
                *radius,
                V3::zeros(),
                V3::zeros(),
            )
        }
        Partner::Flat => (V3::z(), a.radius - a.pos.z, 0.0, V3::zeros(), V3::zeros()),
    };
    let arm_a = -a.radius * n;
    let arm_b = rb * n;
    let v = (a.vel + a.spin.cross(&arm_a)) - (vb + wb.cross(&arm_b));
    (n, delta, v, arm_a, arm_b)
}

fn split(v: V3, n: V3) -> (f64, V3) {
    let vn = v.dot(&n);
    (vn, v - vn * n)
}

/// Integrates one collision of `a` with `b` under `law`, starting where they touch (the caller
/// places them at zero overlap, approaching), with `steps_per_contact` steps per contact time
/// t_n (velocity Verlet; 2000 gives e_n to ~1e-5). Returns the state at separation.
///
/// Panics if the bodies are not approaching at contact (a test-helper precondition).
pub fn collide(a: Ball, b: Partner, law: &SoftLaw, steps_per_contact: u32) -> Outcome {
    let (m_b, i_b) = match b {
        Partner::Grain(g) => (g.mass, 0.4 * g.mass * g.radius * g.radius),
        _ => (f64::INFINITY, f64::INFINITY),
    };
    let i_a = 0.4 * a.mass * a.radius * a.radius;
    let m_eff = 1.0 / (1.0 / a.mass + 1.0 / m_b);
    let arm_b_len = match b {
        Partner::Grain(g) => g.radius,
        Partner::Bump { radius, .. } => radius,
        Partner::Flat => 0.0,
    };
    let m_t =
        1.0 / (1.0 / a.mass + 1.0 / m_b + a.radius * a.radius / i_a + arm_b_len * arm_b_len / i_b);
    let (bn, bt) = (-law.e_n.ln(), -law.e_t.max(1e-12).ln());
    let w0n = (law.k_n / m_eff).sqrt();
    let eta_n = bn * w0n / (PI * PI + bn * bn).sqrt();
    let gamma_n = 2.0 * m_eff * eta_n;
    let k_t = 2.0 * law.k_n * (PI * PI + bt * bt) / (7.0 * (PI * PI + bn * bn));
    let w0t = (k_t / m_t).sqrt();
    let eta_t = bt * w0t / (PI * PI + bt * bt).sqrt();
    let gamma_t = 2.0 * m_t * eta_t;
    let t_n = PI / (w0n * w0n - eta_n * eta_n).sqrt();
    let dt = t_n / steps_per_contact as f64;

    let (_, _, v0, _, _) = contact(&a, &b);
    let (n0, _, _, _, _) = contact(&a, &b);
    assert!(
        v0.dot(&n0) < 0.0,
        "reference collision: bodies not approaching"
    );

    let mut a = a;
    let mut b = b;
    let mut xi = V3::zeros();
    let mut slid = false;
    // Forces and torques on a (and the reaction on b) for the current state, updating xi.
    let forces = |a: &Ball, b: &Partner, xi: &mut V3, slid: &mut bool, h: f64| {
        let (n, delta, v, arm_a, arm_b) = contact(a, b);
        let (vn, vt) = split(v, n);
        if delta <= 0.0 {
            return (V3::zeros(), V3::zeros(), V3::zeros(), false);
        }
        // Keep the history in the tangent plane, with its length.
        let len = xi.norm();
        *xi -= xi.dot(&n) * n;
        let l2 = xi.norm();
        if l2 > 0.0 {
            *xi *= len / l2;
        }
        *xi += vt * h;
        let f_n = law.k_n * delta - gamma_n * vn;
        let mut f_t = -(k_t * *xi + gamma_t * vt);
        let cap = law.mu_p * f_n.abs();
        let ft = f_t.norm();
        if ft > cap {
            *slid = true;
            f_t *= cap / ft;
            *xi = -(f_t + gamma_t * vt) / k_t;
        }
        let f = f_n * n + f_t;
        let torque_a = arm_a.cross(&f_t);
        let torque_b = arm_b.cross(&(-f_t));
        (f, torque_a, torque_b, true)
    };
    // Velocity Verlet: the force is evaluated at the new positions with half-step velocities.
    let (mut f, mut ta, mut tb, _) = forces(&a, &b, &mut xi, &mut slid, 0.0);
    let mut t = 0.0;
    let mut touched = false;
    loop {
        a.vel += f * (0.5 * dt / a.mass);
        a.spin += ta * (0.5 * dt / i_a);
        a.pos += a.vel * dt;
        if let Partner::Grain(g) = &mut b {
            g.vel -= f * (0.5 * dt / g.mass);
            g.spin += tb * (0.5 * dt / i_b);
            g.pos += g.vel * dt;
        }
        let (nf, nta, ntb, in_contact) = forces(&a, &b, &mut xi, &mut slid, dt);
        f = nf;
        ta = nta;
        tb = ntb;
        a.vel += f * (0.5 * dt / a.mass);
        a.spin += ta * (0.5 * dt / i_a);
        if let Partner::Grain(g) = &mut b {
            g.vel -= f * (0.5 * dt / g.mass);
            g.spin += tb * (0.5 * dt / i_b);
        }
        t += dt;
        touched |= in_contact;
        if (touched && !in_contact) || t > 20.0 * t_n {
            break;
        }
    }
    let (n, _, v, _, _) = contact(&a, &b);
    let (v_n, v_t) = split(v, n);
    // Separation happened during the last step: t - dt/2 is within dt/2 of it.
    Outcome {
        a,
        b,
        normal: n,
        v_n,
        v_t,
        duration: t - 0.5 * dt,
        slid,
    }
}

/// The rigid-contact limit of the same collision (Walton's three-parameter model): normal
/// impulse J_n = m_eff (1 + e_n) |v_n|, tangential impulse the smaller of the sticking one
/// m_t (1 + e_t) |v_t| and mu_p J_n. Returns the outgoing contact-point tangential speed
/// (signed along the incoming one: negative = reversed) for incoming normal approach speed
/// `v_n` > 0 and tangential speed `v_t` >= 0, with m_t / m_eff = 2/7 for solid spheres.
pub fn walton_v_t_out(law: &SoftLaw, v_n: f64, v_t: f64) -> f64 {
    let stick = (1.0 + law.e_t) * v_t;
    let slide = law.mu_p * (1.0 + law.e_n) * v_n * 3.5;
    v_t - stick.min(slide)
}
