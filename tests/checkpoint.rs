//! Checkpoints and resume (issue 15): a run stopped by SIGTERM, by kill -9 after a checkpoint,
//! or twice in a row by --max-wall, then resumed, writes the same outputs as the run never
//! stopped: every decoded MCAP message (and the file's bytes), the time series and the
//! analysis files byte for byte, the summary but for its wall times. Checkpointing itself
//! changes nothing. Bad checkpoints are refused with exit code 2 and nothing overwritten.

mod common;
use grainspread::io::checkpoint_file;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The test run: 400 grains driven for 3 periods, a frame every 2 samples, the MCAP log flushed
/// every 3 samples (so that a stop falls inside a chunk), with LAMMPS dumps.
fn scenario_file(dir: &Path, gamma: Option<f64>) -> PathBuf {
    let mut s = common::small("ck", 400, 3.0);
    s.output.flush_every_samples = 3;
    s.output.lammps_dump = true;
    if let Some(g) = gamma {
        s.drive.gamma = Some(g);
    }
    let p = dir.join(if gamma.is_some() {
        "ck-other.ron"
    } else {
        "ck.ron"
    });
    std::fs::write(&p, s.to_ron()).unwrap();
    p
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_grainspread"))
}

fn run_args(scenario: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = vec![
        "run".into(),
        scenario.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--quiet".into(),
    ];
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn run(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    bin().args(run_args(scenario, out, extra)).output().unwrap()
}

fn spawn(scenario: &Path, out: &Path, extra: &[&str]) -> Child {
    bin()
        .args(run_args(scenario, out, extra))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Everything a run leaves that must not depend on whether it was stopped.
#[derive(Debug, PartialEq)]
struct Outputs {
    /// Decoded MCAP: per message (topic, sequence, log time, publish time, data), metadata,
    /// attachments.
    messages: Vec<(String, u32, u64, u64, Vec<u8>)>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    attachments: Vec<(String, Vec<u8>)>,
    mcap_bytes: Vec<u8>,
    timeseries: Vec<u8>,
    summary: serde_json::Value,
    /// Relative path and bytes of every file under the analysis and dump folders.
    files: Vec<(String, Vec<u8>)>,
}

fn files_under(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = rd.map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(root, &p, out);
        } else {
            let rel = p.strip_prefix(root).unwrap().display().to_string();
            out.push((rel, std::fs::read(&p).unwrap()));
        }
    }
}

fn outputs(dir: &Path) -> Outputs {
    use mcap::records::Record;
    let mcap_bytes = std::fs::read(dir.join("ck.mcap")).expect("a finished log");
    let mut topics = BTreeMap::new();
    let (mut messages, mut metadata, mut attachments) = (vec![], vec![], vec![]);
    for rec in mcap::read::ChunkFlattener::new(&mcap_bytes).unwrap() {
        match rec.unwrap() {
            Record::Channel(c) => {
                topics.insert(c.id, c.topic.clone());
            }
            Record::Message { header, data } => messages.push((
                topics[&header.channel_id].clone(),
                header.sequence,
                header.log_time,
                header.publish_time,
                data.to_vec(),
            )),
            Record::Metadata(m) => metadata.push((m.name.clone(), m.metadata.clone())),
            Record::Attachment { header, data, .. } => {
                attachments.push((header.name.clone(), data.to_vec()))
            }
            _ => {}
        }
    }
    let mut summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("ck.summary.json")).unwrap()).unwrap();
    for wall in [
        "settle_wall_s",
        "run_wall_s",
        "wall_s",
        "steps_per_s",
        "us_per_grain_step",
    ] {
        summary.as_object_mut().unwrap().remove(wall);
    }
    // The files by name (the folders differ between the runs compared).
    let names: Vec<String> = summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            f.as_str()
                .unwrap()
                .replace(&dir.display().to_string(), "<out>")
        })
        .collect();
    summary["files"] = serde_json::json!(names);
    let mut files = vec![];
    files_under(dir, &dir.join("ck.analysis"), &mut files);
    files_under(dir, &dir.join("ck.dumps"), &mut files);
    Outputs {
        messages,
        metadata,
        attachments,
        mcap_bytes,
        timeseries: std::fs::read(dir.join("ck.timeseries.csv")).unwrap(),
        summary,
        files,
    }
}

