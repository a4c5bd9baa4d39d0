//! The study's preparation protocol on a reduced heap (the quick scenario with 1000 grains and its
//! REDUCED preset: 10 shaking periods, fast walls, loose relaxation), heap files, the cache, and
//! the refusal of heaps that do not match a run.

mod common;
use grainspread::io::heap_file::{self, HeapError, HeapFile};
use grainspread::pipeline::prepare::PrepOptions;
use grainspread::pipeline::run::{run_with, standard_outputs, RunOptions};
use grainspread::pipeline::start;
use grainspread::scenario::{Plate, Preparation, Scenario, Start};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn reduced(name: &str) -> Scenario {
    let count = "heap: Count(1000)";
    let nm = format!("name: \"{name}\"");
    common::scenario(&[("name: \"quick\"", &nm), ("heap: Count(3000)", count)])
}

fn opts() -> PrepOptions {
    PrepOptions {
        progress: false,
        interrupt: Arc::new(AtomicBool::new(false)),
        checkpoints: None,
    }
}

#[test]
fn the_protocol_makes_a_heap_with_two_slip_faces_and_a_flat_top_that_runs_reuse() {
    let mut s = reduced("prep");
    s.start = Start::Prepared;
    let dir = common::temp_dir("prepare");
    let cache = heap_file::cache_path(&s, &dir);
    let (heap, log, files) = start::prepare_to_file(&s, &cache, &opts()).expect("prepares");
    let r = &heap.report;
    eprintln!("{}", serde_json::to_string_pretty(r).unwrap());

    // Named as what it is: the quick scenario's preset is not the study's protocol.
    assert!(heap
        .protocol
        .starts_with("modified (NOT the study's full protocol)"));
    assert!(heap
        .protocol
        .contains("shake_periods 10 (study default 130)"));
    // Every stage ran, in order; the relaxations met the criterion; the walls came free.
    let stages: Vec<&str> = r["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|st| st["name"].as_str().unwrap())
        .collect();
    assert_eq!(stages, ["pour", "shake", "relax", "open", "final"]);
    for st in r["stages"].as_array().unwrap() {
        assert_eq!(st["converged"], true, "{st}");
    }
    let shake = &r["stages"][1];
    let period = 2.0 * std::f64::consts::PI / (4.38f64).sqrt();
    assert!((shake["time"].as_f64().unwrap() - 10.0 * period).abs() < 0.011);
    let final_ke = r["stages"][4]["ke_end"].as_f64().unwrap();
    assert!(final_ke < s.preparation.ke_threshold, "KE/grain {final_ke}");

    // The heap: every grain, inside the box and above the plate, no deep overlaps.
    assert_eq!(heap.grains.len(), 1000);
    let half = s.domain.lx as f32 / 2.0;
    for g in &heap.grains {
        assert!(g[0].abs() < half && g[1] > 0.0 && g[1] < s.domain.ly as f32 && g[2] > 0.0);
    }
    let mut worst = 0.0f32;
    for i in 0..heap.grains.len() {
        for j in i + 1..heap.grains.len() {
            let (a, b) = (heap.grains[i], heap.grains[j]);
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            worst = worst.max((a[3] + b[3] - d) / (a[3] + b[3]));
        }
    }
    assert!(worst < 0.02, "deepest overlap {worst} of the radii sum");
    // Shape: two slip faces (angles of a granular slope), a flat top, the study's aspect.
    let w = r["width"].as_f64().unwrap();
    let h = r["height"].as_f64().unwrap();
    let top = r["top_width"].as_f64().unwrap();
    let (sl, sr) = (
        r["slope_left_deg"].as_f64().unwrap(),
        r["slope_right_deg"].as_f64().unwrap(),
    );
    let scale = ((1000.0 / 10.0) / (47000.0 / 10.0) as f64).sqrt();
    assert!((w - 220.0 * scale).abs() < 0.25 * 220.0 * scale, "W {w}");
    assert!(h > 0.1 * w && h < 0.25 * w, "H {h} W {w}");
    assert!(top > 0.1 * w && top < 0.6 * w, "flat top {top} of W {w}");
    for a in [sl, sr] {
        assert!(a > 15.0 && a < 40.0, "slope {a} deg");
    }
    let phi = r["packing_fraction"].as_f64().unwrap_or(f64::NAN);
    assert!(phi > 0.5 && phi < 0.68, "packing fraction {phi}");

    // The KE log: CSV through every stage, and its plot.
    let csv = std::fs::read_to_string(
        cache.with_file_name(
            cache
                .file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .replace(".heap.json", ".ke.csv"),
        ),
    )
    .unwrap();
    assert_eq!(csv.lines().next().unwrap(), "t,stage,ke_per_grain,wall_x");
    assert_eq!(csv.lines().count(), log.len() + 1);
    for st in stages {
        assert!(
            csv.contains(&format!(",{st},")),
            "{st} missing in the KE log"
        );
    }
    assert_eq!(files.len(), 4);
    for f in &files {
        assert!(
            std::fs::metadata(f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }

    // The file round-trips exactly.
    let back = HeapFile::read(&cache).unwrap();
    assert!(
        back.grains == heap.grains,
        "grains differ after the round trip"
    );
    assert!(
        back.bumps == heap.bumps,
        "bumps differ after the round trip"
    );
    assert_eq!(back.report, heap.report);
    assert!(back == heap, "a heap field differs after the round trip");

    // A run with `start: Prepared` finds it in the cache and starts from it exactly.
    let (sim, info) = start::simulation(&s, &dir, &opts()).unwrap();
    assert!(!info.prepared_now);
    assert_eq!(info.heap.as_deref(), Some(cache.as_path()));
    let f = sim.frame();
    for (i, g) in heap.grains.iter().enumerate() {
        assert_eq!(f.positions[i], [g[0], g[1], g[2]]);
        assert_eq!(f.velocities[i], [g[4], g[5], g[6]]);
        assert_eq!(f.spins[i], [g[7], g[8], g[9]]);
    }
    // ... and so does another run at another Gamma (same heap, same cache entry).
    let mut other = s.clone();
    other.name = "prep-gamma2".into();
    other.drive.gamma = Some(2.47);
    other.duration_periods = 0.25;
    assert_eq!(heap_file::cache_path(&other, &dir), cache);
    let (mut sim, info) = start::simulation(&other, &dir, &opts()).unwrap();
    assert!(!info.prepared_now);
    let ro = RunOptions::in_dir(&dir);
    let summary = run_with(
        &mut sim,
        &other.to_ron(),
        standard_outputs(&other, &dir),
        &ro,
    )
    .unwrap();
    assert!(summary.settle.is_none());
    assert!(
        (summary.start.width - w).abs() < 1e-9,
        "the run starts from the heap's W"
    );

    // A heap file named by a run that does not match it: exit code 2, a clear message.
    let mut wrong = other.clone();
    wrong.plate = Plate::Bumpy { lambda: 0.5 };
    wrong.start = Start::HeapFile(cache.display().to_string());
    // the earlier run's outputs are there (issue 8: kept unless --force)
    let o = common::run_cli_forced(&wrong, &dir, "wrong.ron");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the heap does not match this run: the heap settled on plate Bumpy { lambda: 1.0 }, the run's plate is Bumpy { lambda: 0.5 }"),
        "{err}"
    );
}

fn tiny_heap(s: &Scenario) -> HeapFile {
    HeapFile {
        format: heap_file::FORMAT.into(),
        version: heap_file::VERSION,
        name: s.name.clone(),
        preparation_hash: heap_file::preparation_hash(s),
        protocol: s.preparation.protocol_label(),
        scenario_ron: s.to_ron(),
        domain: s.domain.clone(),
        plate: s.plate.clone(),
        bumps: vec![[0.0, 0.5, 0.0, 0.5]],
        grains: vec![[0.1, 1.0, 1.2, 0.45, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; 3],
        report: serde_json::Value::Null,
    }
}

#[test]
fn heaps_that_do_not_match_the_run_are_refused_and_the_hash_follows_the_preparation() {
    let s = common::small("m", 3, 1.0);
    let h = tiny_heap(&s);
    assert!(h.check_matches(&s, "h.json").is_ok());
    let mut cases: Vec<(Scenario, &str)> = Vec::new();
    let mut a = s.clone();
    a.domain.ly = 5.0;
    cases.push((a, "the heap is box.ly = 4 deep, the run has box.ly = 5"));
    let mut b = s.clone();
    b.plate = Plate::Smooth;
    cases.push((b, "the run's plate is Smooth"));
    let c = common::small("m", 4, 1.0);
    cases.push((c, "the heap has 3 grains, the run asks for 4 (grains.heap)"));
    let mut d = s.clone();
    d.domain.lx = 120.0;
    cases.push((
        d,
        "the heap's plate is box.lx = 100 long, the run has box.lx = 120",
    ));
    for (run, want) in cases {
        let e = h.check_matches(&run, "h.json").unwrap_err();
        assert!(matches!(e, HeapError::Mismatch { .. }));
        assert!(e.to_string().contains(want), "{e}");
        assert!(e
            .to_string()
            .starts_with("h.json: the heap does not match this run"));
    }
    // Bad heap text names the line, or the field.
    let e = HeapFile::parse("{\n\"format\": 3", "x.json").unwrap_err();
    assert!(e.to_string().starts_with("x.json:2:"), "{e}");
    let mut bad = h.clone();
    bad.grains[1][3] = -1.0;
    let e = HeapFile::parse(&bad.to_json(), "x.json").unwrap_err();
    assert!(e.to_string().contains("field `grains[1]`"), "{e}");

    // The cache key: the preparation's inputs, not the run's drive or name.
    let base = heap_file::preparation_hash(&s);
    let mut g = s.clone();
    g.drive.gamma = Some(6.32);
    g.name = "other".into();
    g.duration_periods = 50.0;
    assert_eq!(heap_file::preparation_hash(&g), base);
    let mut p = s.clone();
    p.preparation.shake_periods = 20.0;
    let mut q = s.clone();
    q.plate = Plate::Bumpy { lambda: 0.5 };
    let mut r = s.clone();
    r.seed = 9;
    let mut t = s.clone();
    t.solver.impact_speed = 0.05;
    let mut u = s.clone();
    u.preparation.after_pour_dt = Some(0.02);
    for other in [p, q, r, t, u] {
        assert_ne!(heap_file::preparation_hash(&other), base);
    }
    // Unset, the step after the pour stays out of the key (every earlier key stands).
    let key = heap_file::preparation_key(&s);
    assert!(key["preparation"].get("after_pour_dt").is_none(), "{key}");
    // A solver field at its default stays out of the key (so a field added with a default leaves
    // every key alone): the default solver's key holds just the fields every key always held.
    let key = heap_file::preparation_key(&s);
    let mut fields: Vec<&str> = key["solver"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    fields.sort();
    let mut always = heap_file::ALWAYS_KEYED.to_vec();
    always.sort();
    assert_eq!(fields, always);
    // The study's values are the defaults, and say so.
    assert_eq!(Preparation::default().protocol_label(), "study");
    assert_eq!(Preparation::default().gap(47_000, 10.0), 150.0);
    assert_eq!(Preparation::default().shake_periods, 130.0);
    assert_eq!(Preparation::default().shake_gamma, 4.38);
}

#[test]
fn bad_preparation_values_name_the_field_and_line() {
    let text = common::quick_with(&[("shake_periods: 10.0", "shake_periods: -1.0")]);
    let e = grainspread::scenario::parse_str(&text, "bad.ron").unwrap_err();
    assert_eq!(e.field, "preparation.shake_periods", "{e}");
    let line = text
        .lines()
        .position(|l| l.contains("shake_periods: -1.0"))
        .unwrap()
        + 1;
    assert_eq!(e.line, line, "{e}");
    assert!(e.message.contains("value -1 is out of range"), "{e}");
    let text = common::quick_with(&[("wall_speed: 0.5", "wall_speed: 0.0")]);
    let e = grainspread::scenario::parse_str(&text, "bad.ron").unwrap_err();
    assert_eq!(e.field, "preparation.wall_speed", "{e}");
    assert!(e.message.contains("allowed: (0, 10]"), "{e}");
    // The stages after the pour: above the shake's limit (v_shake = 2 sqrt(4.38) sqrt(g d)).
    let text = common::quick_with(&[(
        "shake_periods: 10.0",
        "shake_periods: 10.0, after_pour_dt: Some(0.04)",
    )]);
    let e = grainspread::scenario::parse_str(&text, "bad.ron").unwrap_err();
    assert_eq!(e.field, "preparation.after_pour_dt", "{e}");
    assert_eq!(e.line, line, "{e}");
    assert!(
        e.message.contains("value 0.04 is beyond the stable step")
            && e.message.contains("allowed: (0, 0.0248]")
            && e.message
                .contains("v_shake = 2 sqrt(shake_gamma shake_amplitude) = 4.186"),
        "{e}"
    );
    let text = common::quick_with(&[("start: Generated", "start: Heap(\"x\")")]);
    let e = grainspread::scenario::parse_str(&text, "bad.ron").unwrap_err();
    assert_eq!(e.field, "start", "{e}");
}
