//! `scripts/study-scale.sh`, the chain of issue 16's items 3 (heap, Gamma 1.10 and 2.47 runs,
//! the full tier's checks) and 4 (Ly 5 and seed-2 heaps and runs, `compare`), on 400-grain heaps:
//! it runs every step, a second call skips the finished ones, and a deadline too close to start
//! anything stops it with exit 75; a preparation stopped on one machine goes on on another from
//! the relay the chain left (what the repository carries), and so does a run from its run relay.

mod common;

use std::process::{Command, Output};

/// The chain's output and its stdout and stderr together.
fn chain_text(runs: &std::path::Path, args: &[&str]) -> (Output, String) {
    let out = chain(runs, args);
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out, text)
}

/// The chain into `runs`, its heaps carried in `<runs>-relays` (beside it: what a new machine
/// would find in the repository).
fn chain(runs: &std::path::Path, args: &[&str]) -> Output {
    let relays = format!("{}-relays", runs.display());
    Command::new("bash")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/study-scale.sh"
        ))
        .args(["--runs", runs.to_str().unwrap(), "--relays", &relays])
        .args(args)
        .env("GS", env!("CARGO_BIN_EXE_grainspread"))
        .output()
        .unwrap()
}

const SMALL: [&str; 6] = [
    "--set",
    "grains.heap=Count(400)",
    "--set",
    "preparation.shake_periods=2",
    "--set",
    "duration_periods=2",
];

#[test]
fn the_chain_runs_every_step_then_skips_them_and_stops_at_its_deadline() {
    let runs = common::temp_dir("study-chain");
    let mut args = vec!["--max-wall", "20m"];
    args.extend(SMALL);
    let (out, text) = chain_text(&runs, &args);
    // Two periods cannot give the exponents: done, with failing checks (exit 1).
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(runs.join("study/study.heap.json").is_file(), "{text}");
    assert!(!runs.join("study/study.checkpoint").exists());
    let full = runs.join("validation-full");
    for g in ["1.10", "2.47"] {
        let a = full.join(format!("full_lambda_1_gamma_{g}.analysis/analysis.json"));
        assert!(a.is_file(), "no {}: {text}", a.display());
        assert!(!full
            .join(format!("full_lambda_1_gamma_{g}.checkpoint"))
            .exists());
    }
    // The runs stood on the prepared heap, with the chain's solver settings (the scenario the
    // log keeps in its metadata).
    let heap = format!(
        "HeapFile(\"{}\")",
        runs.join("study/study.heap.json").display()
    );
    for (g, dt) in [("1.10", "dt: 0.04"), ("2.47", "dt: 0.03")] {
        let log = std::fs::read(full.join(format!("full_lambda_1_gamma_{g}.mcap"))).unwrap();
        let log = String::from_utf8_lossy(&log);
        assert!(
            log.contains(&heap) && log.contains(dt),
            "{g}: no {heap} / {dt} in its log"
        );
    }
    // Item 4: the Ly 5 heap and run are 5 d deep, the seed-2 heap another one; the comparison
    // is written.
    for (dir, ly) in [("ly5", "\"ly\":5.0"), ("seed2", "\"ly\":10.0")] {
        let heap = std::fs::read_to_string(runs.join(format!("{dir}/{dir}.heap.json"))).unwrap();
        assert!(heap.contains(ly), "{dir}: {ly}");
        let a = runs.join(format!(
            "{dir}/full_lambda_1_gamma_1.10.analysis/analysis.json"
        ));
        assert!(a.is_file(), "no {}: {text}", a.display());
    }
    let seed1 = std::fs::read_to_string(runs.join("study/study.heap.json")).unwrap();
    let seed2 = std::fs::read_to_string(runs.join("seed2/seed2.heap.json")).unwrap();
    assert!(seed2.contains("seed: 2") && seed1 != seed2);
    let cmp = std::fs::read_to_string(runs.join("ly5-vs-ly10/comparison.md")).unwrap();
    assert!(cmp.contains("| W (period means) |"), "{cmp}");
    let report = std::fs::read_to_string(full.join("validation.md")).unwrap();
    assert!(
        report.contains("full_lambda_1_gamma_1.10") && report.contains("full_lambda_1_gamma_2.47")
    );
    // Each folder keeps the binary that started it.
    assert!(runs.join("study/gs").is_file() && full.join("gs").is_file());

    // Again: every step is skipped, the checks rerun on the kept analyses.
    let out = chain(&runs, &args);
    let again = String::from_utf8_lossy(&out.stdout).to_string();
    assert_eq!(out.status.code(), Some(1), "{again}");
    assert_eq!(again.matches("the heap is there").count(), 3, "{again}");
    assert_eq!(again.matches(" is done: ").count(), 4, "{again}");
    assert!(
        !again.contains("chain: in "),
        "started a step again: {again}"
    );

    // A deadline that leaves less than a minute: nothing starts, exit 75.
    let fresh = common::temp_dir("study-chain-deadline");
    let mut short = vec!["--max-wall", "50s"];
    short.extend(SMALL);
    let out = chain(&fresh, &short);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(75), "{text}");
    assert!(text.contains("deadline reached"), "{text}");
    assert!(!fresh.join("study/study.heap.json").exists());
    // Bad usage: exit 2, the value named.
    let out = chain(&fresh, &["--max-wall", "soon"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("'soon'"));
}

