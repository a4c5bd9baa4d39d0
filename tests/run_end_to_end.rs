//! End to end: a short run's MCAP log read back (Rust `mcap` reader and Python `mcap` with
//! protobuf decoding) equals what the simulation had; runs are deterministic; a vibrated heap
//! spreads and loses no grain.

mod common;
use foxglove::messages::PointCloud;
use foxglove::Decode;
use grainspread::analysis::frame::Frame;
use grainspread::output::mcap_recorder::{GRAINS_TOPIC, METRICS_TOPIC, PLATE_TOPIC, SCENE_TOPIC};
use grainspread::output::{Output, RunInfo, Sample};
use grainspread::pipeline::run::{run_with, standard_outputs, RunOptions};
use grainspread::pipeline::simulation::Simulation;
use grainspread::scenario::Scenario;
use std::collections::BTreeMap;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// An observer that keeps every logged frame.
struct Capture(Arc<Mutex<Vec<Frame>>>);

impl Output for Capture {
    fn setup(&mut self, _: &RunInfo) -> io::Result<()> {
        Ok(())
    }
    fn write(&mut self, s: &Sample) -> io::Result<()> {
        if s.is_frame {
            self.0.lock().unwrap().push(s.frame.clone());
        }
        Ok(())
    }
    fn finish(&mut self) -> io::Result<Vec<PathBuf>> {
        Ok(vec![])
    }
    fn checkpoint(&mut self) -> io::Result<Vec<u8>> {
        Ok(vec![])
    }
    fn resume(&mut self, _: &RunInfo, _: &[u8]) -> io::Result<()> {
        Ok(())
    }
}

fn run_captured(
    s: &Scenario,
    dir: &Path,
) -> (grainspread::output::summary::RunSummary, Vec<Frame>) {
    let frames = Arc::new(Mutex::new(Vec::new()));
    let mut outputs = standard_outputs(s, dir);
    outputs.push(Box::new(Capture(frames.clone())));
    let opts = RunOptions::in_dir(&dir);
    let summary =
        run_with(&mut Simulation::new(s), &s.to_ron(), outputs, &opts).expect("run succeeds");
    let f = frames.lock().unwrap().clone();
    (summary, f)
}

#[test]
fn mcap_round_trip_rust_and_python() {
    let s = common::small("roundtrip", 150, 1.0);
    let dir = common::temp_dir("roundtrip");
    let (summary, frames) = run_captured(&s, &dir);
    let path = dir.join("roundtrip.mcap");
    assert!(path.exists() && !dir.join("roundtrip.mcap.partial").exists());
    // 1 period, samples every T/8 -> 9 samples; frames every 2/8 -> 5; scenes every 2 frames -> 3.
    assert_eq!((summary.samples, summary.frames), (9, 5));
    assert_eq!(frames.len(), 5);

    let bytes = std::fs::read(&path).unwrap();
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut clouds = Vec::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        *counts.entry(msg.channel.topic.clone()).or_default() += 1;
        if msg.channel.topic == GRAINS_TOPIC {
            assert_eq!(
                msg.channel.schema.as_ref().unwrap().name,
                "foxglove.PointCloud"
            );
            clouds.push((msg.log_time, PointCloud::decode(&msg.data[..]).unwrap()));
        }
    }
    let want: BTreeMap<String, u64> = [
        (GRAINS_TOPIC, 5),
        (METRICS_TOPIC, 9),
        (PLATE_TOPIC, 9),
        (SCENE_TOPIC, 3),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect();
    assert_eq!(counts, want);
    for (k, (log_time, cloud)) in clouds.iter().enumerate() {
        let f = &frames[k];
        assert_eq!(*log_time, (f.t * 1e9).round() as u64);
        assert_eq!(cloud.data.len(), 40 * f.len());
        for i in 0..f.len() {
            let rec: Vec<f32> = (0..10)
                .map(|c| {
                    f32::from_le_bytes(
                        cloud.data[40 * i + 4 * c..40 * i + 4 * c + 4]
                            .try_into()
                            .unwrap(),
                    )
                })
                .collect();
            let p = f.positions[i];
            let (v, w) = (f.velocities[i], f.spins[i]);
            assert_eq!(
                rec,
                vec![p[0], p[1], p[2], f.radii[i], v[0], v[1], v[2], w[0], w[1], w[2]],
                "frame {k} grain {i}"
            );
        }
    }
    let summary_file = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary_file.attachment_indexes.len(), 2);

    // The same file through Python's mcap + protobuf readers.
    let checked: Vec<serde_json::Value> = [0usize, 4]
        .iter()
        .map(|&k| {
            serde_json::json!({
                "index": k, "t": frames[k].t, "positions": frames[k].positions,
                "radii": frames[k].radii, "velocities": frames[k].velocities, "spins": frames[k].spins,
            })
        })
        .collect();
    let expected =
        serde_json::json!({ "counts": want, "n_grains": frames[0].len(), "frames": checked });
    let expected_path = dir.join("expected.json");
    std::fs::write(&expected_path, expected.to_string()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/check_mcap.py");
    let out = std::process::Command::new("python3")
        .args([
            script,
            path.to_str().unwrap(),
            expected_path.to_str().unwrap(),
        ])
        .output();
    match out {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            let err = String::from_utf8_lossy(&o.stderr);
            let missing = err.contains("ModuleNotFoundError");
            if missing && std::env::var_os("CI").is_none() {
                eprintln!("SKIPPED python check (pip install mcap mcap-protobuf-support): {err}");
            } else {
                panic!("python reader: {err}{}", String::from_utf8_lossy(&o.stdout));
            }
        }
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("SKIPPED python check: no python3: {e}")
        }
        Err(e) => panic!("python3 missing in CI: {e}"),
    }

    // And through Rerun's own MCAP checker (pip install rerun-sdk).
    let rerun = std::process::Command::new("python3")
        .args(["-m", "rerun", "mcap", "check", path.to_str().unwrap()])
        .output();
    match rerun {
        Ok(o) => {
            let text = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            if text.contains("No module named") && std::env::var_os("CI").is_none() {
                eprintln!("SKIPPED rerun mcap check (pip install rerun-sdk)");
                return;
            }
            assert!(o.status.success(), "rerun mcap check failed: {text}");
            for topic in [GRAINS_TOPIC, SCENE_TOPIC, PLATE_TOPIC, METRICS_TOPIC] {
                let line = text
                    .lines()
                    .find(|l| l.split_whitespace().any(|w| w == topic))
                    .unwrap_or_else(|| panic!("{topic} not in {text}"));
                assert!(line.trim_start().starts_with("ok"), "rerun: {line}");
            }
        }
        Err(e) => panic!("python3 missing: {e}"),
    }
}

