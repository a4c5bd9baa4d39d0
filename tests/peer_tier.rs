//! The peer tier (issue 16, items 1 and 2): the peer's grain-centre rule for H and W reproduces
//! the peer's own numbers from the peer's own files, and `validate --tier peer` compares period
//! means of our run with the peer's file.

mod common;
use grainspread::analysis::centre_rule;
use grainspread::io::lammps_data;
use grainspread::validation::peer::{self, HwSeries};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;

const QUARTER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/validation/peer/quarter");

/// The peer's profiles (t -> bins), from the gzipped `gamma1.10-profiles.csv`.
fn peer_profiles() -> BTreeMap<String, Vec<(f64, f64)>> {
    let f = std::fs::File::open(format!("{QUARTER}/gamma1.10-profiles.csv.gz")).unwrap();
    let mut text = String::new();
    flate2::read::GzDecoder::new(f)
        .read_to_string(&mut text)
        .unwrap();
    let mut m: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        m.entry(c[0].to_string())
            .or_default()
            .push((c[1].parse().unwrap(), c[2].parse().unwrap()));
    }
    m
}

#[test]
fn the_centre_rule_gives_every_row_of_the_peers_hw_file_from_its_profiles() {
    let profiles = peer_profiles();
    let text = std::fs::read_to_string(format!("{QUARTER}/gamma1.10-HW.csv")).unwrap();
    let mut rows = 0;
    let mut worst: f64 = 0.0;
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        let (h, w): (f64, f64) = (c[2].parse().unwrap(), c[3].parse().unwrap());
        let bins = &profiles[c[0]];
        let (hh, ww) = centre_rule::height_width(bins).unwrap();
        // Both files print 4 decimals.
        assert!(
            (hh - h).abs() < 2e-4 && (ww - w).abs() < 2e-4,
            "t = {}: H {hh} W {ww}, the peer's H {h} W {w}",
            c[0]
        );
        worst = worst.max((hh - h).abs()).max((ww - w).abs());
        rows += 1;
    }
    assert_eq!(rows, 240);
    eprintln!("240 rows, largest difference {worst:.1e} d");
}

#[test]
fn the_centre_profile_of_the_peers_settled_heap_is_its_t0_profile() {
    let data = lammps_data::read(Path::new(&format!("{QUARTER}/settled-quarter.data.gz"))).unwrap();
    let positions: Vec<[f32; 3]> = data
        .atoms
        .iter()
        .filter(|a| a.kind == 1)
        .map(|a| {
            [
                a.position[0] as f32,
                a.position[1] as f32,
                a.position[2] as f32,
            ]
        })
        .collect();
    assert_eq!(positions.len(), 11_958);
    let ours = centre_rule::profile(&positions, 0.0, 1.2);
    let theirs = &peer_profiles()["0.000"];
    assert_eq!(ours.len(), theirs.len());
    // z to the printed digits; x to 1e-3 d: the peer's bins are its largest diameter wide
    // (1.199995 d), ours 2 r_max = 1.2 d, 94 bins drift apart by 5e-4 d.
    for (a, b) in ours.iter().zip(theirs) {
        assert!(
            (a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-4,
            "{a:?} against the peer's {b:?}"
        );
    }
    let (h, w) = centre_rule::height_width(&ours).unwrap();
    assert!(
        (h - 14.0974).abs() < 2e-4 && (w - 111.5994).abs() < 1e-3,
        "{h} {w}"
    );
}

#[test]
fn the_small_heap_is_the_quick_tiers_heap_on_its_plate() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/validation");
    let (s, _) =
        grainspread::scenario::load_file(Path::new(&format!("{root}/peer/small_gamma_1.10.ron")))
            .unwrap();
    let (q, _) =
        grainspread::scenario::load_file(Path::new(&format!("{root}/quick/gamma_1.10.ron")))
            .unwrap();
    let data = lammps_data::read(Path::new(&format!(
        "{root}/peer/small/settled-small.data.gz"
    )))
    .unwrap();
    let count = |k: u32| data.atoms.iter().filter(|a| a.kind == k).count();
    assert_eq!((count(1), count(2)), (1500, 1335));
    // Everything but the start and the name is the quick tier's scenario.
    let mut s2 = s.clone();
    s2.start = q.start.clone();
    s2.name = q.name.clone();
    assert_eq!(s2, q);
    assert_eq!((s.domain.lx, s.domain.ly), (300.0, 5.0));
}

