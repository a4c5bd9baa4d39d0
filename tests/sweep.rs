//! `grainspread sweep`: expansion (product and zip, counts, names by content), every bad input
//! (exit code 2, the file, field and value named, nothing run), a real tiny sweep of 150-grain
//! half-period runs (run, rerun skipping the finished points, stop and resume from
//! checkpoints, `sweep collect`), and the Slurm scripts written by `--slurm --dry-run`.

mod common;
use grainspread::sweep::plan::{self, Combine};
use std::path::{Path, PathBuf};
use std::process::Command;

use common::TINY;

fn setup(name: &str) -> PathBuf {
    let d = common::temp_dir(&format!("sweep-{name}"));
    std::fs::write(d.join("base.ron"), TINY).unwrap();
    d
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let mut all = vec!["--quiet", "--out", "out", "sweep"];
    all.extend_from_slice(args);
    common::grainspread_in(dir, &all)
}

#[test]
fn product_and_zip_expand_to_stable_content_named_points() {
    let d = setup("expand");
    let product = write(
        &d,
        "p.ron",
        r#"// comments are allowed
        (
            base: "base.ron",
            combine: Product,
            axes: {
                "drive.gamma": [0.62, 0.80, 1.10],
                plate: [Bumpy(lambda: 1.0), Bumpy(lambda: 0.5)],
            },
        )"#,
    );
    let p = plan::expand(plan::read(&product).unwrap(), Some(1000)).unwrap();
    assert_eq!(p.points.len(), 6);
    assert_eq!(p.file.combine, Combine::Product);
    // The first axis varies slowest.
    let firsts: Vec<&str> = p.points.iter().map(|p| p.values[0].1.as_str()).collect();
    assert_eq!(firsts, ["0.62", "0.62", "0.80", "0.80", "1.10", "1.10"]);
    assert_eq!(p.points[1].values[1].1, "Bumpy(lambda: 0.5)");
    assert_eq!(p.points[3].scenario.drive.gamma, Some(0.80));
    let mut names: Vec<&str> = p.points.iter().map(|p| p.name.as_str()).collect();
    assert!(
        names
            .iter()
            .all(|n| n.starts_with("p-") && n.len() == 2 + 12),
        "{names:?}"
    );
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 6, "every point has its own name");
    // Same file: same names; the axes in another order, written otherwise: the same set.
    let again = plan::expand(plan::read(&product).unwrap(), None).unwrap();
    let swapped = write(
        &d,
        "p2.ron",
        "(base: \"base.ron\", combine: Product, name: \"p\", axes: {\"plate\": [Bumpy(lambda: 0.5), Bumpy(lambda: 1.0)], \"drive.gamma\": [1.10, 0.80, 0.62]})",
    );
    let swapped = plan::expand(plan::read(&swapped).unwrap(), None).unwrap();
    let set = |p: &plan::Plan| {
        let mut v: Vec<String> = p.points.iter().map(|p| p.name.clone()).collect();
        v.sort();
        v
    };
    assert_eq!(
        p.points.iter().map(|p| &p.name).collect::<Vec<_>>(),
        again.points.iter().map(|p| &p.name).collect::<Vec<_>>()
    );
    assert_eq!(set(&p), set(&swapped));
    // Zip: the k-th values together; the point (1.10, lambda 0.5) is the same scenario, so
    // the same name, as in the product.
    let zip = write(
        &d,
        "z.ron",
        "(base: \"base.ron\", name: \"p\", combine: Zip, axes: {\"drive.gamma\": [0.62, 1.10, 2.47], plate: [Bumpy(lambda: 1.0), Bumpy(lambda: 0.5), Smooth]})",
    );
    let z = plan::expand(plan::read(&zip).unwrap(), None).unwrap();
    assert_eq!(z.points.len(), 3);
    assert_eq!(z.points[2].values[1].1, "Smooth");
    assert!(p.points.iter().any(|q| q.name == z.points[1].name));
    // A fixed `set` enters every point (and so its name).
    let fixed = write(
        &d,
        "f.ron",
        "(base: \"base.ron\", name: \"p\", combine: Zip, set: {\"box.ly\": 5.0, duration_periods: 0.25}, axes: {\"drive.gamma\": [0.62]})",
    );
    let f = plan::expand(plan::read(&fixed).unwrap(), None).unwrap();
    assert_eq!(f.points[0].scenario.domain.ly, 5.0);
    assert_eq!(f.points[0].scenario.duration_periods, 0.25);
    assert!(!p.points.iter().any(|q| q.name == f.points[0].name));
    // The point files hold the scenario, which loads as written.
    let out = d.join("written");
    p.write(&out).unwrap();
    for q in &p.points {
        let (s, _) =
            grainspread::scenario::load_file(&out.join(format!("points/{}.ron", q.name))).unwrap();
        assert_eq!(s, q.scenario);
    }
    let list = std::fs::read_to_string(out.join("points.txt")).unwrap();
    assert_eq!(list.lines().count(), 6);
}

