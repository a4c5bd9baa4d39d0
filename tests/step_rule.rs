//! The time-step rule (`solver.dt_rule: true`): at a measured Gamma its row, between two the
//! more cautious, outside none (exit 2 naming the field and why); a scenario's own step stays;
//! `--set drive.gamma` takes the rule again at the new Gamma; unset, nothing is serialized.

use grainspread::scenario::step_rule::{
    describe, resolve_with, unresolve_with, StepRow, StepRule, RULE_RON,
};
use grainspread::scenario::{overrides, parse_str, Scenario};
use std::process::Command;

fn row(gamma: f64, dt: f64, substeps: u32) -> StepRow {
    StepRow {
        gamma,
        dt,
        substeps,
        soft_ccd: 0.1,
        contact_damping: 2.0,
    }
}

/// Measured at 1.10 (dt 0.03 / 6) and 2.47 (dt 0.025 / 8).
fn rule() -> StepRule {
    StepRule::parse(
        "(rows: [(gamma: 2.47, dt: 0.025, substeps: 8, soft_ccd: 0.1, contact_damping: 2.0),
                 (gamma: 1.10, dt: 0.03, substeps: 6, soft_ccd: 0.1, contact_damping: 2.0)])",
    )
    .unwrap()
}

fn quick_with(solver_extra: &str, gamma: f64) -> Scenario {
    let mut s = parse_str(grainspread::scenario::QUICK_RON, "quick").unwrap();
    s.drive.gamma = Some(gamma);
    s.drive.omega = None;
    s.solver = ron::from_str(&format!("({solver_extra})")).unwrap();
    s
}

fn step(s: &Scenario) -> (f64, u32, f64, f64) {
    let v = &s.solver;
    (v.dt, v.substeps, v.soft_ccd, v.contact_damping)
}

#[test]
fn the_step_at_a_gamma_between_and_outside_the_measured_ones() {
    let r = rule();
    assert_eq!(r.step_at(1.10).unwrap(), row(1.10, 0.03, 6));
    assert_eq!(r.step_at(2.47).unwrap(), row(2.47, 0.025, 8));
    // Between: the smaller dt of the two neighbours.
    assert_eq!(r.step_at(1.58).unwrap(), row(1.58, 0.025, 8));
    for outside in [0.39, 6.32] {
        let e = r.step_at(outside).unwrap_err();
        assert!(
            e.contains(&format!("no step measured for Gamma {outside}")),
            "{e}"
        );
        assert!(e.contains("1.1 to 2.47"), "{e}");
    }
    // Equal dt: the more substeps.
    let tie = StepRule {
        rows: vec![row(1.0, 0.03, 6), row(2.0, 0.03, 8)],
    };
    assert_eq!(tie.step_at(1.5).unwrap().substeps, 8);
}

#[test]
fn a_scenario_takes_the_rules_step_unless_it_sets_its_own() {
    let r = rule();
    let mut s = quick_with("dt_rule: true", 2.47);
    resolve_with(&mut s, &r).unwrap();
    assert_eq!(step(&s), (0.025, 8, 0.1, 2.0));
    // Resolving again changes nothing (a stored resolved scenario reads back as it ran).
    let again = s.clone();
    resolve_with(&mut s, &r).unwrap();
    assert_eq!(s, again);
    // A step set by hand stays, whole.
    let mut hand = quick_with("dt_rule: true, dt: 0.02", 2.47);
    resolve_with(&mut hand, &r).unwrap();
    assert_eq!(step(&hand), (0.02, 4, 0.0, 10.0));
    let mut hand = quick_with("dt_rule: true, contact_damping: 5.0", 2.47);
    resolve_with(&mut hand, &r).unwrap();
    assert_eq!(step(&hand), (0.01, 4, 0.0, 5.0));
    // Without dt_rule the rule is not read.
    let mut plain = quick_with("", 6.32);
    resolve_with(&mut plain, &r).unwrap();
    assert_eq!(step(&plain), (0.01, 4, 0.0, 10.0));
    // No step at that Gamma: refused, naming the field.
    let mut far = quick_with("dt_rule: true", 6.32);
    let (field, msg) = resolve_with(&mut far, &r).unwrap_err();
    assert_eq!(field, "solver.dt_rule");
    assert!(msg.contains("Gamma 6.32"), "{msg}");
    // Gamma given as omega: a w^2.
    let mut w = quick_with("dt_rule: true", 1.0);
    w.drive.gamma = None;
    w.drive.omega = Some(2.47f64.sqrt());
    resolve_with(&mut w, &r).unwrap();
    assert_eq!(step(&w).0, 0.025);
}

#[test]
fn unresolving_gives_back_the_default_step_only_where_the_rule_set_it() {
    let r = rule();
    let mut s = quick_with("dt_rule: true", 1.10);
    resolve_with(&mut s, &r).unwrap();
    let mut tree = serde_json::to_value(&s).unwrap();
    unresolve_with(&mut tree, &r);
    // Another Gamma, then the rule again: 2.47's step.
    tree["drive"]["gamma"] = 2.47.into();
    let mut back: Scenario = serde_json::from_value(tree).unwrap();
    assert_eq!(step(&back), (0.01, 4, 0.0, 10.0));
    resolve_with(&mut back, &r).unwrap();
    assert_eq!(step(&back), (0.025, 8, 0.1, 2.0));
    // A hand-set step is left as it is.
    let hand = quick_with("dt_rule: true, dt: 0.02", 1.10);
    let mut tree = serde_json::to_value(&hand).unwrap();
    unresolve_with(&mut tree, &r);
    assert_eq!(tree["solver"]["dt"], 0.02);
}

