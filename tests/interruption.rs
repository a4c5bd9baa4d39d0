//! Interruption: SIGTERM finishes a valid log, leaves a checkpoint, says at which t/T the run
//! stopped and exits 75 (resume it: tests/checkpoint.rs); after
//! kill -9 the `.mcap.partial` is readable up to its last flushed chunk (Python `mcap`,
//! record by record) and `grainspread recover` turns it into a complete log.

mod common;
use grainspread::io::mcap_check::{open_mcap, McapError};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn_long_run(name: &str, dir: &Path) -> (Child, PathBuf) {
    let mut s = common::small(name, 150, 500.0);
    s.output.flush_every_samples = 1;
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, s.to_ron()).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, dir.join(format!("{name}.mcap.partial")))
}

fn sigterm(child: &Child) {
    let ok = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// Waits until the partial log holds a few flushed samples.
fn wait_for_samples(partial: &Path) {
    let t0 = Instant::now();
    let mut last = 0;
    let mut grown = 0;
    while grown < 4 {
        assert!(t0.elapsed().as_secs() < 180, "the drive never started");
        let len = std::fs::metadata(partial).map(|m| m.len()).unwrap_or(0);
        if len > last {
            last = len;
            grown += 1;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn sigterm_finishes_the_log_and_says_where_it_stopped() {
    let dir = common::temp_dir("sigterm");
    let (child, partial) = spawn_long_run("term", &dir);
    wait_for_samples(&partial);
    sigterm(&child);
    let out = child.wait_with_output().unwrap();
    // SIGTERM (a cluster's wall-time warning): checkpoint, finished files, exit 75.
    assert_eq!(out.status.code(), Some(75));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("STOPPED TO RESUME at t/T = "), "{text}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("resume with: "), "{err}");
    assert!(dir.join("term.checkpoint").is_file());
    assert!(!partial.exists());
    let log = open_mcap(&dir.join("term.mcap")).expect("a complete log");
    assert!(log.summary.stats.unwrap().message_count > 0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("term.summary.json")).unwrap())
            .unwrap();
    assert!(
        json["stopped"].as_str().unwrap().contains("signal"),
        "{json}"
    );
    assert!(json["periods_done"].as_f64().unwrap() > 0.0);
}

#[test]
fn after_kill_9_the_log_is_readable_and_recoverable() {
    let dir = common::temp_dir("kill9");
    let (mut child, partial) = spawn_long_run("killed", &dir);
    wait_for_samples(&partial);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(partial.exists() && !dir.join("killed.mcap").exists());
    // Rerunning into the same folder would start that log afresh: refused.
    let again = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args([
            "run",
            dir.join("killed.ron").to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("grainspread recover"));
    assert!(partial.exists());

    // Our reader says it is cut short, and how much is readable.
    let readable = match open_mcap(&partial) {
        Err(McapError::Truncated { messages, .. }) => messages,
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a killed run's log cannot be complete"),
    };
    assert!(readable > 0);

    // The reference Python reader, record by record (no summary needed).
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/read_partial.py");
    let py = Command::new("python3")
        .args([script, partial.to_str().unwrap()])
        .output();
    let mut python_count = None;
    match py {
        Ok(o) if o.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v["complete"], false, "{v}");
            let m = v["messages"].as_object().unwrap();
            assert!(
                m["/grains"].as_u64().unwrap() > 0 && m["/metrics"].as_u64().unwrap() > 0,
                "{v}"
            );
            python_count = Some(m.values().map(|n| n.as_u64().unwrap()).sum::<u64>());
        }
        Ok(o)
            if std::env::var_os("CI").is_none()
                && String::from_utf8_lossy(&o.stderr).contains("ModuleNotFoundError") =>
        {
            eprintln!("SKIPPED python check (pip install mcap)");
        }
        Ok(o) => panic!("python: {}", String::from_utf8_lossy(&o.stderr)),
        Err(e) if std::env::var_os("CI").is_none() => eprintln!("SKIPPED: no python3: {e}"),
        Err(e) => panic!("{e}"),
    }
    if let Some(n) = python_count {
        assert_eq!(n, readable, "Python and Rust read the same messages");
    }

    // Recovery into a complete log, with the metadata and attachments.
    let out = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["recover", partial.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = open_mcap(&dir.join("killed.mcap")).expect("recovered log is complete");
    assert_eq!(log.summary.stats.as_ref().unwrap().message_count, readable);
    assert_eq!(log.summary.attachment_indexes.len(), 2);
    assert_eq!(log.summary.metadata_indexes.len(), 1);
    // A second recover does not overwrite it without --force.
    let again = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["recover", partial.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
}

#[test]
fn sigterm_during_prepare_names_the_stage_and_time_keeps_the_old_heap_and_a_checkpoint() {
    let dir = common::temp_dir("sigterm-prepare");
    // The study's protocol (130 shaking periods) on a small heap: long enough to interrupt.
    let mut s = common::small("prep-term", 300, 1.0);
    s.preparation.shake_periods = 130.0;
    let scenario = dir.join("prep-term.ron");
    std::fs::write(&scenario, s.to_ron()).unwrap();
    let heap = dir.join("old.heap.json");
    std::fs::write(&heap, "the user's earlier heap").unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["prepare", scenario.to_str().unwrap(), "--out"])
        .arg(&heap)
        .args(["--force", "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(3));
    sigterm(&child);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "{err}");
    assert!(
        err.contains("preparation stopped by a signal")
            && err.contains(" in stage `")
            && err.contains(" at t = "),
        "{err}"
    );
    assert!(err.contains("resume with: "), "{err}");
    assert_eq!(
        std::fs::read_to_string(&heap).unwrap(),
        "the user's earlier heap"
    );
    assert!(dir.join("old.checkpoint").is_file(), "{err}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains("partial") || n.contains(".ke."))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
