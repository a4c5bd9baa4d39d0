//! `grainspread sweep --slurm` on a real Slurm (issue 17, item 4): a sweep of four small points
//! submitted as a job array with a collection job after it, one point stopped by its own
//! `--max-steps` (exit 75; a step count, not a wall time, so that the stop does not depend on
//! the machine's speed), requeued by its job script (`scontrol requeue`) and finished through
//! resume; the collected table and every point's time series are then byte for byte those of
//! the same sweep run here.
//!
//! Needs a running Slurm with `sbatch`, `squeue` and `scontrol` on PATH, so it is `#[ignore]`d
//! in plain `cargo test`. CI starts a one-node Slurm (`scripts/slurm/one-node.sh start DIR`) and
//! runs it with `cargo test --release --test sweep_slurm -- --ignored` (see `.ci/run`). It takes
//! about 3 minutes, 2 of them Slurm's fixed delay before a requeued job may start again.

mod common;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Three short points (399 steps each after the settling) and a long one (7,996 steps), which
/// `--max-steps 5000` stops once.
const SWEEP: &str = r#"(
    base: "base.ron",
    name: "slurm",
    combine: Zip,
    axes: {
        "drive.gamma": [0.62, 0.80, 1.10, 2.47],
        "duration_periods": [0.5, 0.5, 0.5, 20.0],
    },
)
"#;

fn grainspread(dir: &Path, args: &[&str]) -> (i32, String) {
    let mut all = vec!["--quiet"];
    all.extend_from_slice(args);
    let (code, out, err) = common::grainspread_in(dir, &all);
    (code, format!("{out}{err}"))
}

/// The numbers after "array job " and "collection job " in the submission's report.
fn job_ids(report: &str) -> (String, String) {
    let after = |key: &str| -> String {
        let i = report
            .find(key)
            .unwrap_or_else(|| panic!("{key} in {report}"))
            + key.len();
        report[i..]
            .chars()
            .take_while(|c| c.is_ascii_digit())
            .collect()
    };
    (after("array job "), after("collection job "))
}

fn queued(jobs: &str) -> String {
    let o = Command::new("squeue")
        .args(["-h", "-j", jobs, "-o", "%i %T %r"])
        .output()
        .expect("squeue on PATH");
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

#[test]
#[ignore = "needs a running Slurm: CI starts one (scripts/slurm/one-node.sh) and runs it with --ignored"]
fn a_sweep_on_slurm_requeues_a_stopped_task_and_collects_what_a_local_sweep_does() {
    let dir = common::temp_dir("sweep_slurm");
    std::fs::write(dir.join("base.ron"), common::TINY).unwrap();
    std::fs::write(dir.join("slurm.ron"), SWEEP).unwrap();

    // Here: two points at a time, then the collection.
    let (code, out) = grainspread(
        &dir,
        &["--out", "local", "sweep", "slurm.ron", "--jobs", "2"],
    );
    assert_eq!(code, 0, "{out}");
    let (code, out) = grainspread(&dir, &["sweep", "collect", "local/slurm"]);
    assert_eq!(code, 0, "{out}");

    // On Slurm: every chunk stops itself after 5,000 steps.
    let (code, out) = grainspread(
        &dir,
        &[
            "--out",
            "cluster",
            "sweep",
            "slurm.ron",
            "--slurm",
            "--max-steps",
            "5000",
            "--mem",
            "1G",
            "--time",
            "00:30:00",
        ],
    );
    assert_eq!(code, 0, "{out}");
    let (array, collect) = job_ids(&out);
    let jobs = format!("{array},{collect}");
    let t0 = Instant::now();
    let mut last = String::new();
    loop {
        let q = queued(&jobs);
        if q.is_empty() {
            break;
        }
        if q != last {
            eprintln!(
                "[{:>4.0} s] {}",
                t0.elapsed().as_secs_f64(),
                q.replace('\n', "; ")
            );
            last = q;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(900),
            "the jobs are not done after 15 minutes: {last}"
        );
        std::thread::sleep(Duration::from_secs(2));
    }

    let local = dir.join("local/slurm");
    let cluster = dir.join("cluster/slurm");
    let logs: Vec<String> = std::fs::read_dir(cluster.join("slurm/logs"))
        .unwrap()
        .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
        .collect();
    let all = logs.join("\n----\n");
    // The collection ran (afterok: only once every task had ended with exit 0).
    assert!(
        cluster.join("collected/sweep.csv").is_file(),
        "no collected table; the logs:\n{all}"
    );
    // The long point's task was stopped by its own --max-steps, requeued itself and went on
    // from its checkpoint; the short ones were not stopped.
    let stopped: Vec<&String> = logs
        .iter()
        .filter(|l| l.contains("grainspread run exited 75"))
        .collect();
    assert_eq!(stopped.len(), 1, "not one task stopped: {all}");
    for l in &stopped {
        assert!(
            l.contains("step limit (--max-steps 5000)"),
            "not by the step limit: {l}"
        );
        assert!(l.contains("(restart 1)"), "not requeued: {l}");
        assert!(l.contains("resuming"), "not resumed: {l}");
        assert!(l.contains("grainspread run exited 0"), "not finished: {l}");
    }
    // The same numbers as the sweep run here: the collected table, and each point's series.
    assert_eq!(
        std::fs::read_to_string(cluster.join("collected/sweep.csv")).unwrap(),
        std::fs::read_to_string(local.join("collected/sweep.csv")).unwrap(),
        "the collected tables differ"
    );
    let mut points = 0;
    for e in std::fs::read_dir(&local).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.ends_with(".timeseries.csv") {
            points += 1;
            assert_eq!(
                std::fs::read(&p).unwrap(),
                std::fs::read(cluster.join(&name)).unwrap(),
                "{name} differs"
            );
            assert!(!cluster
                .join(name.replace(".timeseries.csv", ".checkpoint"))
                .exists());
        }
    }
    assert_eq!(points, 4);
}
