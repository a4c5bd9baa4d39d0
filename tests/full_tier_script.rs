//! `scripts/full-tier.sh`, the full tier's runs in chunks across sessions, on a 400-grain heap:
//! a run stopped in a chunk leaves its run relay in the kept folder; on a machine without the
//! run's folder it goes on from that relay and finishes; its analysis is kept and the relay
//! removed; another plate's heap is made by reseating the study's heap onto it (a reseat stopped
//! in a chunk carried as its relay and gone on from it on a machine without its checkpoint) and
//! kept gzipped, and its run finishes; the tier's report is written, its links resolving in the
//! kept folder; a third call on an empty folder runs nothing and gives the same report from the
//! kept analyses; bad usage exits 2 naming the argument.

mod common;

use std::path::Path;
use std::process::Command;

fn script(runs: &Path, keep: &Path, heap: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new("bash")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/full-tier.sh"))
        .arg("--runs")
        .arg(runs)
        .arg("--keep")
        .arg(keep)
        .arg("--study-heap")
        .arg(heap)
        .args(args)
        .env("GS", env!("CARGO_BIN_EXE_grainspread"))
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code(), text)
}

const SMALL: [&str; 4] = [
    "--set",
    "grains.heap=Count(400)",
    "--set",
    "duration_periods=2",
];

/// The targets of a markdown text's links and images, `](target)`, but for web addresses.
fn links(md: &str) -> Vec<&str> {
    md.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .filter(|t| !t.starts_with("http"))
        .collect()
}

/// The report's table rows (its first lines name the wall time and the folder).
fn rows(report: &str) -> Vec<&str> {
    report.lines().filter(|l| l.starts_with('|')).collect()
}

#[test]
fn a_run_goes_on_from_its_relay_and_its_analysis_is_kept() {
    let tmp = common::temp_dir("full-tier-script");
    let heap = tmp.join("study.heap.json");
    let prep = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["--quiet", "prepare"])
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/study.ron"))
        .arg("--out")
        .arg(&heap)
        .args(["--set", "grains.heap=Count(400)"])
        .args(["--set", "preparation.shake_periods=2"])
        .output()
        .unwrap();
    assert!(
        prep.status.success() && heap.is_file(),
        "{}",
        String::from_utf8_lossy(&prep.stderr)
    );
    let (runs, keep) = (tmp.join("runs"), tmp.join("keep"));
    let only = ["--only", "lambda_1_gamma_1.10,lambda_0p5_gamma_1.10"];
    let name = "full_lambda_1_gamma_1.10";
    let relay = keep.join(format!("relays/{name}.run-relay"));

    // A chunk of 40 steps: stopped with its checkpoint, carried as a run relay (exit 75).
    let mut args = vec!["--max-wall", "20m", "--chunk-steps", "40"];
    args.extend(only);
    args.extend(SMALL);
    let (code, text) = script(&runs, &keep, &heap, &args);
    assert_eq!(code, Some(75), "{text}");
    assert!(relay.is_file(), "{text}");
    assert!(runs
        .join(format!("validation-full/{name}.checkpoint"))
        .is_file());

    // The lambda 0.5 plate's reseat stopped in a chunk: carried as its relay (exit 75).
    let heap_relay = keep.join("heaps/lambda_0.5.relay");
    let mut args = vec!["--max-wall", "20m", "--chunk-steps", "40"];
    args.extend(["--only", "lambda_0p5_gamma_1.10"]);
    args.extend(SMALL);
    let (code, text) = script(&runs, &keep, &heap, &args);
    assert_eq!(code, Some(75), "{text}");
    assert!(heap_relay.is_file(), "{text}");
    assert!(!keep.join("heaps/lambda_0.5.heap.json.gz").exists());

    // The machine lost: the run goes on from the relay and finishes; the lambda 0.5 plate's
    // reseat goes on from its relay, its heap kept gzipped and the relay removed; its run
    // finishes; the report of both.
    std::fs::remove_dir_all(&runs).unwrap();
    let mut args = vec!["--max-wall", "20m"];
    args.extend(only);
    args.extend(SMALL);
    let (code, text) = script(&runs, &keep, &heap, &args);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("goes on from the run relay"), "{text}");
    assert!(text.contains("reseating the study's heap"), "{text}");
    assert!(
        text.contains("the reseat of lambda_0.5.heap.json goes on from its relay"),
        "{text}"
    );
    assert!(
        keep.join("heaps/lambda_0.5.heap.json.gz").is_file(),
        "{text}"
    );
    assert!(!heap_relay.exists(), "{text}");
    assert!(!relay.exists(), "{text}");
    for n in ["lambda_1_gamma_1.10", "lambda_0p5_gamma_1.10"] {
        for f in ["analysis.json", "series.csv", "summary.json"] {
            assert!(
                keep.join("runs").join(n).join(f).is_file(),
                "no kept {n}/{f}: {text}"
            );
        }
    }
    let report = std::fs::read_to_string(keep.join("runs/validation.md")).unwrap();
    assert!(report.contains(name), "{report}");
    assert!(report.contains("full_lambda_0p5_gamma_1.10"), "{report}");
    // Every link of the kept report resolves in the kept folder (the figures it shows are the
    // ones kept), and it shows each run's kept plots.
    let links = links(&report);
    for l in &links {
        assert!(
            keep.join("runs").join(l).is_file(),
            "{l} not kept: {report}"
        );
    }
    assert!(
        links.contains(&"lambda_0p5_gamma_1.10/spreading_loglog.svg"),
        "{links:?}"
    );

    // An empty folder: nothing runs, the same report from the kept analysis.
    std::fs::remove_dir_all(&runs).unwrap();
    let (code, text) = script(&runs, &keep, &heap, &args);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("lambda_1_gamma_1.10's analysis from"),
        "{text}"
    );
    assert!(
        !text.contains("full-tier: lambda_1_gamma_1.10 in ")
            && !text.contains("full-tier: lambda_0p5_gamma_1.10 in ")
            && !text.contains("reseating"),
        "a run started: {text}"
    );
    let again = std::fs::read_to_string(keep.join("runs/validation.md")).unwrap();
    assert_eq!(rows(&again), rows(&report));

    // Bad usage: exit 2, naming what.
    for (args, what) in [
        (
            vec!["--max-wall", "1h", "--only", "lambda_1_gamma_9"],
            "lambda_1_gamma_9",
        ),
        (vec!["--max-wall", "soon"], "--max-wall"),
        (
            vec!["--max-wall", "1h", "--chunk-steps", "0"],
            "--chunk-steps",
        ),
    ] {
        let (code, text) = script(&runs, &keep, &heap, &args);
        assert_eq!(code, Some(2), "{text}");
        assert!(text.contains(what), "{text}");
    }
}
