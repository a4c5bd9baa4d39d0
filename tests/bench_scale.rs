//! `grainspread bench-scale` end to end on a tiny heap (the command, not its timings): it
//! settles a heap once and caches it, drives it, and writes the table (every stage of the step
//! named), its JSON and the plot; a second run reads the cached heap instead of settling again.
//! `--levers` writes the speed-against-error table of its levers from that same heap.

mod common;
use std::path::Path;
use std::process::Command;

fn bench(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .arg("bench-scale")
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// bench-scale on 300 grains with its heap cached in `cache` and its table in `table`: `flags`
/// first, then `--periods 0.25` where `periods`, and `sets` last.
fn bench_300(
    flags: &[&str],
    periods: bool,
    cache: &Path,
    table: &Path,
    sets: &[&str],
) -> (i32, String, String) {
    let (cache, table) = (cache.to_str().unwrap(), table.to_str().unwrap());
    let mut args: Vec<&str> = flags.to_vec();
    args.extend(["--grains", "300"]);
    if periods {
        args.extend(["--periods", "0.25"]);
    }
    args.extend(["--cache", cache, "--table", table]);
    args.extend(sets);
    bench(&args)
}

#[test]
fn bench_scale_caches_the_settled_heap_and_writes_its_tables() {
    let dir = common::temp_dir("bench_scale");
    let cache = dir.join("cache");
    let table = dir.join("scale.md");
    let (code, out, err) = bench_300(&[], true, &cache, &table, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("settling 300 grains"), "{err}");
    let md = std::fs::read_to_string(&table).unwrap();
    assert_eq!(out.matches("| 300 |").count(), 1, "{out}");
    for stage in [
        "rapier: broad phase",
        "rapier: narrow phase",
        "rapier: solver",
        "ours: hooks",
        "ours: periodic images",
        "ours: watchdog",
        "ours: basal force",
        "ours: logging",
        "ours: analysis",
    ] {
        assert!(md.contains(stage), "{stage} missing:\n{md}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("scale.json")).unwrap()).unwrap();
    let row = &json["rows"][0];
    assert_eq!(row["grains"], 300);
    let steps = row["steps"].as_u64().unwrap();
    assert!(
        steps > 0 && row["times"]["steps"].as_u64() == Some(steps),
        "{row}"
    );
    // The stages add up to no more than the loop's wall time (hooks are inside the narrow phase).
    let t = &row["times"];
    let parts: f64 = [
        "rapier_step",
        "periodic",
        "rolling",
        "watchdog",
        "basal",
        "sampling",
        "logging",
        "analysis",
    ]
    .iter()
    .map(|k| t[k].as_f64().unwrap())
    .sum();
    let wall = row["wall_s"].as_f64().unwrap();
    assert!(
        parts <= wall * 1.001 && parts > 0.5 * wall,
        "{parts} of {wall}"
    );
    assert!(dir.join("scale.svg").is_file() && dir.join("scale.png").is_file());
    // Again: from the cache.
    let (code, _, err) = bench_300(&[], true, &cache, &table, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("settled heap from"), "{err}");
    assert!(!err.contains("settling 300 grains"), "{err}");
    // --set changes the driven run only: the same cached heap, driven at another step.
    let set_table = dir.join("set.md");
    let sets = [
        "--set",
        "settle.dt=0.01",
        "--set",
        "solver.dt=0.02",
        "--set",
        "solver.soft_ccd=0.05",
    ];
    let (code, out, err) = bench_300(&[], true, &cache, &set_table, &sets);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("settled heap from"), "{err}");
    assert!(err.contains("(dt 0.02, 4 substeps"), "{err}");
    assert!(out.contains("--set solver.soft_ccd=0.05"), "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("set.json")).unwrap()).unwrap();
    assert_eq!(json["rows"][0]["dt"].as_f64(), Some(0.02));
    // A bad override: exit 2, nothing run.
    let bad = ["--set", "solver.substeps=0"];
    let (code, _, err) = bench_300(&[], false, &cache, &dir.join("bad.md"), &bad);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("solver.substeps"), "{err}");
    assert!(!dir.join("bad.md").exists());
    // An unknown lever: exit 2, naming the levers there are.
    let flags = ["--levers", "--lever", "no such lever"];
    let (code, _, err) = bench_300(&flags, false, &cache, &dir.join("bad_levers.md"), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no such lever") && err.contains("reference (dt 0.01)"),
        "{err}"
    );
    // One lever (and the reference it is measured against), from the same cached heap.
    let one = dir.join("one_lever.md");
    let flags = ["--levers", "--lever", "dt 0.02, prediction 0.05"];
    let (code, out, err) = bench_300(&flags, true, &cache, &one, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("reference (dt 0.01)") && out.contains("dt 0.02, prediction 0.05"),
        "{out}"
    );
    assert!(!out.contains("| noise floor"), "{out}");
    // The levers, from the same cached heap.
    let levers = dir.join("levers.md");
    let (code, out, err) = bench_300(&["--levers"], true, &cache, &levers, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("settled heap from"), "{err}");
    for name in [
        "reference (dt 0.01)",
        "dt 0.04, prediction 0.1",
        "noise floor",
    ] {
        assert!(out.contains(name), "{name} missing:\n{out}");
    }
    assert!(levers.is_file() && dir.join("levers.json").is_file());
}