/// The run never stopped (and never checkpointing), once for all tests.
fn reference() -> &'static Outputs {
    static REF: OnceLock<Outputs> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = common::temp_dir("ck-reference");
        let sc = scenario_file(&dir, None);
        let o = run(&sc, &dir, &["--checkpoint-every-minutes", "0"]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(!dir.join("ck.checkpoint").exists());
        outputs(&dir)
    })
}

fn assert_same_as_reference(dir: &Path) {
    let got = outputs(dir);
    let want = reference();
    assert!(!want.messages.is_empty() && !want.files.is_empty());
    assert_eq!(
        got.messages.len(),
        want.messages.len(),
        "MCAP message count"
    );
    for (i, (a, b)) in got.messages.iter().zip(&want.messages).enumerate() {
        assert!(a == b, "MCAP message {i} differs ({} at {} ns)", b.0, b.2);
    }
    assert_eq!(got.metadata, want.metadata);
    assert_eq!(got.attachments, want.attachments);
    assert!(got.mcap_bytes == want.mcap_bytes, "MCAP bytes differ");
    assert!(got.timeseries == want.timeseries, "time series differ");
    assert_eq!(got.summary, want.summary);
    let names = |o: &Outputs| o.files.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(want));
    for (a, b) in got.files.iter().zip(&want.files) {
        assert!(a.1 == b.1, "{} differs", a.0);
    }
    assert!(
        !dir.join("ck.checkpoint").exists(),
        "a finished run removes its checkpoint"
    );
}