#[test]
fn same_seed_gives_a_bit_identical_run() {
    let s = common::small("det", 120, 0.5);
    let (da, db) = (common::temp_dir("det-a"), common::temp_dir("det-b"));
    let (_, a) = run_captured(&s, &da);
    let (_, b) = run_captured(&s, &db);
    assert_eq!(a, b);
    // The whole files, byte for byte (log times are simulated time, attachments carry no clock).
    for f in ["det.mcap", "det.timeseries.csv"] {
        let (x, y) = (
            std::fs::read(da.join(f)).unwrap(),
            std::fs::read(db.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between two runs of the same scenario");
    }
    let mut other = s.clone();
    other.seed = 2;
    let (_, c) = run_captured(&other, &common::temp_dir("det-c"));
    assert_ne!(a.last().unwrap().positions, c.last().unwrap().positions);
}

#[test]
fn vibrated_heap_spreads_and_keeps_every_grain() {
    let s = common::small("spread", 500, 4.0);
    let dir = common::temp_dir("spread");
    let (summary, frames) = run_captured(&s, &dir);
    assert!(summary.error.is_none());
    assert!(
        summary.end.width > summary.start.width + 2.0,
        "W {} -> {}",
        summary.start.width,
        summary.end.width
    );
    assert!(
        summary.end.height < summary.start.height,
        "H {} -> {}",
        summary.start.height,
        summary.end.height
    );
    let last = frames.last().unwrap();
    assert_eq!(last.len(), 500);
    let half_lx = s.domain.lx as f32 / 2.0;
    for p in &last.positions {
        assert!(
            p[2] > 0.0 && p[0].abs() < half_lx && p[1] > 0.0 && p[1] < s.domain.ly as f32,
            "{p:?}"
        );
    }
    let csv = std::fs::read_to_string(dir.join("spread.timeseries.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "t,t_over_T,H,W,ke_per_grain,plate_x"
    );
    assert_eq!(csv.lines().count() as u64, 1 + summary.samples);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("spread.summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["n_grains"], 500);
}

#[test]
fn a_grain_reaching_the_box_end_stops_the_run_with_a_clear_error_and_valid_files() {
    let mut s = common::small("escape", 500, 6.0);
    s.domain.lx = 46.0;
    let dir = common::temp_dir("escape");
    let opts = RunOptions::in_dir(&dir);
    let err = grainspread::pipeline::run::run(&s, &s.to_ron(), &opts)
        .expect_err("the heap must reach x = +/-23");
    let msg = err.to_string();
    assert!(msg.contains("reached the box end |x| = 23"), "{msg}");
    // The log up to the failure is complete and readable, and the summary says why it stopped.
    let bytes = std::fs::read(dir.join("escape.mcap")).unwrap();
    let n = mcap::MessageStream::new(&bytes)
        .unwrap()
        .filter(|m| m.is_ok())
        .count();
    assert!(n > 0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("escape.summary.json")).unwrap())
            .unwrap();
    assert!(json["error"].as_str().unwrap().contains("box end"));
}

#[test]
fn ctrl_c_finishes_a_valid_log_and_exits_130() {
    let s = common::small("interrupted", 150, 500.0);
    let dir = common::temp_dir("ctrlc");
    let path = dir.join("interrupted.ron");
    std::fs::write(&path, s.to_ron()).unwrap();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let partial = dir.join("interrupted.mcap.partial");
    let t0 = std::time::Instant::now();
    while !partial.exists() {
        assert!(t0.elapsed().as_secs() < 120, "the drive never started");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    assert!(String::from_utf8_lossy(&out.stdout).contains("INTERRUPTED"));
    assert!(!partial.exists());
    let bytes = std::fs::read(dir.join("interrupted.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished file has a summary section");
    assert!(summary.stats.unwrap().message_count > 0);
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("interrupted.summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["interrupted"], true);
}

#[test]
fn a_grain_below_the_plate_is_reported_as_a_leak() {
    let s = common::small("leak", 10, 1.0);
    let below = grainspread::geometry::Sphere {
        centre: [0.0, 2.0, -0.3],
        radius: 0.5,
    };
    let scene = grainspread::dynamics::scene::Scene::with_grains(&s, &[below]);
    let mut sim = Simulation::from_scene(&s, scene);
    sim.start_drive();
    let err = sim.step().expect_err("a grain centre at z < 0 has leaked");
    assert!(
        matches!(
            err,
            grainspread::pipeline::simulation::SimError::Leaked { grain: 0, .. }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("leaked below the plate"));
}

/// Without a terminal (a job's log) and without `--quiet`, a run prints a plain progress line at
/// every tenth of a stage instead of the bar; `--quiet` prints none.
#[test]
fn progress_without_a_terminal_is_a_line_every_tenth_of_a_stage() {
    let dir = common::temp_dir("plain-progress");
    std::fs::write(dir.join("tiny.ron"), common::TINY).unwrap();
    let (code, _, err) = common::grainspread_in(&dir, &["run", "tiny.ron", "--out", "out"]);
    assert_eq!(code, 0, "{err}");
    let drive: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress drive: "))
        .collect();
    assert!(
        drive
            .first()
            .is_some_and(|l| l.starts_with("progress drive: 0 % (0/")),
        "{err}"
    );
    assert!(
        drive.last().is_some_and(|l| l.contains(" 100 % (")),
        "{err}"
    );
    assert!(drive.len() >= 3 && drive.len() <= 11, "{drive:?}");
    assert!(
        drive
            .iter()
            .any(|l| l.contains("t/T") && l.contains("| ETA ")),
        "{drive:?}"
    );
    assert!(
        err.lines().any(|l| l.starts_with("progress settle: ")),
        "{err}"
    );
    let (code, _, quiet) =
        common::grainspread_in(&dir, &["run", "tiny.ron", "--out", "out2", "--quiet"]);
    assert_eq!(code, 0, "{quiet}");
    assert!(!quiet.contains("progress "), "{quiet}");
}

/// A resumed run's progress starts at its checkpoint's step with no ETA yet: the estimate counts
/// only the steps done since, not the jump to the checkpoint's step (which once read "ETA 27
/// seconds" for a stage 1.5 h from its end).
#[test]
fn a_resumed_stage_starts_at_its_checkpoint_with_no_eta_yet() {
    let dir = common::temp_dir("resumed-progress");
    std::fs::write(dir.join("tiny.ron"), common::TINY).unwrap();
    let args = ["run", "tiny.ron", "--out", "out"];
    let (code, _, err) =
        common::grainspread_in(&dir, &[&args[..], &["--max-steps", "100"]].concat());
    assert_eq!(code, 75, "{err}");
    let (code, _, err) = common::grainspread_in(&dir, &args);
    assert_eq!(code, 0, "{err}");
    let drive: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress drive: "))
        .collect();
    let first = drive.first().copied().unwrap_or_default();
    assert!(
        first.contains("(100/") && first.ends_with("| ETA -"),
        "{err}"
    );
    assert!(
        drive.last().is_some_and(|l| l.contains(" 100 % (")),
        "{err}"
    );
}
