//! Run relays (`grainspread relay pack | unpack` of a run, docs/long-runs.md "Relays"): a driven
//! run stopped mid-way, packed, unpacked into another folder (the first machine lost) and run to
//! its end there has the whole time series and analysis of the run, equal to the run never
//! stopped up to the stop and close after it; its new MCAP log says where it begins; the relay's
//! state comes back bit for bit and its next step stays close to the checkpoint's; a relay is
//! not unpacked over a run's outputs.

mod common;
use grainspread::io::checkpoint_file;
use grainspread::scenario::{DriveMethod, Scenario};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_grainspread"))
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr)
}

/// 300 grains for 3 periods (about 1,800 steps), a frame every 2 samples, the log flushed every
/// 3 samples (so that a stop falls inside a chunk: messages pending).
fn scenario_file(dir: &Path, name: &str, method: DriveMethod) -> (PathBuf, Scenario) {
    let mut s = common::small(name, 300, 3.0);
    s.output.flush_every_samples = 3;
    s.drive.method = method;
    let p = dir.join(format!("{name}.ron"));
    std::fs::write(&p, s.to_ron()).unwrap();
    (p, s)
}

fn run(sc: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("run")
        .arg(sc)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

fn relay(action: &str, from: &Path, to: &Path, extra: &[&str]) -> Output {
    bin()
        .args(["relay", action])
        .args([from, to])
        .args(extra)
        .output()
        .unwrap()
}

fn csv_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn a_run_carried_to_another_folder_by_a_relay_ends_close_to_the_run_never_stopped() {
    let dir = common::temp_dir("run-relay");
    let (sc, s) = scenario_file(&dir, "rr", DriveMethod::BodyForce);
    let (whole, first, second) = (dir.join("whole"), dir.join("first"), dir.join("second"));
    let o = run(&sc, &whole, &[]);
    assert!(o.status.success(), "{}", text(&o));
    // Stopped at step 800 (t/T = 1.34), then the first machine is lost but for the relay.
    let o = run(&sc, &first, &["--max-steps", "800"]);
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    let ck = first.join("rr.checkpoint");
    let packed_relay = dir.join("rr.run-relay");
    let o = relay("pack", &ck, &packed_relay, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let (ck_bytes, relay_bytes) = (
        std::fs::metadata(&ck).unwrap().len(),
        std::fs::metadata(&packed_relay).unwrap().len(),
    );
    eprintln!("checkpoint {ck_bytes} B, run relay {relay_bytes} B");
    assert!(
        relay_bytes * 3 < ck_bytes,
        "{relay_bytes} B against {ck_bytes} B"
    );
    let t_stop = checkpoint_file::read(&ck).unwrap().header.t;

    let ck2 = second.join("rr.checkpoint");
    let o = relay("unpack", &packed_relay, &ck2, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("resume with"), "{}", text(&o));
    let u = checkpoint_file::read(&ck2).unwrap();
    assert_eq!((u.header.kind.as_str(), u.header.t), ("run", t_stop));
    assert!(u.header.contacts_rebuilt);
    // The time series carried so far.
    assert!(second.join("rr.timeseries.csv").is_file());
    // A second unpack would replace the run's outputs: refused, nothing touched.
    let before = std::fs::read(&ck2).unwrap();
    let o = relay("unpack", &packed_relay, &ck2, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    assert_eq!(std::fs::read(&ck2).unwrap(), before);

    // The same command line goes on from it in the new folder and finishes.
    let o = run(&sc, &second, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!ck2.exists());

    // The time series: whole, equal to the run never stopped up to the stop, then close.
    let (a, b) = (
        csv_rows(&whole.join("rr.timeseries.csv")),
        csv_rows(&second.join("rr.timeseries.csv")),
    );
    assert_eq!(a.len(), b.len());
    let before_stop = a.iter().take_while(|r| r[0] <= t_stop + 1e-9).count();
    assert!(
        before_stop > 10 && before_stop < a.len() - 10,
        "{before_stop}"
    );
    assert!(
        a[..before_stop] == b[..before_stop],
        "rows before the stop differ"
    );
    // After it the two go apart as two trajectories of a chaotic heap do, and a 300-grain heap's
    // H (3.3 d) and W (36 d, in whole bins) jump by a grain: measured, 1.7 periods after the stop,
    // the mean H and W over those samples within 0.9 % and 1.9 % of the run never stopped's, and
    // single samples within 14.6 % (H) and 12.9 % (W). Bounds: means 5 % (below the 300-grain
    // heaps' seed scatter of 4.7-5.1 %, validation/studies/relay_ensemble/relay_ensemble.md), single samples 25 %.
    let after = |rows: &[Vec<f64>], k: usize| {
        rows[before_stop..].iter().map(|r| r[k]).sum::<f64>() / (rows.len() - before_stop) as f64
    };
    let (mut dh, mut dw) = (0.0f64, 0.0f64);
    for (p, q) in a[before_stop..].iter().zip(&b[before_stop..]) {
        assert_eq!(p[0], q[0]);
        dh = dh.max((q[2] - p[2]).abs() / p[2]);
        dw = dw.max((q[3] - p[3]).abs() / p[3]);
    }
    let (mh, mw) = (
        (after(&b, 2) - after(&a, 2)).abs() / after(&a, 2),
        (after(&b, 3) - after(&a, 3)).abs() / after(&a, 3),
    );
    eprintln!(
        "after the relay, against the run never stopped: mean H {:.2} %, mean W {:.2} %; single samples H within {:.1} %, W within {:.1} %",
        100.0 * mh,
        100.0 * mw,
        100.0 * dh,
        100.0 * dw
    );
    assert!(mh < 0.05 && mw < 0.05, "mean H {mh}, mean W {mw}");
    assert!(dh < 0.25 && dw < 0.25, "H {dh}, W {dw}");

    // The summary names the relay; the analysis has every sample's row.
    let (sa, sb) = (
        json(&whole.join("rr.summary.json")),
        json(&second.join("rr.summary.json")),
    );
    assert_eq!(sb["relays"], serde_json::json!([t_stop]));
    assert_eq!(sa["relays"], serde_json::json!([]));
    assert_eq!(
        (sa["samples"].clone(), sa["frames"].clone()),
        (sb["samples"].clone(), sb["frames"].clone())
    );
    let frames = |d: &Path| json(&d.join("rr.analysis/analysis.json"))["frames"].clone();
    assert_eq!(frames(&whole), frames(&second));
    // The analysis's series (a row a frame): as many rows, the same ones up to the stop.
    let lines = |p: PathBuf| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(String::from)
            .collect()
    };
    let (fa, fb) = (
        lines(whole.join("rr.analysis/series.csv")),
        lines(second.join("rr.analysis/series.csv")),
    );
    assert_eq!(fa.len(), fb.len());
    let t_of = |l: &String| l.split(',').next().unwrap().parse::<f64>().unwrap();
    let n = fa.iter().take_while(|l| t_of(l) <= t_stop + 1e-9).count();
    assert!(n > 3 && n < fa.len(), "{n} of {}", fa.len());
    assert!(fa[..n] == fb[..n], "the analysis before the stop differs");

    // The new log: a valid MCAP that says it was begun again; its first message is after the
    // stop's last flush, its last the run's end.
    let bytes = std::fs::read(second.join("rr.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let metadata: Vec<String> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.clone())
        .collect();
    assert!(metadata.iter().any(|m| m == "relay"), "{metadata:?}");
    let times: Vec<u64> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap().log_time)
        .collect();
    let first_t = *times.iter().min().unwrap() as f64 * 1e-9;
    let last_t = *times.iter().max().unwrap() as f64 * 1e-9;
    let period = 2.0 * std::f64::consts::PI / s.drive.gamma.unwrap().sqrt();
    eprintln!("the new log: t = {first_t:.3} to {last_t:.3} (stop at {t_stop:.3})");
    assert!(
        first_t > 0.5 * period && first_t <= t_stop + 1e-6,
        "{first_t}"
    );
    assert!((last_t - 3.0 * period).abs() < 0.02, "{last_t}");
    let whole_log = std::fs::read(whole.join("rr.mcap")).unwrap();
    let whole_summary = mcap::Summary::read(&whole_log).unwrap().unwrap();
    assert!(!whole_summary
        .metadata_indexes
        .iter()
        .any(|m| m.name == "relay"));
}

#[test]
fn an_unpacked_run_relay_holds_the_packed_state_exactly_and_its_next_step_stays_close() {
    let dir = common::temp_dir("run-relay-step");
    // The plate moved as a body (its place and speed at t rebuilt by the unpack).
    let (sc, _) = scenario_file(&dir, "rs", DriveMethod::KinematicPlate);
    let (a, b) = (dir.join("a"), dir.join("b"));
    let o = run(&sc, &a, &["--max-steps", "700"]);
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    let (ck_a, ck_b) = (a.join("rs.checkpoint"), b.join("rs.checkpoint"));
    let (dx, dv, vmax, rms) = common::relay_round_trip_and_step(&dir, &ck_a, &ck_b, 300);
    eprintln!("one step after the unpack: max |dx| = {dx:.2e} d, max |dv| = {dv:.2e} sqrt(g d) (max |v| {vmax:.2e}), rms dv / rms v = {rms:.3}");
    // The step's error is the contacts' (their warm start; a rebuilt contact closing faster than
    // 0.1 sqrt(g d) taken as an impact). Measured at t/T = 1.17: max |dx| 1.4e-3 d, max |dv|
    // 0.22 (max |v| 1.08), rms 5.7 %; the preparation's relay in its shake: 1.1e-3 d, 0.21 of
    // 1.69, 3.1 % (tests/relay.rs; 0.40 and 0.82 there with every rebuilt contact taken as an
    // impact or as lasting). A plate left at x = 0 instead of x(t) would move grains by ~1 d.
    assert!(dx < 2e-3, "max |dx| {dx} d");
    assert!(dv / vmax < 0.3, "max |dv| / max |v| {}", dv / vmax);
    assert!(rms < 0.1, "rms dv / rms v {rms}");
}

#[test]
fn a_run_whose_time_series_was_changed_is_not_packed() {
    let dir = common::temp_dir("run-relay-bad");
    let (sc, _) = scenario_file(&dir, "rb", DriveMethod::BodyForce);
    let out = dir.join("out");
    let o = run(&sc, &out, &["--max-steps", "200"]);
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    let csv = out.join("rb.timeseries.csv");
    let mut t = std::fs::read_to_string(&csv).unwrap();
    t = t.replacen("t,", "x,", 1);
    std::fs::write(&csv, t).unwrap();
    let r = dir.join("rb.run-relay");
    let o = relay("pack", &out.join("rb.checkpoint"), &r, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("rb.timeseries.csv"), "{}", text(&o));
    assert!(!r.exists());
}
