//! `grainspread dt-rule`: the time step's kept evidence judged by its three criteria. On
//! constructed folders each criterion rejects the candidate that fails it alone (and one not
//! measured), and the fastest accepted step is the rule's; the repository's table is the one
//! its evidence gives; bad input exits 2 naming the folder or file.

mod common;

use grainspread::scenario::step_rule::{StepRule, RULE_RON};
use grainspread::validation::dt_rule::{read_evidence, rule_of, step_of_folder, table_md};
use std::path::Path;
use std::process::Command;

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

fn summary(name: &str, deep: u64, touching: u64) -> String {
    format!(
        r#"{{"name": "{name}", "max_overlap": {{"counts": {{"touching": {touching}, "above": [900, 90, {deep}, 1, 0]}}}},
            "run_wall_s": 1000.0, "us_per_grain_step": 10.5}}"#
    )
}

/// A comparison.json: H, W, phi, mu with the given ratios (within at <= 1.5), m and n verdicts.
fn comparison(periods: usize, ratios: [f64; 4], exps_ok: bool) -> String {
    let q: Vec<String> = ["H", "W", "phi", "mu"]
        .iter()
        .zip(ratios)
        .map(|(n, r)| {
            format!(
                r#"{{"name": "{n}", "ratio": {r}, "within_noise": {}}}"#,
                r <= 1.5
            )
        })
        .collect();
    let e: Vec<String> = [("m", 0.82), ("n", 0.46)]
        .iter()
        .map(|(n, v)| {
            format!(r#"{{"name": "{n}", "candidate": {{"value": {v}, "err": 0.01}}, "within_noise": {exps_ok}}}"#)
        })
        .collect();
    format!(
        r#"{{"periods": {periods}, "noise_factor": 1.5, "quantities": [{}], "exponents": [{}]}}"#,
        q.join(","),
        e.join(",")
    )
}

fn candidate(
    root: &Path,
    folder: &str,
    periods: usize,
    ratios: [f64; 4],
    exps_ok: bool,
    deep: Option<u64>,
) {
    let dir = root.join("g1.10").join(folder);
    write(
        &dir.join("comparison.json"),
        &comparison(periods, ratios, exps_ok),
    );
    if let Some(deep) = deep {
        write(
            &dir.join("candidate.summary.json"),
            &summary("cand", deep, 100_000_000),
        );
    }
}

#[test]
fn each_criterion_rejects_alone_and_the_fastest_accepted_step_is_the_rules() {
    let tmp = common::temp_dir("dt-rule-criteria");
    let root = tmp.as_path();
    write(
        &root.join("g1.10/ly5_dt001_s1.summary.json"),
        &summary("ly5_dt001_s1", 2, 900_000_000),
    );
    write(
        &root.join("g1.10/ly5_dt001_s2.summary.json"),
        &summary("ly5_dt001_s2", 0, 900_000_000),
    );
    let ok = [1.0, 1.2, 0.9, 1.4];
    // Accepted: 1e-6 deeper than 0.01 d, every ratio <= 1.5, m and n within.
    candidate(root, "compare-dt0.02x4", 39, ok, true, Some(100));
    candidate(root, "compare-dt0.03x6", 39, ok, true, Some(100));
    // (i) alone: 2e-5 of pair-steps deeper.
    candidate(root, "compare-dt0.04x8", 39, ok, true, Some(2_000));
    // (ii) alone: mu 1.6 times the noise.
    candidate(
        root,
        "compare-dt0.04x6",
        39,
        [1.0, 1.2, 0.9, 1.6],
        true,
        Some(100),
    );
    // (iii) alone.
    candidate(root, "compare-dt0.05x8", 39, ok, false, Some(100));
    // Too short: 20 periods.
    candidate(root, "compare-dt0.05x6", 20, ok, true, Some(100));
    // (i) not measured: no candidate summary.
    candidate(root, "compare-dt0.06x8", 39, ok, true, None);
    // Not a comparison of a step: ignored.
    write(&root.join("g1.10/notes/comparison.json"), "{}");

    let ev = read_evidence(root).unwrap();
    assert_eq!(ev.len(), 1);
    let g = &ev[0];
    assert!((g.gamma - 1.10).abs() < 1e-12);
    assert_eq!(g.defaults.len(), 2);
    let verdict: Vec<(f64, u32, bool)> = g
        .candidates
        .iter()
        .map(|c| (c.dt, c.substeps, c.accepted()))
        .collect();
    assert_eq!(
        verdict,
        vec![
            (0.02, 4, true),
            (0.03, 6, true),
            (0.04, 6, false),
            (0.04, 8, false),
            (0.05, 6, false),
            (0.05, 8, false),
            (0.06, 8, false)
        ]
    );
    let by = |dt: f64, sub: u32| {
        g.candidates
            .iter()
            .find(|c| c.dt == dt && c.substeps == sub)
            .unwrap()
    };
    assert_eq!(by(0.04, 8).overlap_ok(), Some(false));
    assert!(by(0.04, 8).fields_ok() && by(0.04, 8).exponents_ok());
    assert!(!by(0.04, 6).fields_ok() && by(0.04, 6).overlap_ok() == Some(true));
    assert!(!by(0.05, 8).exponents_ok() && by(0.05, 8).fields_ok());
    assert_eq!(by(0.06, 8).overlap_ok(), None);
    let chosen = g.chosen().unwrap();
    assert_eq!((chosen.dt, chosen.substeps), (0.03, 6));

    let table = table_md(&ev);
    assert!(
        table.contains("| 1.10 | dt 0.03 / 6 substeps, soft CCD 0.1, contact damping 2 (the fastest accepted) |"),
        "{table}"
    );
    let rule = rule_of(&ev);
    assert_eq!(rule.rows.len(), 1);
    let r = rule.rows[0];
    assert_eq!(
        (r.gamma, r.dt, r.substeps, r.soft_ccd, r.contact_damping),
        (1.10, 0.03, 6, 0.1, 2.0)
    );
    assert_eq!(StepRule::parse(&rule.to_ron()).unwrap(), rule);
    assert!(
        table.contains("| 1.10 | dt 0.05 / 6 | 20 (FAIL) |"),
        "{table}"
    );
    assert!(table.contains("**1.60**"), "{table}");
    assert!(
        table.contains("| 1.10 | dt 0.06 / 8 | 39 | - (not measured)"),
        "{table}"
    );

    // Nothing accepted: the rule keeps the default.
    for f in ["compare-dt0.02x4", "compare-dt0.03x6"] {
        std::fs::remove_dir_all(root.join("g1.10").join(f)).unwrap();
    }
    let ev = read_evidence(root).unwrap();
    assert!(ev[0].chosen().is_none());
    assert!(table_md(&ev).contains(
        "| 1.10 | dt 0.01 / 4 substeps, soft CCD 0, contact damping 10 (the default: no larger step accepted) |"
    ));
    let r = rule_of(&ev).rows[0];
    assert_eq!(
        (r.dt, r.substeps, r.soft_ccd, r.contact_damping),
        (0.01, 4, 0.0, 10.0)
    );
    // A Gamma with only its default runs: the default, no larger step measured.
    write(
        &root.join("g2.47/ly5_g2.47_dt001_s1.summary.json"),
        &summary("ly5_g2.47_dt001_s1", 0, 900_000_000),
    );
    let ev = read_evidence(root).unwrap();
    assert_eq!(ev.len(), 2);
    assert!(table_md(&ev).contains(
        "| 2.47 | dt 0.01 / 4 substeps, soft CCD 0, contact damping 10 (the default: no larger step measured) |"
    ));
    assert_eq!(rule_of(&ev).rows[1].gamma, 2.47);
}

/// A further noise run (`noise-s3/`) is a default run of its Gamma; a candidate compared with
/// fewer noise runs than are kept there is not accepted, whatever its verdicts; the W gain is
/// reported beside.
#[test]
fn a_candidate_is_judged_with_every_noise_run_kept() {
    let tmp = common::temp_dir("dt-rule-noise-runs");
    let root = tmp.as_path();
    for (path, name) in [
        ("g1.10/ly5_dt001_s1.summary.json", "ly5_dt001_s1"),
        ("g1.10/ly5_dt001_s2.summary.json", "ly5_dt001_s2"),
        ("g1.10/noise-s3/ly5_dt001_s3.summary.json", "ly5_dt001_s3"),
    ] {
        write(&root.join(path), &summary(name, 0, 900_000_000));
    }
    // Not a noise folder: ignored.
    write(
        &root.join("g1.10/noise-sx/other_s9.summary.json"),
        &summary("other_s9", 0, 1),
    );
    let ok = [1.0, 1.2, 0.9, 1.4];
    // Compared with the seed-2 run alone (a comparison without noise_runs).
    candidate(root, "compare-dt0.04x6", 39, ok, true, Some(100));
    // Compared with both, its W gain 3.7 % short of the reference's.
    candidate(root, "compare-dt0.03x6", 39, ok, true, Some(100));
    let path = root.join("g1.10/compare-dt0.03x6/comparison.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    json["noise_runs"] = 2.into();
    json["w_gain"] = serde_json::json!({"from_period": 5, "to_period": 38,
        "reference": 100.0, "candidate": 96.3, "noise": [101.0, 100.3]});
    std::fs::write(&path, json.to_string()).unwrap();

    let ev = read_evidence(root).unwrap();
    let g = &ev[0];
    assert_eq!((g.defaults.len(), g.noise_runs()), (3, 2));
    let (c03, c04) = (&g.candidates[0], &g.candidates[1]);
    assert_eq!(
        (c03.dt, c03.noise_runs, c04.dt, c04.noise_runs),
        (0.03, 2, 0.04, 1)
    );
    assert!(c04.accepted() && !g.accepts(c04));
    assert!(g.accepts(c03));
    assert_eq!(g.chosen().unwrap().dt, 0.03);
    let (gain, noise) = c03.w_gain.clone().unwrap();
    assert!((gain + 0.037).abs() < 1e-9 && (noise[0] - 0.01).abs() < 1e-9);
    let table = table_md(&ev);
    assert!(
        table.contains(
            "| dt 0.01 / 4 (ly5_dt001_s3) | | 0 | a noise run | | | 10.50 (every core) |"
        ),
        "{table}"
    );
    assert!(
        table.contains(
            "| dt 0.01 / 4 (ly5_dt001_s2) | | 0 | a noise run | | | 10.50 (1, two side by side) |"
        ),
        "{table}"
    );
    assert!(table.contains("| -3.7 % (+1.0 %; +0.3 %) |"), "{table}");
    assert!(
        table.contains("| rejected: compared with 1 of the 2 noise runs |"),
        "{table}"
    );
}

#[test]
fn folder_names_give_the_step() {
    assert_eq!(step_of_folder("compare-dt0.04x6"), Some((0.04, 6)));
    assert_eq!(step_of_folder("compare-dt0.03x12"), Some((0.03, 12)));
    assert_eq!(step_of_folder("compare-0.04x6"), None);
    assert_eq!(step_of_folder("compare-dtx6"), None);
}

/// The committed table and the embedded rule are the ones the committed evidence gives (neither
/// can drift from it, nor be edited by hand).
#[test]
fn the_repositorys_table_and_rule_are_its_evidences() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = repo.join("validation/speed/dt_rule");
    let ev = read_evidence(&root).unwrap();
    assert!(!ev.is_empty());
    let kept = std::fs::read_to_string(root.join("rule.md")).unwrap();
    let again = "run `grainspread dt-rule` and commit validation/speed/dt_rule/rule.md and scenarios/rules/dt_rule.ron";
    assert_eq!(kept, table_md(&ev), "{again}");
    let rule = std::fs::read_to_string(repo.join("scenarios/rules/dt_rule.ron")).unwrap();
    assert_eq!(rule, rule_of(&ev).to_ron(), "{again}");
    assert_eq!(RULE_RON, rule, "the build embeds the file");
    assert_eq!(StepRule::embedded(), rule_of(&ev));
}

#[test]
fn bad_evidence_exits_2_naming_what() {
    let tmp = common::temp_dir("dt-rule-bad");
    let bin = env!("CARGO_BIN_EXE_grainspread");
    let run = |ev: &Path| {
        Command::new(bin)
            .args(["dt-rule", "--evidence"])
            .arg(ev)
            .arg("--table")
            .arg(tmp.as_path().join("rule.md"))
            .arg("--rule")
            .arg(tmp.as_path().join("rule.ron"))
            .output()
            .unwrap()
    };
    let missing = tmp.as_path().join("nothing");
    let o = run(&missing);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing"));

    let empty = tmp.as_path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = run(&empty);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no g<Gamma>/ folder"));

    let bad = tmp.as_path().join("bad");
    write(
        &bad.join("g2.47/compare-dt0.03x6/comparison.json"),
        "{ not json",
    );
    let o = run(&bad);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("compare-dt0.03x6/comparison.json") && err.contains("not JSON"),
        "{err}"
    );
    assert!(!tmp.as_path().join("rule.md").exists());
    assert!(!tmp.as_path().join("rule.ron").exists());
}