#[test]
fn a_preparation_stopped_on_a_lost_machine_goes_on_from_its_relay() {
    let runs = common::temp_dir("study-chain-lost");
    let relays = std::path::PathBuf::from(format!("{}-relays", runs.display()));
    let _ = std::fs::remove_dir_all(&relays);
    let mut args = vec!["--max-wall", "20m", "--chunk-steps", "600"];
    args.extend(SMALL);
    let (out, text) = chain_text(&runs, &args);
    assert_eq!(out.status.code(), Some(75), "{text}");
    assert!(relays.join("study.relay").is_file(), "{text}");
    assert!(!relays.join("study.heap.json.gz").exists());
    // The machine is lost with everything in `runs`; only the relays are left.
    std::fs::remove_dir_all(&runs).unwrap();
    let mut args = vec!["--max-wall", "20m"];
    args.extend(SMALL);
    let (out, text) = chain_text(&runs, &args);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("goes on from the relay"), "{text}");
    assert!(text.contains("resuming the preparation"), "{text}");
    assert!(!relays.join("study.relay").exists(), "{text}");
    // The finished heaps are carried, and a third machine starts from them.
    for name in ["study", "ly5", "seed2"] {
        assert!(
            relays.join(format!("{name}.heap.json.gz")).is_file(),
            "{name}: {text}"
        );
    }
    // And the finished runs' analyses: a third machine reruns nothing (a deadline of 50 s
    // leaves no time to start anything) and still gives the tier's report and the comparison.
    let heap = std::fs::read(runs.join("study/study.heap.json")).unwrap();
    let report = |runs: &std::path::Path| {
        std::fs::read_to_string(runs.join("validation-full/validation.md")).unwrap()
    };
    let checks = |r: &str| {
        r.lines()
            .filter(|l| l.contains("PASS") || l.contains("FAIL"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let before = checks(&report(&runs));
    std::fs::remove_dir_all(&runs).unwrap();
    let (out, text) = chain_text(&runs, &["--max-wall", "50s"]);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(!text.contains("chain: in "), "started a step: {text}");
    assert_eq!(text.matches("'s analysis from ").count(), 4, "{text}");
    assert!(text.contains("keeping the live analysis"), "{text}");
    assert_eq!(
        std::fs::read(runs.join("study/study.heap.json")).unwrap(),
        heap
    );
    assert!(!before.is_empty());
    assert_eq!(checks(&report(&runs)), before);
    assert!(runs.join("ly5-vs-ly10/comparison.md").is_file());
}

#[test]
fn a_run_stopped_on_a_lost_machine_goes_on_from_its_run_relay() {
    let runs = common::temp_dir("study-chain-run-relay");
    let relays = std::path::PathBuf::from(format!("{}-relays", runs.display()));
    let _ = std::fs::remove_dir_all(&relays);
    // The heap as the chain prepares it (same command, same settings), already there.
    let heap = runs.join("study/study.heap.json");
    let o = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .arg("prepare")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/study.ron"))
        .arg("--out")
        .arg(&heap)
        .arg("--quiet")
        .args(SMALL)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The Gamma 1.10 run (2 periods: 300 steps at dt 0.04) stops after 100 and leaves its run
    // relay.
    let mut args = vec!["--max-wall", "20m", "--chunk-steps", "100"];
    args.extend(SMALL);
    let (out, text) = chain_text(&runs, &args);
    assert_eq!(out.status.code(), Some(75), "{text}");
    let name = "full_lambda_1_gamma_1.10";
    let relay = relays.join(format!("validation-full-{name}.run-relay"));
    assert!(relay.is_file(), "{text}");
    // The run's folder is lost; the next chain goes on from the relay, finishes the run (200
    // steps left), carries its analysis, drops its relay, and stops in the next run.
    let full = runs.join("validation-full");
    std::fs::remove_dir_all(&full).unwrap();
    let mut args = vec!["--max-wall", "20m", "--chunk-steps", "250"];
    args.extend(SMALL);
    let (out, text) = chain_text(&runs, &args);
    assert_eq!(out.status.code(), Some(75), "{text}");
    assert!(text.contains("goes on from the run relay"), "{text}");
    assert!(text.contains("resuming"), "{text}");
    assert!(!relay.exists(), "{text}");
    assert!(relays
        .join(format!("validation-full-{name}.tar.gz"))
        .is_file());
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(full.join(format!("{name}.summary.json"))).unwrap())
            .unwrap();
    assert_eq!(summary["steps"], summary["steps_planned"], "{summary}");
    assert_eq!(summary["relays"].as_array().map(|r| r.len()), Some(1));
    assert!(full
        .join(format!("{name}.analysis/analysis.json"))
        .is_file());
    assert!(relays
        .join("validation-full-full_lambda_1_gamma_2.47.run-relay")
        .is_file());
}