#[test]
fn every_bad_sweep_is_refused_with_exit_2_naming_file_field_and_value() {
    let d = setup("bad");
    let cases: &[(&str, &[&str], &[&str])] = &[
        (
            r#"(base: "base.ron", combine: Product, axes: { "drive.gammma": [1.0] })"#,
            &[],
            &["bad.ron:1:", "drive.gammma", "unknown field `gammma`"],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { "nofield.x": [1] })"#,
            &[],
            &["bad.ron:1:", "nofield", "unknown field"],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { "drive.gamma": [1.0, "x"] })"#,
            &[],
            &["bad.ron:1:", "drive.gamma", "`\"x\"`", "invalid type"],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { "drive.gamma": [-1.0] })"#,
            &[],
            &["bad.ron:1:", "drive.gamma", "-1.0", "allowed"],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { plate: [Bumpy(lambda: 1.0), Knobbly] })"#,
            &[],
            &["bad.ron:1:", "plate", "Knobbly", "unknown variant"],
        ),
        (
            "(base: \"base.ron\", combine: Product,\n axes: { \"drive.gamma\": [] })",
            &[],
            &["bad.ron:2:", "drive.gamma", "empty"],
        ),
        (
            r#"(base: "base.ron", combine: Zip, axes: { "drive.gamma": [1.0, 2.0], "box.ly": [4.0] })"#,
            &[],
            &[
                "bad.ron:1:",
                "Zip",
                "`drive.gamma` has 2 values",
                "`box.ly` has 1",
            ],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { "drive.gamma": [1.0, 2.0], "box.ly": [4.0, 5.0] })"#,
            &["--max-points", "3"],
            &["bad.ron", "4 points", "--max-points 3", "--yes"],
        ),
        (
            r#"(base: "base.ron", combine: Cross, axes: { plate: [Smooth] })"#,
            &[],
            &["bad.ron:1:", "combine", "Cross", "Product or Zip"],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { plate: [Smooth] }, colour: 1)"#,
            &[],
            &["bad.ron:1:", "colour"],
        ),
        (
            r#"(base: "missing.ron", combine: Product, axes: { plate: [Smooth] })"#,
            &[],
            &["bad.ron", "base", "missing.ron"],
        ),
        (
            // A start set by an axis is checked after the sets, naming the point.
            r#"(base: "base.ron", combine: Product, axes: { start: [HeapFile("gone.heap.json")] })"#,
            &[],
            &[
                "bad.ron",
                "point 1",
                "field `start`",
                "\"gone.heap.json\" does not exist",
            ],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { }"#,
            &[],
            &["bad.ron"],
        ),
        (
            r#"(base: "base.ron", combine: Product, axes: { "drive.gamma": [1.0, 1.0] })"#,
            &[],
            &["bad.ron", "same scenario"],
        ),
        (
            r#"(base: "base.ron", combine: Product, set: { "box.ly": -4.0 }, axes: { plate: [Smooth] })"#,
            &[],
            &["bad.ron:1:", "box.ly", "-4.0", "allowed"],
        ),
    ];
    for (text, extra, wanted) in cases {
        write(&d, "bad.ron", text);
        let mut args = vec!["bad.ron"];
        args.extend_from_slice(extra);
        let (code, out, err) = sweep(&d, &args);
        assert_eq!(code, 2, "{text}: {out}{err}");
        for w in *wanted {
            assert!(err.contains(w), "{text}: `{w}` not in: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(!d.join("out").exists(), "{text}: something was written");
    }
    // More than the default 1,000 points without --yes.
    let many: Vec<String> = (0..11)
        .map(|k| format!("{:.2}", 0.5 + 0.1 * k as f64))
        .collect();
    let big = format!(
        "(base: \"base.ron\", combine: Product, axes: {{\"drive.gamma\": [{g}], \"box.ly\": [{l}], seed: [{s}]}})",
        g = many.join(", "),
        l = (0..10).map(|k| format!("{}.0", 4 + k)).collect::<Vec<_>>().join(", "),
        s = (1..=10).map(|k| k.to_string()).collect::<Vec<_>>().join(", ")
    );
    write(&d, "big.ron", &big);
    let (code, _, err) = sweep(&d, &["big.ron"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("1100 points") && err.contains("--max-points 1000"),
        "{err}"
    );
    assert!(!d.join("out").exists());
    // Flags.
    write(
        &d,
        "ok.ron",
        r#"(base: "base.ron", combine: Zip, axes: { plate: [Smooth] })"#,
    );
    for (args, wanted) in [
        (&["ok.ron", "--dry-run"][..], "--dry-run goes with --slurm"),
        (&["ok.ron", "--jobs", "0"][..], "--jobs 0"),
        (&["ok.ron", "--max-wall", "soon"][..], "--max-wall"),
        (&["ok.ron", "--max-steps", "0"][..], "--max-steps: value 0"),
        (
            &["ok.ron", "--slurm", "--dry-run", "--time", "4m"][..],
            "more than 300 s",
        ),
        (
            &["ok.ron", "--slurm", "--dry-run", "--time", "later"][..],
            "--time later",
        ),
        (&["missing.ron"][..], "missing.ron"),
    ] {
        let (code, out, err) = sweep(&d, args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(err.contains(wanted), "{args:?}: {err}");
    }
    let (code, _, err) = sweep(&d, &["collect", "nowhere"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a sweep folder"), "{err}");
}

#[test]
fn a_tiny_sweep_runs_skips_finished_points_and_is_collected() {
    let d = setup("run");
    write(
        &d,
        "tiny.ron",
        r#"(
            base: "base.ron",
            combine: Zip,
            axes: {
                "drive.gamma": [0.80, 1.10, 1.10],
                plate: [Bumpy(lambda: 1.0), Bumpy(lambda: 1.0), Bumpy(lambda: 0.5)],
            },
        )"#,
    );
    let (code, out, err) = sweep(&d, &["tiny.ron", "--jobs", "2"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("3 done now, 0 finished before, 0 failed"),
        "{out}"
    );
    assert!(
        err.contains("3 points: 0 finished before, 0 to resume from a checkpoint, 3 to run"),
        "{err}"
    );
    assert!(err.contains("3 of 3 points done, 0 running"), "{err}");
    let dir = d.join("out/tiny");
    let m: plan::Manifest =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(m.points.len(), 3);
    assert_eq!(m.axes, ["drive.gamma", "plate"]);
    for p in &m.points {
        for ext in [
            "mcap",
            "summary.json",
            "timeseries.csv",
            "analysis/analysis.json",
        ] {
            let f = dir.join(format!("{}.{ext}", p.name));
            assert!(f.exists(), "{} missing", f.display());
        }
        assert!(!dir.join(format!("{}.checkpoint", p.name)).exists());
    }
    let mcap = dir.join(format!("{}.mcap", m.points[0].name));
    let before = std::fs::metadata(&mcap).unwrap().modified().unwrap();
    // Again: every point is finished, nothing runs.
    let (code, out, err) = sweep(&d, &["tiny.ron", "--jobs", "2"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("0 done now, 3 finished before"), "{out}");
    assert_eq!(out.matches("finished before (skipped)").count(), 3, "{out}");
    assert_eq!(
        std::fs::metadata(&mcap).unwrap().modified().unwrap(),
        before
    );
    // Collect: the table and the CSV, with the study's exponents at Gamma 0.80 and 1.10 on
    // lambda = 1 (half a period is too short for the fits themselves: empty cells).
    let (code, out, err) = sweep(&d, &["collect", "out/tiny"]);
    assert_eq!(code, 0, "{out}{err}");
    let c = dir.join("collected");
    let csv = std::fs::read_to_string(c.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(lines[0].starts_with("name,drive.gamma,plate,status,gamma,lambda,inertial_number,m,m_err,n,n_err,study_m,study_n,mu_plateau"));
    let cell = |line: &str, col: &str| -> String {
        let k = lines[0].split(',').position(|h| h == col).unwrap();
        line.split(',').nth(k).unwrap().to_string()
    };
    assert_eq!(cell(lines[1], "status"), "finished");
    assert_eq!(cell(lines[1], "gamma"), "0.8");
    assert_eq!(cell(lines[1], "study_m"), "0.78");
    assert_eq!(cell(lines[2], "study_n"), "0.46");
    assert_eq!(cell(lines[3], "lambda"), "0.5");
    assert_eq!(
        cell(lines[3], "study_m"),
        "",
        "the study has no exponents at lambda 0.5"
    );
    assert!(
        cell(lines[1], "phi_plateau").parse::<f64>().is_ok(),
        "{csv}"
    );
    let md = std::fs::read_to_string(c.join("sweep.md")).unwrap();
    assert!(md.contains("3 of 3 points collected"), "{md}");
    assert!(md.contains("| point | drive.gamma | plate | Gamma | lambda | m | study m | n | study n | mu plateau | phi plateau | status |"), "{md}");
    assert!(md.contains(&m.points[2].name));
    assert!(md.contains("## mu(I) and phi(I) per plate"));
    for f in [
        "m_n_vs_gamma.svg",
        "m_n_vs_gamma.png",
        "m_n_vs_lambda.svg",
        "m_n_vs_lambda.png",
        "mu_of_I.svg",
        "phi_of_I.png",
        "across_runs.json",
    ] {
        assert!(c.join(f).exists(), "{f} missing");
    }
}

#[test]
fn a_stopped_sweep_goes_on_from_its_checkpoints() {
    let d = setup("resume");
    write(
        &d,
        "long.ron",
        r#"(base: "base.ron", combine: Product, set: { duration_periods: 2.0 },
            axes: { "drive.gamma": [0.80, 1.10] })"#,
    );
    let (code, out, err) = sweep(&d, &["long.ron", "--jobs", "1", "--max-wall", "1s"]);
    assert_eq!(code, 75, "{out}{err}");
    assert!(out.contains("stopped by the wall-time limit"), "{out}");
    assert!(err.contains("go on with:"), "{err}");
    let dir = d.join("out/long");
    let checkpoints = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "checkpoint")
        })
        .count();
    assert_eq!(checkpoints, 1, "{out}");
    assert!(out.contains("not started"), "{out}");
    let (code, out, err) = sweep(&d, &["long.ron", "--jobs", "1"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        err.contains("1 to resume from a checkpoint, 1 to run"),
        "{err}"
    );
    assert!(out.contains("done (resumed)"), "{out}");
    assert!(out.contains("2 done now"), "{out}");
}

#[test]
fn slurm_dry_run_writes_an_array_that_requeues_and_a_collection_after_it() {
    let d = setup("slurm");
    write(
        &d,
        "s.ron",
        r#"(base: "base.ron", name: "onslurm", combine: Product,
            axes: { "drive.gamma": [0.62, 0.80, 1.10], "box.ly": [4.0, 5.0] })"#,
    );
    let (code, out, err) = sweep(
        &d,
        &[
            "s.ron",
            "--slurm",
            "--dry-run",
            "--partition",
            "short",
            "--time",
            "1h30m",
            "--mem",
            "2G",
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("6 array tasks"), "{out}");
    let sl = d.join("out/onslurm/slurm");
    let array = std::fs::read_to_string(sl.join("sweep.sbatch")).unwrap();
    for want in [
        "#SBATCH --array=0-5\n",
        "#SBATCH --signal=B:USR1@300\n",
        "#SBATCH --requeue\n",
        "#SBATCH --time=01:30:00\n",
        "#SBATCH --mem=2G\n",
        "#SBATCH --cpus-per-task=1\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --open-mode=append\n",
        "trap 'kill -USR1 \"$pid\" 2>/dev/null' USR1 TERM",
        "chunk run \"$scenario\" --out \"$dir\" --quiet\n[ \"$rc\" -eq 75 ] && requeue\n",
        "\"$bin\" \"$@\" &",
        "scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"",
        "export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}",
    ] {
        assert!(array.contains(want), "`{want}` not in:\n{array}");
    }
    let collect = std::fs::read_to_string(sl.join("collect.sbatch")).unwrap();
    assert!(collect.contains("sweep collect \"$dir\""), "{collect}");
    let submit = std::fs::read_to_string(sl.join("submit.sh")).unwrap();
    assert!(
        submit.contains("sbatch --parsable \"$dir/slurm/sweep.sbatch\""),
        "{submit}"
    );
    assert!(
        submit.contains("--dependency=afterok:$array \"$dir/slurm/collect.sbatch\""),
        "{submit}"
    );
    // The tasks are the point files, which load; the binary is beside the scripts.
    let tasks = std::fs::read_to_string(sl.join("tasks.txt")).unwrap();
    assert_eq!(tasks.lines().count(), 6);
    for t in tasks.lines() {
        let (scenario, heap) = t.split_once('\t').unwrap();
        assert_eq!(heap, "-", "a generated start shares no prepared heap");
        grainspread::scenario::load_file(Path::new(scenario)).unwrap();
    }
    assert!(sl.join("grainspread").is_file());
    for f in ["sweep.sbatch", "collect.sbatch", "submit.sh"] {
        let o = Command::new("bash")
            .arg("-n")
            .arg(sl.join(f))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // A task run outside Slurm (as Slurm would start it, task 0): runs its point, then finds
    // it finished.
    let task = |k: &str| {
        let o = Command::new("bash")
            .arg(sl.join("sweep.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", k)
            .env_remove("SLURM_ARRAY_JOB_ID")
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr),
        )
    };
    let (code, text) = task("0");
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("grainspread run exited 0"), "{text}");
    let first = tasks.lines().next().unwrap().split('\t').next().unwrap();
    let name = Path::new(first)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .to_string();
    assert!(d.join(format!("out/onslurm/{name}.summary.json")).exists());
    let (code, text) = task("0");
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("is finished already"), "{text}");
    let (code, text) = task("6");
    assert_eq!(code, Some(2), "{text}");
    // Submitting without sbatch on PATH: exit 2, the scripts still written.
    let o = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .current_dir(&d)
        .args([
            "--quiet", "--out", "out", "sweep", "s.ron", "--slurm", "--time", "2:00:00",
        ])
        .env("PATH", d.join("no-such-dir"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sbatch is not on PATH") && err.contains("submit.sh"),
        "{err}"
    );
    let array = std::fs::read_to_string(sl.join("sweep.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --time=02:00:00\n") && !array.contains("--partition"));
}

#[test]
fn values_are_kept_as_written_with_their_lines_and_columns() {
    let t = "(\n  base: \"b.ron\", // c\n  combine: Zip,\n  axes: {\n    \"drive.gamma\": [0.5, 1.0],\n    plate: [Bumpy(lambda: 1.0), Smooth, ],\n  },\n)\n";
    let f = plan::parse(t, Path::new("dir/s.ron")).unwrap();
    assert_eq!(f.base, Path::new("dir/b.ron"));
    assert_eq!(f.name, "s");
    assert_eq!(f.combine, Combine::Zip);
    assert_eq!(f.axes[0].field.text, "drive.gamma");
    assert_eq!(f.axes[1].values[0].text, "Bumpy(lambda: 1.0)");
    assert_eq!((f.axes[1].values[1].line, f.axes[1].values[1].col), (6, 33));
    assert_eq!(plan::count(Combine::Product, &f.axes), 4);
    assert!(plan::parse(
        "(base: \"b\", combine: Product, axes: {x: [1}",
        Path::new("s")
    )
    .is_err());
}
