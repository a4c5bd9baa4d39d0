//! Relays (`grainspread relay pack | unpack`, docs/long-runs.md): a preparation stopped in its
//! shake and in its walls' retreat, packed into a relay, its checkpoint deleted (the machine
//! lost), unpacked and resumed, ends with a heap close to the one never stopped; the relay is
//! a small fraction of the checkpoint; what is not a relay, or would overwrite a file, is refused
//! with exit code 2.

mod common;
use grainspread::io::checkpoint_file;
use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_grainspread"))
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr)
}

fn report(path: &Path) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    v["report"].clone()
}

#[test]
fn a_preparation_relayed_twice_ends_close_to_the_one_never_stopped() {
    let dir = common::temp_dir("relay");
    let sc = common::small_prep_file(&dir, "relayprep", 300);
    let prepare = |heap: &Path, extra: &[&str]| common::prepare(&sc, heap, extra);
    let whole = dir.join("whole.heap.json");
    let o = prepare(&whole, &["--checkpoint-every-minutes", "0"]);
    assert!(o.status.success(), "{}", text(&o));

    let relayed = dir.join("relayed.heap.json");
    let ck = dir.join("relayed.checkpoint");
    let relay = dir.join("relayed.relay");
    let mut stages = Vec::new();
    // Stop at step 1,500 (in the shake) and at 3,400 more (the relaxation or the walls'
    // retreat), relay each time.
    for steps in ["1500", "3400"] {
        let o = prepare(&relayed, &["--max-steps", steps]);
        assert_eq!(o.status.code(), Some(75), "{}", text(&o));
        let c = checkpoint_file::read(&ck).unwrap();
        stages.push(c.header.stage.clone().unwrap());
        let o = bin()
            .args(["relay", "pack"])
            .args([&ck, &relay])
            .arg("--force")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let (ck_bytes, relay_bytes) = (
            std::fs::metadata(&ck).unwrap().len(),
            std::fs::metadata(&relay).unwrap().len(),
        );
        assert!(
            relay_bytes * 5 < ck_bytes,
            "relay {relay_bytes} B against the checkpoint's {ck_bytes} B"
        );
        let r = checkpoint_file::read(&relay).unwrap();
        assert_eq!(r.header.kind, "prepare-relay");
        assert_eq!(r.header.stage, c.header.stage);
        // The machine is lost: only the relay is left.
        std::fs::remove_file(&ck).unwrap();
        let o = bin()
            .args(["relay", "unpack"])
            .args([&relay, &ck])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let u = checkpoint_file::read(&ck).unwrap();
        assert_eq!(u.header.kind, "prepare");
        assert_eq!(
            (u.header.stage.clone(), u.header.t),
            (c.header.stage, c.header.t)
        );
        assert_eq!(u.header.out_dir, relayed);
        // A second unpack onto it is refused, the checkpoint untouched.
        let before = std::fs::read(&ck).unwrap();
        let o = bin()
            .args(["relay", "unpack"])
            .args([&relay, &ck])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("--force"), "{}", text(&o));
        assert_eq!(std::fs::read(&ck).unwrap(), before);
    }
    assert_eq!(stages[0], "shake");
    assert!(stages[1] == "relax" || stages[1] == "open", "{stages:?}");
    let o = prepare(&relayed, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!ck.exists());

    // The same heap state went on, without its contacts' history: from there the two differ as
    // any two trajectories of a chaotic system do (an ulp would do the same), so the heaps are
    // compared with the scatter of the protocol itself (validation/studies/relay_ensemble/relay_ensemble.md: seeds 1-6
    // of this scenario, never stopped and relayed at the same steps): W sd 1.1 d (4 %), H sd
    // 0.24 d (5 %) among the never-stopped heaps; relayed, each seed's W within 0-8 % and H within
    // 1.5-5 % of its never-stopped one. The core packing fraction of a 300-grain heap scatters by
    // 0.07 among seeds and is only printed. Bounds: about 3 sd.
    let (a, b) = (report(&whole), report(&relayed));
    let rel = |k: &str| {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        (y - x).abs() / x.abs()
    };
    let (dw, dh, dphi) = (rel("width"), rel("height"), rel("packing_fraction"));
    eprintln!(
        "relayed against never stopped: W {:.2} / {:.2} d ({:.1} %), H {:.2} / {:.2} d ({:.1} %), phi {:.3} / {:.3} ({:.1} %)",
        b["width"].as_f64().unwrap(),
        a["width"].as_f64().unwrap(),
        100.0 * dw,
        b["height"].as_f64().unwrap(),
        a["height"].as_f64().unwrap(),
        100.0 * dh,
        b["packing_fraction"].as_f64().unwrap(),
        a["packing_fraction"].as_f64().unwrap(),
        100.0 * dphi
    );
    assert!(dw < 0.13 && dh < 0.13, "{a}\n{b}");
}

