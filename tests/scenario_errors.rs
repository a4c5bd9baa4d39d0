//! Scenario parsing: valid files parse; unknown fields, type errors and out-of-range values are
//! refused with file, line, column, field and the allowed range; the CLI exits with code 2.

mod common;
use common::quick_with;
use grainspread::scenario::{parse_str, ScenarioError, QUICK_RON};
use std::process::Command;

fn err(replacements: &[(&str, &str)]) -> ScenarioError {
    parse_str(&quick_with(replacements), "bad.ron").expect_err("must be refused")
}

#[test]
fn every_shipped_scenario_parses_and_round_trips() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "ron") {
            let text = std::fs::read_to_string(&path).unwrap();
            let s = parse_str(&text, &path.display().to_string()).unwrap();
            let again = parse_str(&s.to_ron(), "resolved").unwrap();
            assert_eq!(s, again, "{} does not round-trip", path.display());
        }
    }
    // The validation tiers' and benchmarks' scenarios load as `run` and `validate` load them
    // (every check, the preparation's pouring lattice under box.lz included).
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/validation");
    let mut n = 0;
    for tier in ["quick", "standard", "full", "settings", "scale", "peer"] {
        for entry in std::fs::read_dir(format!("{root}/{tier}")).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "ron") {
                if let Err(e) = grainspread::scenario::load_file(&path) {
                    panic!("{} does not load: {e}", path.display());
                }
                n += 1;
            }
        }
    }
    assert!(n >= 31, "{n} scenarios in validation/");
    let s = parse_str(QUICK_RON, "quick").unwrap();
    assert_eq!(s.name, "quick");
    assert_eq!(s.contacts.grain_plate.e_n, 0.8);
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let e = err(&[("seed: 1,", "seed: 1,\n    colour: 3,")]);
    assert_eq!(e.field, "colour", "{e}");
    assert_eq!(e.line, 9, "{e}");
    assert!(e.to_string().contains("bad.ron:9:5"), "{e}");
    let e = err(&[("dt: 0.01,", "dt: 0.01, substep: 2,")]);
    assert_eq!(e.field, "solver.substep", "{e}");
    assert!(e.message.contains("substep"), "{e}");
}

#[test]
fn type_error_names_the_field() {
    let e = err(&[("dt: 0.01,", "dt: \"fast\",")]);
    assert_eq!(e.field, "solver.dt", "{e}");
    assert!(e.line > 0 && e.to_string().contains("solver.dt"), "{e}");
}

