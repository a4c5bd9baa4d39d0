//! The soft-sphere measuring stick (`grainspread::contact_reference::collide`) against the known
//! limits of the study's spring-dashpot: e_n from its damping, -e_t in sticking, the Coulomb
//! impulse mu_p J_n in sliding (with the matching spin), for equal, polydisperse, flat and bump
//! partners.

use grainspread::contact_reference::{collide, Ball, Outcome, Partner, SoftLaw};
use nalgebra::Vector3;
use std::f64::consts::PI;

const GG: SoftLaw = SoftLaw {
    k_n: 2e5,
    e_n: 0.972,
    e_t: 0.25,
    mu_p: 0.5,
};
const GP: SoftLaw = SoftLaw {
    k_n: 2e5,
    e_n: 0.8,
    e_t: 0.35,
    mu_p: 0.5,
};

fn ball(d: f64, z: f64, vel: [f64; 3]) -> Ball {
    let r = d / 2.0;
    Ball {
        radius: r,
        mass: 6.0 / PI * 4.0 / 3.0 * PI * r.powi(3),
        pos: Vector3::new(0.0, 0.0, z),
        vel: Vector3::from(vel),
        spin: Vector3::zeros(),
    }
}

/// Grain a (diameter d_a) hits partner `kind` with relative velocity (v_t, 0, -v_n).
fn hit(kind: &str, d_a: f64, v_n: f64, v_t: f64) -> (Outcome, SoftLaw, f64) {
    hit_with(kind, d_a, v_n, v_t, f64::NAN)
}

/// As `hit`, with mu_p replaced when `mu_p` is not NaN.
fn hit_with(kind: &str, d_a: f64, v_n: f64, v_t: f64, mu_p: f64) -> (Outcome, SoftLaw, f64) {
    let pick = |l: SoftLaw| {
        if mu_p.is_nan() {
            l
        } else {
            SoftLaw { mu_p, ..l }
        }
    };
    let (gg, gp) = (pick(GG), pick(GP));
    let r_a = d_a / 2.0;
    match kind {
        "grain" | "poly" => {
            let d_b: f64 = if kind == "grain" { 1.0 } else { 1.2 };
            let (ma, mb) = (d_a.powi(3), d_b.powi(3));
            let fa = mb / (ma + mb);
            let fb = -ma / (ma + mb);
            let a = ball(d_a, 0.0, [v_t * fa, 0.0, -v_n * fa]);
            let b = ball(d_b, -(r_a + d_b / 2.0), [v_t * fb, 0.0, -v_n * fb]);
            let m_eff = ma * mb / (ma + mb);
            (collide(a, Partner::Grain(b), &gg, 2000), gg, m_eff)
        }
        "flat" => {
            let a = ball(d_a, r_a, [v_t, 0.0, -v_n]);
            (collide(a, Partner::Flat, &gp, 2000), gp, d_a.powi(3))
        }
        _ => {
            let a = ball(d_a, r_a + 0.25, [v_t, 0.0, -v_n]);
            let bump = Partner::Bump {
                radius: 0.25,
                pos: Vector3::zeros(),
            };
            (collide(a, bump, &gp, 2000), gp, d_a.powi(3))
        }
    }
}

#[test]
fn head_on_restitution_is_e_n_from_the_damping() {
    for kind in ["grain", "poly", "flat", "bump"] {
        let d_a = if kind == "poly" { 0.8 } else { 1.0 };
        for v_n in [0.05, 0.2, 1.0, 5.0] {
            let (o, law, _) = hit(kind, d_a, v_n, 0.0);
            let e = o.v_n / v_n;
            assert!((e - law.e_n).abs() < 1e-3, "{kind} v_n {v_n}: e_n {e}");
            // Contact time t_n ~ 5e-3 (study), independent of speed.
            assert!(
                o.duration > 2e-3 && o.duration < 1e-2,
                "{kind}: t {}",
                o.duration
            );
        }
    }
}

#[test]
fn sticking_contacts_leave_with_minus_e_t_times_v_t() {
    // Without the Coulomb cap the tangential spring-dashpot, whose half period equals the
    // normal contact time, reverses the contact-point velocity with its restitution e_t.
    for kind in ["grain", "poly", "flat", "bump"] {
        let d_a = if kind == "poly" { 0.8 } else { 1.0 };
        // Slow, so the normal barely turns during the contact (v_t t_n / d ~ 1e-5).
        let (o, law, _) = hit_with(kind, d_a, 0.01, 0.002, 1e9);
        let ratio = o.v_t.x / 0.002;
        assert!(
            (ratio + law.e_t).abs() < 0.01 * law.e_t,
            "{kind}: v_t(out) / v_t(in) = {ratio}, want -{}",
            law.e_t
        );
        // With mu_p = 0.5 and v_t / v_n = 0.2 the cap still bites briefly at the end, where the
        // damped normal force passes through zero: the outcome stays within 10 % of -e_t.
        let (o, law, _) = hit(kind, d_a, 0.01, 0.002);
        let ratio = o.v_t.x / 0.002;
        assert!(
            (ratio + law.e_t).abs() < 0.1 * law.e_t,
            "{kind}, mu_p {}: v_t(out) / v_t(in) = {ratio}",
            law.mu_p
        );
    }
}

#[test]
fn sliding_contacts_get_the_coulomb_impulse_and_its_spin() {
    // v_t / v_n = 8: slides throughout, tangential impulse mu_p J_n, J_n = m_eff (1 + e_n) v_n.
    // Slow, so the normal barely turns during the contact.
    for kind in ["grain", "poly", "flat", "bump"] {
        let d_a = if kind == "poly" { 0.8 } else { 1.0 };
        let (v_n, v_t) = (0.01, 0.08);
        let (o, law, m_eff) = hit(kind, d_a, v_n, v_t);
        assert!(o.slid, "{kind}: must slide");
        let j_n = m_eff * (1.0 + law.e_n) * v_n;
        // Impulse on a from its change of linear momentum along x (a starts with fa v_t).
        let m_a = d_a.powi(3);
        let v_a0 = match kind {
            "grain" | "poly" => {
                let mb = if kind == "grain" {
                    1.0f64
                } else {
                    1.2f64.powi(3)
                };
                v_t * mb / (m_a + mb)
            }
            _ => v_t,
        };
        let j_t = -(o.a.vel.x - v_a0) * m_a;
        assert!(
            (j_t / (law.mu_p * j_n) - 1.0).abs() < 0.01,
            "{kind}: J_t / (mu_p J_n) = {}",
            j_t / (law.mu_p * j_n)
        );
        // The same impulse at lever arm r_a spins a up: I dw = r_a J_t.
        let r_a = d_a / 2.0;
        let i_a = 0.4 * m_a * r_a * r_a;
        let w = o.a.spin.y;
        assert!(
            (w * i_a / (r_a * j_t) - 1.0).abs() < 0.01,
            "{kind}: spin {w}"
        );
    }
}