#[test]
fn the_peers_period_means_give_its_w_gain_of_43_1_d() {
    let s = HwSeries::read(Path::new(&format!("{QUARTER}/gamma1.10-HW.csv")), "H", "W").unwrap();
    let w = s.period_means(&s.width, peer::PERIODS);
    assert!(w.iter().all(|m| m.is_some()));
    let g = peer::gain(&w).unwrap();
    assert!((g - 43.0998).abs() < 1e-3, "{g}");
    // Against itself 0, against a copy 2 % wider 2 % (on average and at most).
    let c = peer::compare(w.clone(), w.clone());
    assert_eq!((c.mean_abs, c.max_abs), (0.0, 0.0));
    let wider: Vec<Option<f64>> = w.iter().map(|m| m.map(|m| 1.02 * m)).collect();
    let c = peer::compare(wider, w);
    assert!((c.mean_abs - 0.02).abs() < 1e-12 && (c.max_abs - 0.02).abs() < 1e-12);
}

/// A tier root whose peer scenario is a 164-grain data file (gzipped) driven 3 periods, and
/// whose "peer" file is given.
fn tiny_root(dir: &Path, peer_hw: &str) {
    let q = dir.join("peer/quarter");
    std::fs::create_dir_all(&q).unwrap();
    let gz = q.join("pile.data.gz");
    let mut e = flate2::write::GzEncoder::new(
        std::fs::File::create(&gz).unwrap(),
        flate2::Compression::default(),
    );
    e.write_all(include_str!("data/small_pile.data").as_bytes())
        .unwrap();
    e.finish().unwrap();
    let mut s = common::small("peer_tiny", 100, 3.0);
    s.start = grainspread::scenario::Start::LammpsData(gz.display().to_string());
    std::fs::write(dir.join("peer/quarter_gamma_1.10.ron"), s.to_ron()).unwrap();
    let mut e = flate2::write::GzEncoder::new(
        std::fs::File::create(q.join("gamma1.10-s1-HW.csv.gz")).unwrap(),
        flate2::Compression::default(),
    );
    e.write_all(peer_hw.as_bytes()).unwrap();
    e.finish().unwrap();
}

