//! Rapier with the contact hook against the soft-sphere reference, one collision at a time
//! (`grainspread::validation::contact_fidelity`): outgoing tangential contact velocity across the
//! impact-angle sweep at the default setting, the sliding-friction fix, and that the measuring
//! stick sees the difference between hook modes. Every case is replayed at four arrival phases
//! within a step and the worst is kept.

use grainspread::scenario::{parse_str, HookMode, Scenario, QUICK_RON};
use grainspread::validation::contact_fidelity::{
    cases, rapier_at, rapier_worst, reference, v_t_tolerance, Case, PairKind, Setting, LEADS,
};

fn base() -> Scenario {
    parse_str(QUICK_RON, "quick.ron").unwrap()
}

/// The default setting of the embedded scenario.
fn default_setting(s: &Scenario) -> Setting {
    Setting {
        dt: s.solver.dt,
        substeps: s.solver.substeps,
        mode: s.solver.hooks.then_some(s.solver.hook_mode),
    }
}

const RATIOS: [f64; 8] = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0];

#[test]
fn tangential_outcome_within_the_bar_across_the_angle_sweep() {
    // Impact speeds |v| = 0.2 and 1 sqrt(g d) (droplet relative speeds are ~ a w <~ 1 to 2.5;
    // |v| = 2 and 5 are in `validation/contacts/contact_fidelity.md`, with where and why they miss).
    let s = base();
    let setting = default_setting(&s);
    assert_eq!(
        setting.mode,
        Some(HookMode::Full),
        "the default is the full hook"
    );
    let mut worst = (0.0, String::new());
    for c in cases(&[0.2, 1.0], &RATIOS) {
        let r = reference(&s, &c);
        let o = rapier_worst(&s, &c, &setting, &r);
        let err = (o.v_t - r.v_t).abs();
        let tol = v_t_tolerance(r.v_t);
        let what = format!(
            "{} v_n {:.3} ratio {}: v_t ref {:.4} rapier {:.4} (tol {:.3})",
            c.pair_label(),
            c.v_n,
            c.ratio,
            r.v_t,
            o.v_t,
            tol
        );
        assert!(err <= tol, "{what}");
        if err / tol > worst.0 {
            worst = (err / tol, what);
        }
    }
    eprintln!("worst error / tolerance {:.2}: {}", worst.0, worst.1);
}

#[test]
fn restitution_only_hook_misses_the_tangential_bar() {
    // The measuring stick is live: without e_t and the friction fix, rapier's plain friction
    // stops the contact point (v_t -> 0 instead of -e_t v_t) and slides too little.
    let s = base();
    let setting = Setting {
        mode: Some(HookMode::Restitution),
        ..default_setting(&s)
    };
    let c = Case {
        d_a: 1.0,
        partner: PairKind::Flat,
        v_n: 1.0,
        ratio: 1.0,
    };
    let r = reference(&s, &c);
    let o = rapier_at(&s, &c, &setting, 1.5, |_| {});
    assert!(
        (o.v_t - r.v_t).abs() > 3.0 * v_t_tolerance(r.v_t),
        "ref {} rapier {}",
        r.v_t,
        o.v_t
    );
}

/// Effective sliding friction of a grazing impact on the flat plate: the tangential impulse
/// over mu_p J_n, from the change of the contact-point velocity (m_t = 2/7 m).
fn sliding_friction_ratio(mode: HookMode) -> f64 {
    let s = base();
    let setting = Setting {
        mode: Some(mode),
        ..default_setting(&s)
    };
    let c = Case {
        d_a: 1.0,
        partner: PairKind::Flat,
        v_n: 1.0,
        ratio: 5.0,
    };
    let law = s.contacts.grain_plate;
    let j_n = 1.0 + law.e_n;
    let mut worst: f64 = 1.0;
    for lead in LEADS {
        let o = rapier_at(&s, &c, &setting, lead, |_| {});
        let j_t = (5.0 - o.v_t) * 2.0 / 7.0;
        let k = j_t / (law.mu_p * j_n);
        if (k - 1.0).abs() > (worst - 1.0).abs() {
            worst = k;
        }
    }
    worst
}

#[test]
fn sliding_impacts_get_coulomb_friction_with_the_full_hook() {
    // rapier alone: at most mu_p / (1 + e_n) (the cap uses the substep impulse that stops the
    // approach, less when a speculative contact closes part of the gap, never the restitution
    // impulse added after it); measured 0.45 at the worst arrival phase. The full hook: mu_p.
    let plain = sliding_friction_ratio(HookMode::Restitution);
    let e_n = base().contacts.grain_plate.e_n;
    assert!(
        plain * (1.0 + e_n) < 1.02 && plain < 0.6,
        "restitution-only: J_t / (mu_p J_n) = {plain}"
    );
    let fixed = sliding_friction_ratio(HookMode::Full);
    assert!(
        (fixed - 1.0).abs() < 0.02,
        "full hook: J_t / (mu_p J_n) = {fixed}"
    );
}

#[test]
fn impact_speed_keeps_real_impacts_and_gives_slow_new_contacts_coulomb_friction() {
    // `solver.impact_speed`: a new contact approaching slower than it is not treated as an
    // impact (no e_t, no raised friction cap): rapier's plain friction, as `Restitution`.
    let mut s = base();
    s.solver.impact_speed = 0.05;
    let full = default_setting(&base());
    let plain = Setting {
        mode: Some(HookMode::Restitution),
        ..full
    };
    let case = |v_n: f64| Case {
        d_a: 1.0,
        partner: PairKind::Flat,
        v_n,
        ratio: 5.0,
    };
    // A real impact (v_n 1 > 0.05): the outcome of the default hook, bit for bit.
    let fast = case(1.0);
    let (o, o0) = (
        rapier_at(&s, &fast, &full, 1.5, |_| {}),
        rapier_at(&base(), &fast, &full, 1.5, |_| {}),
    );
    assert_eq!(o.v_t, o0.v_t, "v_n 1: {o:?} against {o0:?}");
    // A slow new contact (v_n 0.02 < 0.05): plain friction, not Walton's outcome.
    let slow = case(0.02);
    let o = rapier_at(&s, &slow, &full, 1.5, |_| {});
    let p = rapier_at(&base(), &slow, &plain, 1.5, |_| {});
    let w = rapier_at(&base(), &slow, &full, 1.5, |_| {});
    assert!(
        (o.v_t - p.v_t).abs() < 1e-9,
        "v_n 0.02: {o:?} against plain {p:?}"
    );
    assert!(
        (w.v_t - p.v_t).abs() > 0.01,
        "the default hook differs there: Walton {w:?}, plain {p:?}"
    );
}