#[test]
fn unset_the_rule_changes_no_serialized_scenario() {
    let s = parse_str(grainspread::scenario::QUICK_RON, "quick").unwrap();
    assert!(!s.solver.dt_rule);
    assert!(!s.to_ron().contains("dt_rule"));
    assert_eq!(describe(&s), None);
    let mut on = s.clone();
    on.solver.dt_rule = true;
    assert!(on.to_ron().contains("dt_rule: true"));
}

/// The embedded rule, through the scenario reader and `--set`.
#[test]
fn the_embedded_rule_is_taken_by_the_reader_and_after_overrides() {
    let embedded = StepRule::parse(RULE_RON).unwrap();
    assert!(!embedded.rows.is_empty());
    let first = embedded.rows[0];
    let text = grainspread::scenario::QUICK_RON
        .replace("gamma: 1.10,", &format!("gamma: {:?},", first.gamma));
    let text = strip_step(&text);
    let s = parse_str(&text, "quick+rule").unwrap();
    assert_eq!(
        step(&s),
        (
            first.dt,
            first.substeps,
            first.soft_ccd,
            first.contact_damping
        )
    );
    assert!(describe(&s)
        .unwrap()
        .starts_with("the rule's step at Gamma"));
    // A Gamma far outside every measured one: refused by --set, naming it.
    let e = overrides::apply(&s, &["drive.gamma=60.0".to_string()]).unwrap_err();
    assert!(e.message.contains("field `solver.dt_rule`"), "{e}");
    assert!(e.message.contains("no step measured for Gamma 60"), "{e}");
    assert!(e.file.contains("--set drive.gamma=60.0"), "{e}");
    // Set by hand after the rule: a --set of dt keeps the scenario's own step.
    let hand = overrides::apply(&s, &["solver.dt=0.005".to_string()]).unwrap();
    assert_eq!(hand.solver.dt, 0.005);
    assert!(describe(&hand).unwrap().starts_with("set by hand"));
}

/// The quick scenario with `dt_rule: true` and without its own dt and substeps.
fn strip_step(text: &str) -> String {
    assert!(text.contains("        dt: 0.01,\n") && text.contains("        substeps: 4,\n"));
    text.replacen("        dt: 0.01,\n", "", 1)
        .replacen("        substeps: 4,\n", "", 1)
        .replacen("solver: (", "solver: (dt_rule: true, ", 1)
}

#[test]
fn check_exits_2_where_the_rule_has_no_step() {
    let dir = std::env::temp_dir().join(format!("grainspread-step-rule-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("far.ron");
    let text = strip_step(grainspread::scenario::QUICK_RON);
    std::fs::write(&p, text.replace("gamma: 1.10,", "gamma: 60.0,")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["check", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("far.ron:") && err.contains("solver.dt_rule"),
        "{err}"
    );
    assert!(err.contains("no step measured for Gamma 60"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The rule sets the driven run's step only: a prepared run at a Gamma the rule covers pours and
/// settles at the default's step, with the heap (and its cache key) of the same scenario without
/// the rule, and is accepted, where the same step set by hand would pour at dt 0.03 and is
/// refused by the fall's limit.
#[test]
fn the_preparation_keeps_the_default_step_under_the_rule() {
    use grainspread::io::heap_file::preparation_hash;
    use grainspread::scenario::dt_limit::DtLimit;
    use grainspread::scenario::settling;
    let embedded = StepRule::embedded();
    // The measured Gamma whose step is not the default's (the rule's point).
    let row = *embedded
        .rows
        .iter()
        .find(|r| r.dt != 0.01)
        .expect("the rule holds a step larger than the default");
    let text = std::fs::read_to_string("validation/full/lambda_1_gamma_2.47.ron")
        .unwrap()
        .replace("gamma: 2.47,", &format!("gamma: {:?},", row.gamma));
    let file = parse_str(&text, "full 2.47").unwrap();
    assert_eq!(file.start, grainspread::scenario::Start::Prepared);
    let set = |v: &str| overrides::apply(&file, &[format!("solver.dt_rule={v}")]).unwrap();
    let (plain, ruled) = (set("false"), set("true"));
    assert_eq!(step(&plain), (0.01, 4, 0.0, 10.0));
    assert_eq!(
        step(&ruled),
        (row.dt, row.substeps, row.soft_ccd, row.contact_damping)
    );
    assert!(grainspread::scenario::step_rule::took_rule(&ruled));
    assert_eq!(settling::solver(&ruled), settling::solver(&plain));
    assert_eq!(settling::dt(&ruled), 0.01);
    assert_eq!(preparation_hash(&ruled), preparation_hash(&plain));
    assert_eq!(DtLimit::of(&ruled).refusal(&ruled), None);
    // The same step by hand: the preparation would pour at it, beyond the fall's limit.
    let hand = Scenario {
        solver: grainspread::scenario::Solver {
            dt_rule: false,
            ..ruled.solver.clone()
        },
        ..ruled.clone()
    };
    assert!(!grainspread::scenario::step_rule::took_rule(&hand));
    assert_eq!(settling::dt(&hand), row.dt);
    let (field, msg) = DtLimit::of(&hand).refusal(&hand).unwrap();
    assert_eq!(field, "solver.dt", "{msg}");
    assert!(msg.contains("settling uses solver.dt"), "{msg}");
}