#[test]
fn out_of_range_values_name_field_value_and_range() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("box: (lx: 300.0,", "box: (lx: -5.0,", "box.lx", "-5"),
        (
            "diameter_min: 0.8,",
            "diameter_min: -0.1,",
            "grains.diameter_min",
            "-0.1",
        ),
        (
            "grain_plate: (e_n: 0.8,",
            "grain_plate: (e_n: 1.5,",
            "contacts.grain_plate.e_n",
            "allowed: [0, 1]",
        ),
        (
            "grain_grain: (e_n: 0.972, e_t: 0.25, mu_p: 0.5)",
            "grain_grain: (e_n: 0.972, e_t: 0.25, mu_p: -0.2)",
            "contacts.grain_grain.mu_p",
            "-0.2",
        ),
        (
            "grain_plate: (e_n: 0.8, e_t: 0.35, mu_p: 0.5),",
            "grain_plate: (e_n: 0.8, e_t: 0.35, mu_p: 0.5), rolling: (grain_plate: 2.0),",
            "contacts.rolling.grain_plate",
            "allowed: [0, 1]",
        ),
        ("gamma: 1.10,", "gamma: 0.0,", "drive.gamma", "allowed: (0"),
        ("dt: 0.01,", "dt: 0.0,", "solver.dt", "allowed: (0"),
        ("dt: 0.01,", "dt: -0.01,", "solver.dt", "-0.01"),
        ("substeps: 4,", "substeps: 0,", "solver.substeps", "[1, 64]"),
        (
            "substeps: 4,",
            "substeps: 4, impact_speed: -0.1,",
            "solver.impact_speed",
            "allowed: [0, 10]",
        ),
        (
            "substeps: 4,",
            "substeps: 4, plate_impact_speed: 11.0,",
            "solver.plate_impact_speed",
            "allowed: [0, 10]",
        ),
        (
            "box: (lx: 300.0,",
            "box: (x_walls: 160.0, lx: 300.0,",
            "box.x_walls",
            "160",
        ),
        (
            "duration_periods: 20.0",
            "duration_periods: -1.0",
            "duration_periods",
            "-1",
        ),
        (
            "duration_periods: 20.0,",
            "duration_periods: 20.0, velocity_noise: -1e-4,",
            "velocity_noise",
            "allowed: [0, 1]",
        ),
        (
            "duration_periods: 20.0,",
            "duration_periods: 20.0, velocity_noise: 1e-4,",
            "velocity_noise",
            "settles the kicks away",
        ),
        (
            "duration_periods: 20.0,",
            "duration_periods: 20.0, analysis: (body_height: 0.0),",
            "analysis.body_height",
            "allowed: (0, 1000]",
        ),
        (
            "plate: Bumpy(lambda: 1.0)",
            "plate: Bumpy(lambda: -1.0)",
            "plate.lambda",
            "-1",
        ),
        (
            "heap: Count(3000)",
            "heap: Count(200000)",
            "grains.heap.Count",
            "wider than the box",
        ),
        (
            "heap: Count(3000)",
            "heap: Trapezoid(base_width: 295.0, top_width: 50.0, height: 5.0)",
            "grains.heap.base_width",
            "wider than the box",
        ),
        (
            "heap: Count(3000)",
            "heap: Trapezoid(base_width: 20.0, top_width: 30.0, height: 5.0)",
            "grains.heap.top_width",
            "30",
        ),
    ];
    for (from, to, field, needle) in cases {
        let e = err(&[(from, to)]);
        assert_eq!(&e.field, field, "{to}: {e}");
        assert!(
            e.to_string().contains(needle),
            "{to}: message lacks `{needle}`: {e}"
        );
        assert!(e.line > 0, "{to}: no line in {e}");
    }
}

#[test]
fn drive_needs_exactly_one_of_gamma_and_omega() {
    let e = err(&[("gamma: 1.10,", "gamma: 1.10, omega: 1.0,")]);
    assert_eq!(e.field, "drive.omega", "{e}");
    let e = err(&[("gamma: 1.10,", "")]);
    assert_eq!(e.field, "drive", "{e}");
    let s = parse_str(&quick_with(&[("gamma: 1.10,", "omega: 2.0,")]), "ok.ron").unwrap();
    let d = grainspread::scenario::Derived::of(&s);
    assert!((d.gamma - 4.0).abs() < 1e-12 && (d.period - std::f64::consts::PI).abs() < 1e-12);
}

#[test]
fn cli_exits_2_naming_the_file_and_field() {
    let dir = common::temp_dir("cli-bad");
    let path = dir.join("bad.ron");
    std::fs::write(
        &path,
        quick_with(&[("grain_plate: (e_n: 0.8,", "grain_plate: (e_n: 1.2,")]),
    )
    .unwrap();
    for cmd in ["check", "run"] {
        let out = Command::new(env!("CARGO_BIN_EXE_grainspread"))
            .args([cmd, path.to_str().unwrap(), "--out", dir.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("bad.ron:")
                && stderr.contains("contacts.grain_plate.e_n")
                && stderr.contains("1.2"),
            "{stderr}"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["check", "/nonexistent.ron"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let ok = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args([
            "check",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/quick.ron"),
        ])
        .output()
        .unwrap();
    assert!(ok.status.success());
    let text = String::from_utf8_lossy(&ok.stdout);
    assert!(
        text.contains("\"n_steps\"") && text.contains("\"period\""),
        "{text}"
    );
}
