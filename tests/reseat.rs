//! `prepare --reseat-from HEAP`: a prepared heap's grains put onto another plate and relaxed
//! there. On a small prepared heap (`common::small`, 6 shake periods, 400 grains on the lambda 1
//! plate): the new heap is on the scenario's plate, carries the first four stages of the old
//! one, no grain overlaps the new plate, its shape stays near the old one's, a reseat stopped
//! in a chunk goes on as one, and so does one carried as a relay to a machine without its
//! checkpoint; bad input exits 2
//! naming the file and what differs, and nothing there is overwritten.

mod common;
use grainspread::geometry::plate::bumps;

/// How far a reseat relayed in its relaxation may end from the one never stopped in H
/// (relative; measured 0.03 %, see the test).
const RELAYED_H_BOUND: f64 = 0.005;
use grainspread::geometry::plate_floor::PlateFloor;
use grainspread::io::heap_file::HeapFile;
use grainspread::scenario::{Plate, Scenario};

/// The small scenario (400 grains) on `plate`, written to `dir/<name>.ron`.
fn on_plate(dir: &std::path::Path, name: &str, plate: Plate) -> (std::path::PathBuf, Scenario) {
    on_plate_with(dir, name, plate, 400)
}

fn on_plate_with(
    dir: &std::path::Path,
    name: &str,
    plate: Plate,
    grains: u64,
) -> (std::path::PathBuf, Scenario) {
    let mut s = common::small_prep(name, grains);
    s.plate = plate;
    (common::small_prep_file_of(dir, &s), s)
}

#[test]
fn a_heap_reseated_onto_another_plate_rests_on_it_and_keeps_its_shape() {
    let dir = common::temp_dir("reseat");
    let (sc1, _) = on_plate(&dir, "one", Plate::Bumpy { lambda: 1.0 });
    let old_path = dir.join("one.heap.json");
    let o = common::prepare(&sc1, &old_path, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let old = HeapFile::read(&old_path).unwrap();

    let (sc2, s2) = on_plate(&dir, "half", Plate::Bumpy { lambda: 0.5 });
    let new_path = dir.join("half.heap.json");
    let from = old_path.to_str().unwrap();
    let o = common::prepare(&sc2, &new_path, &["--reseat-from", from]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("bottom layer covers"), "{out}");
    let new = HeapFile::read(&new_path).unwrap();
    println!("{out}");

    // On the scenario's plate, named for what it is, with the old heap's first four stages.
    assert_eq!(new.plate, Plate::Bumpy { lambda: 0.5 });
    assert_eq!(new.grains.len(), old.grains.len());
    assert!(
        new.protocol.starts_with("reseated onto this plate from"),
        "{}",
        new.protocol
    );
    let (ro, rn) = (&old.report, &new.report);
    for k in 0..4 {
        assert_eq!(ro["stages"][k], rn["stages"][k], "stage {k} carried");
    }
    assert_eq!(rn["stages"][4]["name"], "final");
    assert_eq!(rn["stages"][4]["converged"], true, "{}", rn["stages"][4]);
    let shift = rn["reseated"]["shift"].as_f64().unwrap();
    assert!(shift.abs() < 1.0, "shift {shift}");
    assert_eq!(rn["reseated"]["from"], from);

    // No grain overlaps the new plate by more than a settled contact does.
    let floor = PlateFloor::of(&s2, &bumps(&s2));
    let deepest = new
        .spheres()
        .iter()
        .map(|g| floor.gap(g))
        .fold(f64::INFINITY, f64::min);
    assert!(deepest > -0.01, "a grain overlaps the plate by {deepest} d");
    // The shape: a relaxation on another plate, not a new heap (measured: W and H within a
    // few per cent on the quick scenario's 1000 grains; the bound here is loose for 400).
    let f = |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap();
    for k in ["width", "height"] {
        let rel = f(rn, k) / f(ro, k) - 1.0;
        assert!(rel.abs() < 0.2, "{k}: {} against {}", f(rn, k), f(ro, k));
    }
    let cov = f(rn, "bottom_layer_coverage");
    assert!(cov > 0.3 && cov < 0.91, "coverage {cov}");

    // Stopped in its relaxation, it goes on from its checkpoint as a reseat, to the same heap.
    // The reseat of `heap` stopped at step 300 (exit 75).
    let stopped = |heap: &std::path::Path| {
        let o = common::prepare(&sc2, heap, &["--reseat-from", from, "--max-steps", "300"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(75), "{err}");
    };
    let chunked = dir.join("chunked.heap.json");
    stopped(&chunked);
    let o = common::prepare(&sc2, &chunked, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let goes_on = HeapFile::read(&chunked).unwrap();
    assert_eq!(goes_on.protocol, new.protocol);
    assert_eq!(goes_on.report["reseated"], rn["reseated"]);
    assert_eq!(
        goes_on.report["stages"][4]["steps"],
        rn["stages"][4]["steps"]
    );

    // Stopped, carried as a relay and its checkpoint gone (the machine lost): it goes on from
    // the relay as the same reseat, its grains the old heap's radii one by one.
    let relayed = dir.join("relayed.heap.json");
    let (ck, relay) = (dir.join("relayed.checkpoint"), dir.join("relayed.relay"));
    stopped(&relayed);
    let gs = |args: &[&std::path::Path]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
            .arg("relay")
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    gs(&[std::path::Path::new("pack"), &ck, &relay]);
    std::fs::remove_file(&ck).unwrap();
    gs(&[std::path::Path::new("unpack"), &relay, &ck]);
    let o = common::prepare(&sc2, &relayed, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let went_on = HeapFile::read(&relayed).unwrap();
    assert_eq!(went_on.protocol, new.protocol);
    assert_eq!(went_on.report["reseated"], rn["reseated"]);
    let radii = |h: &HeapFile| h.spheres().iter().map(|g| g.radius).collect::<Vec<_>>();
    assert_eq!(radii(&went_on), radii(&old));
    // Not the reseat never stopped bit for bit (the contacts are found again). Measured (400
    // grains, relayed at step 300 of the relaxation): W the same, H 0.03 % apart. Bounds: W one
    // profile cell (2 r_max = 1.2 d, the step W moves by), H RELAYED_H_BOUND.
    let (w, w0) = (f(&went_on.report, "width"), f(rn, "width"));
    let (h, h0) = (f(&went_on.report, "height"), f(rn, "height"));
    println!("relayed reseat: W {w} against {w0}, H {h} against {h0}");
    assert!((w - w0).abs() <= 1.2 + 1e-9, "W {w} against {w0}");
    assert!((h / h0 - 1.0).abs() < RELAYED_H_BOUND, "H {h} against {h0}");

    // The output is there: kept unless --force.
    let o = common::prepare(&sc2, &new_path, &["--reseat-from", from]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(HeapFile::read(&new_path).unwrap().grains, new.grains);

    // A heap of another grain count: exit 2 naming the file and the count.
    let (sc3, _) = on_plate_with(&dir, "other", Plate::Bumpy { lambda: 0.5 }, 399);
    let o = common::prepare(&sc3, &dir.join("other.heap.json"), &["--reseat-from", from]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(from) && err.contains("the heap has 400 grains, the run asks for 399"),
        "{err}"
    );
    assert!(!dir.join("other.heap.json").exists());
    // A file that is not there: exit 2 naming it.
    let o = common::prepare(
        &sc2,
        &dir.join("x.heap.json"),
        &["--reseat-from", "/nonexistent/h.heap.json"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("/nonexistent/h.heap.json"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
