//! `grainspread validate` end to end on a tiny tier (two 200-grain runs of one period): the
//! machinery, not the physics (the real tiers take minutes to hours; README, "Validation").
//! A check that cannot be measured fails and so does the exit code; the runs at two Gamma share
//! one settled heap; `--reuse` analyses the logs instead of running again.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tiny_tier(root: &Path) {
    std::fs::create_dir_all(root.join("reference")).unwrap();
    std::fs::create_dir_all(root.join("quick")).unwrap();
    std::fs::copy(
        "validation/reference/study.ron",
        root.join("reference/study.ron"),
    )
    .unwrap();
    for g in ["0.80", "1.10"] {
        let text = std::fs::read_to_string(format!("validation/quick/gamma_{g}.ron")).unwrap();
        let small = text
            .replace("Count(1500)", "Count(200)")
            .replace("duration_periods: 32.0", "duration_periods: 1.0")
            .replace("lx: 300.0", "lx: 100.0");
        assert_ne!(small, text, "the quick scenario's fields moved");
        std::fs::write(root.join(format!("quick/gamma_{g}.ron")), small).unwrap();
    }
}

fn validate(root: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    validate_threads(root, out, extra, Some("1"))
}

/// `validate` with RAYON_NUM_THREADS set to `threads`, or unset (None).
fn validate_threads(
    root: &Path,
    out: &Path,
    extra: &[&str],
    threads: Option<&str>,
) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_grainspread"));
    cmd.args(["--quiet", "--out"])
        .arg(out)
        .args(["validate", "--tier", "quick", "--root"])
        .arg(root)
        .args(extra);
    match threads {
        Some(n) => cmd.env("RAYON_NUM_THREADS", n),
        None => cmd.env_remove("RAYON_NUM_THREADS"),
    };
    let o = cmd.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr),
    )
}

#[test]
fn a_tier_too_short_to_measure_fails_and_writes_its_report() {
    let base =
        std::env::temp_dir().join(format!("grainspread-test-validate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (root, out) = (base.join("root"), base.join("out"));
    tiny_tier(&root);
    let (code, text) = validate(&root, &out, &[]);
    assert_eq!(code, 1, "{text}");
    let dir = out.join("validation-quick");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("validation.json")).unwrap())
            .unwrap();
    let checks = json["checks"].as_array().unwrap();
    // One period cannot show the regimes: those checks are failures, not skips.
    let unmeasured: Vec<&serde_json::Value> = checks
        .iter()
        .filter(|c| c["grainspread"] == "could not be measured")
        .collect();
    assert!(!unmeasured.is_empty(), "{text}");
    // A counted check that could not be measured fails; a reported row stays uncounted (null).
    assert!(unmeasured.iter().all(|c| c["pass"] != true));
    assert!(unmeasured.iter().any(|c| c["pass"] == false));
    // The collapse rows hold the tier's bar (`collapse_spread` in the reference: quick 0.15).
    let collapse: Vec<&serde_json::Value> = checks
        .iter()
        .filter(|c| {
            c["finding"]
                .as_str()
                .unwrap()
                .contains("collapses across Gamma")
        })
        .collect();
    assert_eq!(collapse.len(), 2, "{text}");
    assert!(
        collapse.iter().all(|c| c["tolerance"] == "< 0.15"),
        "{collapse:?}"
    );
    let md = std::fs::read_to_string(dir.join("validation.md")).unwrap();
    assert!(md.contains("| finding | study | grainspread | tolerance | result |"));
    assert!(md.contains("quick_gamma_0.80.analysis/spreading_loglog.svg"));
    // The two runs settled one heap and started from it.
    let heaps: Vec<PathBuf> = std::fs::read_dir(dir.join("heaps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(heaps.len(), 1, "{heaps:?}");
    for g in ["0.80", "1.10"] {
        let s = std::fs::read_to_string(dir.join(format!("quick_gamma_{g}.summary.json"))).unwrap();
        assert!(s.contains("\"periods_done\""), "{s}");
    }
    // --reuse: the same checks from the logs, nothing run again.
    let before = std::fs::metadata(dir.join("quick_gamma_0.80.mcap"))
        .unwrap()
        .modified()
        .unwrap();
    let (code2, text2) = validate(&root, &out, &["--reuse"]);
    assert_eq!(code2, 1, "{text2}");
    assert!(text2.contains("analysing the existing"), "{text2}");
    let after = std::fs::metadata(dir.join("quick_gamma_0.80.mcap"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);
    let json2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("validation.json")).unwrap())
            .unwrap();
    assert_eq!(json2["checks"].as_array().unwrap().len(), checks.len());
    assert_eq!(json2["reused"].as_array().unwrap().len(), 2);

    // --only: the runs whose name contains a part; none matching is bad input.
    let (_, text3) = validate(&root, &out, &["--reuse", "--only", "gamma_1.10"]);
    let json3: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("validation.json")).unwrap())
            .unwrap();
    assert_eq!(
        json3["reused"],
        serde_json::json!(["quick_gamma_1.10"]),
        "{text3}"
    );
    assert!(json3["checks"].as_array().unwrap().len() < checks.len());
    let (code4, text4) = validate(&root, &out, &["--only", "gamma_9"]);
    assert_eq!(code4, 2, "{text4}");
    assert!(
        text4.contains("no scenario's name contains any of --only gamma_9"),
        "{text4}"
    );
    // A run stopped in a chunk (its checkpoint beside the log) is not taken as finished.
    std::fs::write(dir.join("quick_gamma_0.80.checkpoint"), b"x").unwrap();
    let (code5, text5) = validate(&root, &out, &["--reuse", "--only", "0.80"]);
    assert_eq!(code5, 1, "{text5}");
    let md5 = std::fs::read_to_string(dir.join("validation.md")).unwrap();
    assert!(md5.contains("not finished"), "{md5}");
    let _ = std::fs::remove_dir_all(&base);
}

