//! `grainspread bench-basal` (the isolating plate test): its bad input, and a short run of our
//! side against the peer's summaries shipped in validation/peer/basal/.

mod common;

use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_grainspread"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn the_lammps_path_without_lmp_says_so_and_exits_2() {
    let dir = common::temp_dir("basal-nolmp");
    let o = bin()
        .env("PATH", "/nonexistent")
        .args(["--out"])
        .arg(&dir)
        .args(["bench-basal", "--lammps", "--layers", "1", "--table"])
        .arg(dir.join("t.md"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("`lmp` is not on PATH"), "{err}");
    assert!(!dir.join("t.md").exists());
}

/// `bench-basal ARGS --table DIR/t.md` with --out DIR: its exit code and stderr.
fn basal(dir: &std::path::Path, args: &[&str]) -> (Option<i32>, String) {
    let o = bin()
        .arg("--out")
        .arg(dir)
        .arg("bench-basal")
        .args(args)
        .arg("--table")
        .arg(dir.join("t.md"))
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

#[test]
fn layers_that_do_not_fit_the_box_exit_2_naming_the_field() {
    let dir = common::temp_dir("basal-fit");
    let (code, err) = basal(&dir, &["--layers", "60"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--layers 60") && err.contains("box.lz"),
        "{err}"
    );
    let (code, err) = basal(&dir, &["--length", "3"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--length 3"), "{err}");
    assert!(!dir.join("t.md").exists());
}

#[test]
fn without_the_shipped_peer_it_says_where_it_looked() {
    let dir = common::temp_dir("basal-noref");
    let none = dir.join("none.json").display().to_string();
    let (code, err) = basal(&dir, &["--peer-summaries", &none]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("none.json") && err.contains("--lammps"),
        "{err}"
    );
}

/// One short case of our side against the shipped peer: the table, its JSON and its figures
/// are written, and every compared row has a verdict.
#[test]
fn a_short_case_is_compared_with_the_shipped_peer() {
    let dir = common::temp_dir("basal-short");
    let o = bin()
        .args(["--quiet", "--out"])
        .arg(&dir)
        .args([
            "bench-basal",
            "--layers",
            "1",
            "--gamma",
            "1.10",
            "--seed",
            "1",
            "--transient",
            "0.5",
            "--measured",
            "1",
            "--table",
        ])
        .arg(dir.join("short.md"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let md = std::fs::read_to_string(dir.join("short.md")).unwrap();
    let rows = md.lines().filter(|l| l.starts_with("| 1 | 1.10 |")).count();
    assert_eq!(rows, 10, "{md}");
    assert_eq!(
        md.lines()
            .filter(|l| l.ends_with("| pass |") || l.ends_with("| **fail** |"))
            .count(),
        7,
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("short.json")).unwrap()).unwrap();
    assert_eq!(json["runs"].as_array().unwrap().len(), 2);
    for kind in ["slip", "sliding", "friction", "temperature"] {
        assert!(
            dir.join(format!("short_1layers_{kind}.png")).is_file(),
            "{kind}"
        );
        assert!(
            dir.join(format!("short_1layers_{kind}.svg")).is_file(),
            "{kind}"
        );
    }
}
