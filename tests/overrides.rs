//! `--set FIELD=VALUE` (issue 17, item 5): one-off changes from the command line, refused like
//! the scenario file's own values (field, value, allowed range; exit code 2, nothing run).

mod common;
use grainspread::scenario::{overrides, parse_str, Plate, QUICK_RON};
use std::process::Command;

fn set(args: &[&str]) -> Result<grainspread::scenario::Scenario, String> {
    let s = parse_str(QUICK_RON, "quick.ron").unwrap();
    let sets: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    overrides::apply(&s, &sets).map_err(|e| e.to_string())
}

#[test]
fn overrides_change_the_fields_they_name_and_nothing_else() {
    let base = parse_str(QUICK_RON, "quick.ron").unwrap();
    let s = set(&["drive.gamma=2.47", "box.ly=5"]).unwrap();
    assert_eq!(s.drive.gamma, Some(2.47));
    assert_eq!(s.domain.ly, 5.0);
    let mut back = s.clone();
    back.drive.gamma = base.drive.gamma;
    back.domain.ly = base.domain.ly;
    assert_eq!(back.to_ron(), base.to_ron(), "only the two fields changed");
    assert_eq!(set(&["plate=Smooth"]).unwrap().plate, Plate::Smooth);
    assert_eq!(
        set(&["plate.lambda=0.5"]).unwrap().plate,
        Plate::Bumpy { lambda: 0.5 }
    );
    assert_eq!(
        set(&["plate=Bumpy(lambda: 0.25)"]).unwrap().plate,
        Plate::Bumpy { lambda: 0.25 }
    );
    let r = set(&["contacts.rolling=(grain_grain: 0.1, grain_plate: 0.05)"]).unwrap();
    assert_eq!(r.contacts.rolling.grain_grain, 0.1);
    assert_eq!(r.contacts.rolling.grain_plate, 0.05);
    let n = set(&[
        "grains.heap=Count(1500)",
        "name=\"q1500\"",
        "settle.dt=0.005",
    ])
    .unwrap();
    assert_eq!(n.name, "q1500");
    assert_eq!(n.settle.dt, Some(0.005));
}

#[test]
fn bad_overrides_name_the_field_the_value_and_the_range() {
    for (arg, want) in [
        (
            "drive.gamma=-1",
            "field `drive.gamma`: value -1 is out of range",
        ),
        ("drive.gamma=fast", "field `drive.gamma`: invalid type"),
        ("drive.gama=1", "unknown field `gama`"),
        ("drives.gamma=1", "unknown field `drives`"),
        ("drive.gamma", "write it as FIELD.PATH=VALUE"),
        ("plate=Bumpy(lambda 1)", "is not a RON value"),
        (
            "contacts.grain_plate.e_n=1.5",
            "field `contacts.grain_plate.e_n`: value 1.5 is out of range; allowed: [0, 1]",
        ),
        (
            "solver.stabilization_iterations=9",
            "field `solver.stabilization_iterations`: value 9 is out of range; allowed: [0, 8]",
        ),
    ] {
        let e = set(&[arg]).expect_err(arg);
        assert!(e.starts_with(&format!("--set {arg}: ")), "{arg}: {e}");
        assert!(e.contains(want), "{arg}: {e}");
    }
}

#[test]
fn run_and_check_take_overrides_and_refuse_bad_ones_with_exit_code_2() {
    let dir = common::temp_dir("overrides");
    let sc = dir.join("quick.ron");
    std::fs::write(&sc, QUICK_RON).unwrap();
    let bin = || Command::new(env!("CARGO_BIN_EXE_grainspread"));
    let o = bin()
        .args([
            "check",
            sc.to_str().unwrap(),
            "--set",
            "drive.gamma=2.47",
            "--set",
            "box.ly=5",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let resolved = out.split("// Derived values:").next().unwrap();
    let body: String = resolved.lines().skip(1).collect::<Vec<_>>().join("\n");
    let s = parse_str(&body, "resolved").unwrap();
    assert_eq!((s.drive.gamma, s.domain.ly), (Some(2.47), 5.0));
    let o = bin()
        .args(["run", sc.to_str().unwrap(), "--out"])
        .arg(&dir)
        .args(["--set", "drive.gamma=0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--set drive.gamma=0: field `drive.gamma`: value 0"),
        "{e}"
    );
    assert!(!dir.join("quick.mcap.partial").exists() && !dir.join("quick.mcap").exists());
}