fn validate(dir: &Path, extra: &[&str]) -> (i32, String) {
    let mut args = vec![
        "--quiet",
        "--out",
        "out",
        "validate",
        "--tier",
        "peer",
        "--root",
        "root",
        "--only",
        "gamma1.10-s1",
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = common::grainspread_in(dir, &args);
    (code, format!("{out}{err}"))
}

#[test]
fn the_peer_tier_compares_period_means_of_our_run_with_the_peer_file() {
    let dir = common::temp_dir("peer-tier");
    let root = dir.join("root");
    // First with a placeholder peer file (our run does not depend on it).
    tiny_root(&root, "t,t_over_T,H,W\n0,0,1,1\n");
    let (code, out) = validate(&dir, &[]);
    assert_eq!(code, 1, "{out}");
    let series = dir.join("out/validation-peer/peer_tiny.analysis/series.csv");
    let ours = HwSeries::read(&series, "H_centre", "W_centre").unwrap();
    assert!(ours.width.iter().all(|w| *w > 5.0), "{:?}", ours.width);
    // The peer file = our own centre-rule series: every period mean agrees (0.0 %).
    let mut same = String::from("t,t_over_T,H,W\n");
    let mut wider = same.clone();
    for k in 0..ours.t_over_period.len() {
        let (t, h, w) = (ours.t_over_period[k], ours.height[k], ours.width[k]);
        same += &format!("{t},{t},{h},{w}\n");
        wider += &format!("{t},{t},{h},{}\n", w / 0.95);
    }
    tiny_root(&root, &same);
    let (_, out) = validate(&dir, &["--reuse"]);
    let md = std::fs::read_to_string(dir.join("out/validation-peer/validation.md")).unwrap();
    assert!(md.contains("| Gamma 1.10: W period means, centre rule, seeds a side 1: mean |difference| over 20 periods | peer | 0.0 % (largest 0.0 %) | <= 3 % | pass |"), "{md}\n{out}");
    assert!(md.contains("| Gamma 1.10: H period means, centre rule, seeds a side 1: mean |difference| over 20 periods | peer | 0.0 % (largest 0.0 %) | <= 3 % | pass |"), "{md}");
    // 3 periods: no W gain from 5 T to 18 T, which fails.
    assert!(md.contains("| - d (- d; seeds: ours , peer ) | +/- - d: max(10 % of the peer's, 2 x the noise - d) | FAIL |"), "{md}");
    // The peer 1/0.95 as wide: ours 5 % narrower in every period.
    tiny_root(&root, &wider);
    let (code, out) = validate(&dir, &["--reuse"]);
    assert_eq!(code, 1, "{out}");
    let md = std::fs::read_to_string(dir.join("out/validation-peer/validation.md")).unwrap();
    assert!(
        md.contains("| 5.0 % (largest 5.0 %) | <= 3 % | FAIL |"),
        "{md}"
    );
    for f in [
        "peer.csv",
        "validation.json",
        "peer_width_gamma1.10.svg",
        "peer_width_gamma1.10.png",
        "peer_height_gamma1.10.svg",
    ] {
        assert!(dir.join("out/validation-peer").join(f).is_file(), "{f}");
    }
}

#[test]
fn the_peer_tier_names_a_missing_reference_and_an_empty_selection_and_exits_2() {
    let dir = common::temp_dir("peer-tier-bad");
    let root = dir.join("root");
    tiny_root(&root, "t,t_over_T,H,W\n0,0,1,1\n");
    std::fs::remove_file(root.join("peer/quarter/gamma1.10-s1-HW.csv.gz")).unwrap();
    let (code, out) = validate(&dir, &[]);
    assert_eq!(code, 2, "{out}");
    assert!(
        out.contains("gamma1.10-s1-HW.csv.gz does not exist")
            && out.contains("--lammps --only gamma1.10-s1"),
        "{out}"
    );
    let (code, _, err) = common::grainspread_in(
        &dir,
        &[
            "--quiet", "--out", "out", "validate", "--tier", "peer", "--root", "root", "--only",
            "gamma9",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("selects none") && err_has(&err), "{err}");
    // --lammps is the peer tier's only.
    let (code, _, err) = common::grainspread_in(
        &dir,
        &["--quiet", "validate", "--tier", "quick", "--lammps"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--lammps is for --tier peer"), "{err}");
}

fn err_has(s: &str) -> bool {
    s.contains("gamma0.62-s1, gamma0.62-s2, gamma1.10-s1")
}

#[test]
fn velocity_noise_kicks_every_grain_of_a_data_file_start_by_the_kicks_the_peer_gets() {
    let dir = common::temp_dir("peer-kicks");
    let root = dir.join("root");
    tiny_root(&root, "t,t_over_T,H,W\n0,0,1,1\n");
    let (mut s, _) =
        grainspread::scenario::load_file(&root.join("peer/quarter_gamma_1.10.ron")).unwrap();
    let (plain, _) =
        grainspread::pipeline::start::simulation(&s, &dir, &Default::default()).unwrap();
    s.velocity_noise = 1e-3;
    s.seed = 2;
    let (kicked, _) =
        grainspread::pipeline::start::simulation(&s, &dir, &Default::default()).unwrap();
    let n = plain.scene.grains.len();
    let kicks = grainspread::pipeline::start::velocity_kicks(n, 1e-3, 2);
    let mut largest: f64 = 0.0;
    for (k, (a, b)) in plain
        .scene
        .grains
        .iter()
        .zip(&kicked.scene.grains)
        .enumerate()
    {
        let va = plain.scene.world.bodies[a.body].linvel();
        let vb = kicked.scene.world.bodies[b.body].linvel();
        for c in 0..3 {
            let d = (vb[c] - va[c]) as f64;
            assert!(
                (d - kicks[k][c]).abs() < 1e-7,
                "grain {k}: {d} against {}",
                kicks[k][c]
            );
            assert!(kicks[k][c].abs() <= 1e-3);
            largest = largest.max(d.abs());
        }
    }
    // The kicks fill their range: the largest of 3 n draws is close to its bound.
    assert!(largest > 0.9e-3, "{largest}");
    // Another seed, other kicks.
    assert_ne!(
        kicks,
        grainspread::pipeline::start::velocity_kicks(n, 1e-3, 3)
    );
}