/// A log that holds every k-th frame's grains (`output.grains_every_frames`): `--reuse` keeps
/// the run's live analysis of every frame instead of analysing the thinner log.
#[test]
fn reuse_keeps_the_live_analysis_of_a_thinned_log() {
    let base = std::env::temp_dir().join(format!(
        "grainspread-test-validate-sparse-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&base);
    let (root, out) = (base.join("root"), base.join("out"));
    tiny_tier(&root);
    for g in ["0.80", "1.10"] {
        let p = root.join(format!("quick/gamma_{g}.ron"));
        let text = std::fs::read_to_string(&p).unwrap();
        let sparse = text.replace(
            "scene_every_frames: 40)",
            "scene_every_frames: 40, grains_every_frames: 4)",
        );
        assert_ne!(sparse, text, "the quick scenario's output line moved");
        std::fs::write(&p, sparse).unwrap();
    }
    let (_, text) = validate(&root, &out, &["--only", "1.10"]);
    let live = out.join("validation-quick/quick_gamma_1.10.analysis/analysis.json");
    let before = std::fs::read(&live).unwrap_or_else(|e| panic!("{e}: {text}"));
    let frames = serde_json::from_slice::<serde_json::Value>(&before).unwrap()["frames"].clone();
    assert_eq!(frames, 9, "one period, a frame every T/8: {text}");
    let (_, text2) = validate(&root, &out, &["--reuse", "--only", "1.10"]);
    assert!(text2.contains("keeping the live analysis"), "{text2}");
    assert!(
        std::fs::read(&live).unwrap() == before,
        "the live analysis was rewritten"
    );
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn jobs_run_side_by_side_and_replay_the_one_thread_runs_bit_for_bit() {
    let base = std::env::temp_dir().join(format!(
        "grainspread-test-validate-jobs-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&base);
    let root = base.join("root");
    tiny_tier(&root);
    let (one, two) = (base.join("one"), base.join("two"));
    let (c1, t1) = validate(&root, &one, &[]);
    // Two runs at a time, each on one thread, whatever RAYON_NUM_THREADS says (unset here, and
    // the settle too: the heap must be the one-thread heap).
    let (c2, t2) = validate_threads(&root, &two, &["--jobs", "2"], None);
    assert_eq!((c1, c2), (1, 1), "{t1}\n{t2}");
    assert!(t2.contains("quick_gamma_0.80 ended after"), "{t2}");
    let read = |dir: &Path, name: &str| {
        std::fs::read(dir.join("validation-quick").join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    for g in ["0.80", "1.10"] {
        let name = format!("quick_gamma_{g}.timeseries.csv");
        assert!(read(&one, &name) == read(&two, &name), "{name} differs");
    }
    let checks = |dir: &Path| -> serde_json::Value {
        serde_json::from_slice::<serde_json::Value>(&read(dir, "validation.json")).unwrap()
            ["checks"]
            .clone()
    };
    assert_eq!(checks(&one), checks(&two));
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn an_unknown_tier_is_bad_input() {
    let o = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["--quiet", "--out"])
        .arg(std::env::temp_dir().join(format!(
            "grainspread-test-validate-bad-{}",
            std::process::id()
        )))
        .args(["validate", "--tier", "nosuch"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no tier `nosuch`"));
}