/// Waits until the run's drive has logged a few chunks.
fn wait_for_drive(dir: &Path) {
    let partial = dir.join("ck.mcap.partial");
    let t0 = Instant::now();
    while std::fs::metadata(&partial).map(|m| m.len()).unwrap_or(0) < 200_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the drive never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The test run in a fresh folder `name`, sent `signal` (`kill` syntax) once its drive has
/// logged a few chunks; returns the folder, the scenario and what the run printed.
fn signalled_run(name: &str, signal: &str) -> (PathBuf, PathBuf, Output) {
    let dir = common::temp_dir(name);
    let sc = scenario_file(&dir, None);
    let child = spawn(&sc, &dir, &[]);
    wait_for_drive(&dir);
    let ok = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let o = child.wait_with_output().unwrap();
    (dir, sc, o)
}

#[test]
fn sigterm_then_the_same_command_line_equals_the_run_never_stopped() {
    let (dir, sc, o) = signalled_run("ck-sigterm", "-TERM");
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    assert!(text(&o).contains("resume with: "), "{}", text(&o));
    assert!(dir.join("ck.checkpoint").is_file());
    let again = run(&sc, &dir, &[]);
    assert!(again.status.success(), "{}", text(&again));
    assert!(
        text(&again).contains("resuming 'ck' from "),
        "{}",
        text(&again)
    );
    assert_same_as_reference(&dir);
}

#[test]
fn sigusr1_stops_like_sigterm() {
    // Slurm's `--signal=USR1@...` warning before the wall-time limit.
    let (dir, sc, o) = signalled_run("ck-sigusr1", "-USR1");
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    assert!(dir.join("ck.checkpoint").is_file());
    let again = run(&sc, &dir, &[]);
    assert!(again.status.success(), "{}", text(&again));
    assert_same_as_reference(&dir);
}

#[test]
fn ctrl_c_finishes_the_files_leaves_a_checkpoint_and_exits_130() {
    let (dir, sc, o) = signalled_run("ck-sigint", "-INT");
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    assert!(text(&o).contains("INTERRUPTED at t/T = "), "{}", text(&o));
    assert!(dir.join("ck.mcap").is_file() && dir.join("ck.checkpoint").is_file());
    let again = run(&sc, &dir, &[]);
    assert!(again.status.success(), "{}", text(&again));
    assert_same_as_reference(&dir);
}

#[test]
fn kill_9_after_a_checkpoint_then_resume_equals_the_run_never_stopped() {
    let dir = common::temp_dir("ck-kill9");
    let sc = scenario_file(&dir, None);
    let mut child = spawn(&sc, &dir, &["--checkpoint-every-minutes", "0.005"]);
    let ck = dir.join("ck.checkpoint");
    let t0 = Instant::now();
    while !ck.exists() {
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(150));
    child.kill().unwrap(); // SIGKILL: the log is left as .mcap.partial
    child.wait().unwrap();
    assert!(dir.join("ck.mcap.partial").exists() && !dir.join("ck.mcap").exists());
    let again = bin()
        .args(["resume", ck.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert!(again.status.success(), "{}", text(&again));
    assert_same_as_reference(&dir);
}

#[test]
fn stopped_twice_in_a_row_by_max_wall_equals_the_run_never_stopped() {
    let dir = common::temp_dir("ck-twice");
    let sc = scenario_file(&dir, None);
    let mut stops = 0;
    loop {
        let o = run(&sc, &dir, &["--max-wall", "1.5s"]);
        match o.status.code() {
            Some(75) => stops += 1,
            Some(0) => break,
            _ => panic!("{}", text(&o)),
        }
        assert!(stops < 60, "no progress");
    }
    assert!(
        stops >= 2,
        "the run should have been stopped at least twice ({stops})"
    );
    assert_same_as_reference(&dir);
}

#[test]
fn stopped_every_250_steps_by_max_steps_stops_at_those_steps_and_equals_the_run_never_stopped() {
    let dir = common::temp_dir("ck-steps");
    let sc = scenario_file(&dir, None);
    let k = 250u64;
    let mut stops = 0u64;
    loop {
        let o = run(&sc, &dir, &["--max-steps", "250"]);
        match o.status.code() {
            Some(75) => {
                stops += 1;
                let t = text(&o);
                assert!(t.contains(&format!("(step {})", k * stops)), "{t}");
                assert!(t.contains("the step limit (--max-steps 250)"), "{t}");
            }
            Some(0) => break,
            _ => panic!("{}", text(&o)),
        }
        assert!(stops < 100, "no progress");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ck.summary.json")).unwrap())
            .unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    // A stop after every 250 steps but the last chunk's.
    assert_eq!(stops, (steps - 1) / k, "{steps} steps");
    assert!(stops >= 2, "{steps} steps");
    assert_same_as_reference(&dir);
}

#[test]
fn checkpointing_often_changes_no_output() {
    let dir = common::temp_dir("ck-often");
    let sc = scenario_file(&dir, None);
    let o = run(&sc, &dir, &["--checkpoint-every-minutes", "0.002"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("checkpoint at t/T "), "{}", text(&o));
    assert_same_as_reference(&dir);
}

/// A folder with a run of `ck` stopped by --max-steps (its checkpoint and finished outputs; by
/// steps, so that it stops on a machine of any speed).
fn stopped_run(name: &str) -> (PathBuf, PathBuf) {
    let dir = common::temp_dir(name);
    let sc = scenario_file(&dir, None);
    let o = run(&sc, &dir, &["--max-steps", "100"]);
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    (dir, sc)
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = vec![];
    files_under(dir, dir, &mut v);
    v
}

#[test]
fn a_checkpoint_of_another_scenario_is_refused_naming_the_field() {
    let (dir, _) = stopped_run("ck-other-scenario");
    let before = snapshot(&dir);
    let other = scenario_file(&dir, Some(1.58));
    let before_other = std::fs::read(&other).unwrap();
    let o = run(&other, &dir, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("another scenario") && t.contains("`drive.gamma` is 1.1") && t.contains("1.58"),
        "{t}"
    );
    assert_eq!(std::fs::read(&other).unwrap(), before_other);
    let mut after = snapshot(&dir);
    after.retain(|f| f.0 != "ck-other.ron");
    let mut b = before;
    b.retain(|f| f.0 != "ck-other.ron");
    assert!(after == b, "nothing in the folder changed");
}

#[test]
fn bad_checkpoint_files_are_refused_with_exit_code_2() {
    let (dir, _) = stopped_run("ck-bad-files");
    let ck = dir.join("ck.checkpoint");
    let good = std::fs::read(&ck).unwrap();
    let resume = |p: &Path, extra: &[&str]| {
        bin()
            .args(["resume", p.to_str().unwrap(), "--quiet"])
            .args(extra)
            .output()
            .unwrap()
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "not.checkpoint",
            b"a text file\n".to_vec(),
            "is not a grainspread checkpoint",
        ),
        (
            "version.checkpoint",
            {
                let mut b = good.clone();
                b[checkpoint_file::MAGIC.len()..checkpoint_file::MAGIC.len() + 4]
                    .copy_from_slice(&99u32.to_le_bytes());
                b
            },
            "format version 99",
        ),
        (
            "cut.checkpoint",
            good[..good.len() / 2].to_vec(),
            "is truncated",
        ),
        (
            "flipped.checkpoint",
            {
                let mut b = good.clone();
                let n = b.len();
                b[n - 20] ^= 0xff;
                b
            },
            "is corrupted",
        ),
    ];
    for (name, bytes, want) in cases {
        let p = dir.join(name);
        std::fs::write(&p, &bytes).unwrap();
        let o = resume(&p, &[]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", text(&o));
        assert!(
            text(&o).contains(want) && text(&o).contains(name),
            "{name}: {}",
            text(&o)
        );
        assert_eq!(std::fs::read(&p).unwrap(), bytes, "{name} untouched");
    }
    assert_eq!(std::fs::read(&ck).unwrap(), good);
}

#[test]
fn a_checkpoint_of_another_build_needs_allow_other_build() {
    let (dir, _) = stopped_run("ck-other-build");
    let ck = dir.join("ck.checkpoint");
    // The same checkpoint as another build would have written it: only its build id differs.
    let c = checkpoint_file::read(&ck).unwrap();
    let mut header = c.header.clone();
    header.build_id = "0123456789abcdef".into();
    checkpoint_file::rewrite_header(&ck, &header).unwrap();
    let o = bin()
        .args(["resume", ck.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("another build") && text(&o).contains("--allow-other-build"));
    let o = bin()
        .args([
            "resume",
            ck.to_str().unwrap(),
            "--quiet",
            "--allow-other-build",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("not promised"), "{}", text(&o));
}

#[test]
fn resuming_after_an_output_was_changed_is_refused_naming_the_file() {
    let (dir, sc) = stopped_run("ck-changed-output");
    let csv = dir.join("ck.timeseries.csv");
    let original = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, original.replacen("t,", "time,", 1)).unwrap();
    let before = snapshot(&dir);
    let o = run(&sc, &dir, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("ck.timeseries.csv") && text(&o).contains("cannot resume"));
    assert!(snapshot(&dir) == before, "nothing changed");
    // A moved log is refused the same way, naming it.
    std::fs::write(&csv, original).unwrap();
    std::fs::rename(dir.join("ck.mcap"), dir.join("moved.mcap")).unwrap();
    let o = run(&sc, &dir, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("ck.mcap") && text(&o).contains("cannot resume"));
}

#[test]
fn bad_limits_are_refused_before_anything_runs() {
    let dir = common::temp_dir("ck-bad-limits");
    let sc = scenario_file(&dir, None);
    for (args, want) in [
        (
            vec!["--max-wall", "soon"],
            "--max-wall: `soon` is not a duration",
        ),
        (
            vec!["--max-wall", "0s"],
            "--max-wall: `0s` is not a duration",
        ),
        (
            vec!["--max-steps", "0"],
            "--max-steps: value 0 is out of range",
        ),
        (
            vec!["--checkpoint-every-minutes=-1"],
            "--checkpoint-every-minutes: value -1",
        ),
    ] {
        let o = run(&sc, &dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(want), "{args:?}: {}", text(&o));
        assert!(!dir.join("ck.mcap.partial").exists() && !dir.join("ck.mcap").exists());
    }
}

/// The heap file without its wall times (the report's `wall_s`, the stages' `wall_s` and the
/// peak memory).
fn heap_without_wall_times(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let r = v["report"].as_object_mut().unwrap();
    r.remove("wall_s");
    r.remove("peak_memory_mib");
    for st in r["stages"].as_array_mut().unwrap() {
        st.as_object_mut().unwrap().remove("wall_s");
    }
    v
}

#[test]
fn a_preparation_stopped_in_chunks_gives_the_heap_of_one_never_stopped() {
    chunks_give_the_whole_heap("ckprep", None);
}

/// With `preparation.after_pour_dt` the stages after the pour step at it, the pour at the
/// settling step, and a preparation stopped in any stage goes on at that stage's step.
#[test]
fn a_preparation_at_its_after_pour_step_stopped_in_chunks_gives_the_same_heap() {
    let whole = chunks_give_the_whole_heap("ckprep-fast", Some(0.02));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&whole).unwrap()).unwrap();
    let stages = v["report"]["stages"].as_array().unwrap();
    assert_eq!(stages.len(), 5);
    let settle_dt = grainspread::scenario::settling::dt(&common::small("x", 200, 1.0));
    assert!(settle_dt < 0.015, "the pour's step {settle_dt}");
    for st in stages {
        let (t, n) = (st["time"].as_f64().unwrap(), st["steps"].as_f64().unwrap());
        let want = if st["name"] == "pour" {
            settle_dt
        } else {
            0.02
        };
        assert!((t / n - want).abs() < 1e-9, "{st}");
    }
    // Six shake periods of 2 pi / sqrt(4.38) at 0.02.
    let period = 2.0 * std::f64::consts::PI / 4.38f64.sqrt();
    assert_eq!(
        stages[1]["steps"].as_u64().unwrap(),
        (6.0 * period / 0.02).round() as u64
    );
}

/// Prepares `name` (the small scenario, 200 grains, 6 shake periods, `after_pour_dt`) once
/// whole and once stopped every 300 steps; the two heaps and KE logs are the same. Returns the
/// whole heap's path.
fn chunks_give_the_whole_heap(name: &str, after_pour_dt: Option<f64>) -> PathBuf {
    let dir = common::temp_dir(&format!("ck-prepare-{name}"));
    let mut s = common::small_prep(name, 200);
    s.preparation.after_pour_dt = after_pour_dt;
    let sc = common::small_prep_file_of(&dir, &s);
    let prepare = |heap: &Path, extra: &[&str]| common::prepare(&sc, heap, extra);
    let whole = dir.join("whole.heap.json");
    let o = prepare(&whole, &["--checkpoint-every-minutes", "0"]);
    assert!(o.status.success(), "{}", text(&o));
    let chunked = dir.join("chunked.heap.json");
    let mut stops = 0;
    let mut stages = std::collections::BTreeSet::new();
    loop {
        // By steps: chunks that end at the same steps on any machine (stages counted together).
        let o = prepare(&chunked, &["--max-steps", "300"]);
        match o.status.code() {
            Some(75) => {
                stops += 1;
                let c = checkpoint_file::read(&dir.join("chunked.checkpoint")).unwrap();
                stages.insert(c.header.stage.clone().unwrap());
            }
            Some(0) => break,
            _ => panic!("{}", text(&o)),
        }
        assert!(stops < 100, "no progress");
    }
    assert!(stops >= 2, "stopped {stops} times");
    assert!(!dir.join("chunked.checkpoint").exists());
    assert_eq!(
        heap_without_wall_times(&chunked),
        heap_without_wall_times(&whole),
        "stopped in stages {stages:?}"
    );
    let ke = |p: &str| std::fs::read(dir.join(p)).unwrap();
    assert!(
        ke("chunked.ke.csv") == ke("whole.ke.csv"),
        "the KE logs differ"
    );
    // Each stage's wall time counts all its chunks: together they are nearly the whole
    // preparation's (less the measures after the last stage), not only the chunks that ended a
    // stage (which they were before: the study's shake, 4 sessions long, said 1,953 s).
    for heap in [&chunked, &whole] {
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(heap).unwrap()).unwrap();
        let sum: f64 = v["report"]["stages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["wall_s"].as_f64().unwrap())
            .sum();
        let total = v["report"]["wall_s"].as_f64().unwrap();
        eprintln!("{}: stages {sum:.3} s of {total:.3} s", heap.display());
        assert!(
            sum <= total * 1.001 && sum >= 0.8 * total,
            "{}: the stages' wall times add up to {sum} s of the preparation's {total} s \
             (stopped {stops} times, in stages {stages:?})",
            heap.display()
        );
    }
    whole
}