#[test]
fn what_is_not_a_relay_is_refused_with_exit_code_2() {
    let dir = common::temp_dir("relay-bad");
    let junk = dir.join("junk.relay");
    std::fs::write(&junk, b"not a relay").unwrap();
    let o = bin()
        .args(["relay", "unpack"])
        .args([&junk, &dir.join("x.checkpoint")])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("junk.relay"), "{}", text(&o));
    assert!(!dir.join("x.checkpoint").exists());
    let o = bin()
        .args(["relay", "pack"])
        .args([&junk, &dir.join("y.relay")])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!dir.join("y.relay").exists());
}

/// Stops the 300-grain preparation at step `stop` (stage `stage`), relays it, and checks the
/// round trip and the next step; returns max |dx|, max |dv| and rms dv / rms v of that step.
fn relay_step_at(stop: &str, stage: &str) -> (f32, f32, f64) {
    let dir = common::temp_dir(&format!("relay-step-{stop}"));
    let sc = common::small_prep_file(&dir, "relaystep", 300);
    let a = dir.join("a.heap.json");
    let o = common::prepare(&sc, &a, &["--max-steps", stop]);
    assert_eq!(o.status.code(), Some(75), "{}", text(&o));
    let (ck_a, ck_b) = (dir.join("a.checkpoint"), dir.join("b.checkpoint"));
    let h = checkpoint_file::read(&ck_a).unwrap().header;
    assert_eq!(h.stage.as_deref(), Some(stage));
    let (dx, dv, vmax, rms) = common::relay_round_trip_and_step(&dir, &ck_a, &ck_b, 300);
    eprintln!("{stage}: one step after the unpack: max |dx| = {dx:.2e} d, max |dv| = {dv:.2e} sqrt(g d) (max |v| {vmax:.2e}), rms dv / rms v = {rms:.3}");
    (dx, dv / vmax, rms)
}

#[test]
fn an_unpacked_relay_holds_the_packed_state_exactly_and_its_next_step_stays_close() {
    // Into the shake (the pour ends at step 1,460): the hardest moment to lose the contacts.
    // Measured: max |dx| 1.1e-3 d, max |dv| 0.21 (max |v| 1.69), rms 3.1 % (with every rebuilt
    // contact taken as an impact, max |dv| 0.40; with every one taken as lasting, 0.82).
    let (dx, dv, rms) = relay_step_at("1600", "shake");
    assert!(dx < 2e-3, "max |dx| {dx} d");
    assert!(dv < 0.2, "max |dv| / max |v| {dv}");
    assert!(rms < 0.1, "rms dv / rms v {rms}");
    // The final relaxation, walls removed (the y walls stay): a heap nearly at rest.
    // Measured: max |dx| 7.8e-5 d, max |dv| 0.024 (max |v| 0.53), rms 7.9 %.
    let (dx, _, rms) = relay_step_at("5600", "final");
    assert!(dx < 2e-3, "max |dx| {dx} d");
    assert!(rms < 0.2, "rms dv / rms v {rms}");
}
