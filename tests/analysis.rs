//! Known-answer tests of every measurement of the analysis (synthetic data), and the same code
//! path live and from the log.

mod common;

use grainspread::analysis::analyzer::Analyzer;
use grainspread::analysis::basal_friction::BasalForceMeter;
use grainspread::analysis::fit;
use grainspread::analysis::frame::Frame;
use grainspread::analysis::packing::packing_fraction;
use grainspread::analysis::profile::ProfileGrid;
use grainspread::analysis::shape::shape;
use grainspread::analysis::spreading::{spreading, Regimes};
use grainspread::analysis::velocity_field::VelocityField;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::f64::consts::PI;

/// The study's regimes: t0 = 5 T, the break at 16 T, fits over at least T/2.
const REGIMES: Regimes = Regimes {
    t0_periods: 5.0,
    break_periods: 16.0,
    min_periods: 0.5,
};

fn noisy(rng: &mut Pcg64, v: f64, rel: f64) -> f64 {
    v * (1.0 + rel * (2.0 * rng.random::<f64>() - 1.0))
}

#[test]
fn power_law_with_noise_gives_its_exponent_within_0_01() {
    let mut rng = Pcg64::seed_from_u64(7);
    for &m in &[0.33, 0.5, 0.8] {
        let x: Vec<f64> = (1..=200).map(|i| i as f64 / 8.0).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&v| noisy(&mut rng, 3.0 * v.powf(m), 0.03))
            .collect();
        let f = fit::power_law(&x, &y, 0.0, f64::INFINITY).unwrap();
        assert!((f.exponent - m).abs() < 0.01, "m {m}: fitted {f:?}");
        assert!(f.exponent_err > 0.0 && f.exponent_err < 0.01, "{f:?}");
    }
}

#[test]
fn two_joined_power_laws_give_both_exponents_and_the_break() {
    let mut rng = Pcg64::seed_from_u64(11);
    let (m, n, w0, a) = (0.8, 0.45, 60.0, 4.0);
    let t: Vec<f64> = (0..=8 * 60).map(|i| i as f64 / 8.0).collect();
    let w: Vec<f64> = t
        .iter()
        .map(|&t| {
            let tau = (t - 5.0).max(0.0);
            let dw = if tau <= 16.0 {
                a * tau.powf(m)
            } else {
                a * 16f64.powf(m) * (tau / 16.0).powf(n)
            };
            w0 + noisy(&mut rng, dw, 0.02)
        })
        .collect();
    let r = REGIMES;
    let s = spreading(&t, &w, r);
    let (first, second, auto) = (s.first.unwrap(), s.second.unwrap(), s.automatic.unwrap());
    assert!((s.w0 - w0).abs() < 1e-9);
    assert!((first.exponent - m).abs() < 0.01, "{first:?}");
    assert!((second.exponent - n).abs() < 0.01, "{second:?}");
    assert!(
        (auto.first - m).abs() < 0.02 && (auto.second - n).abs() < 0.02,
        "{auto:?}"
    );
    assert!((auto.x_break / 16.0 - 1.0).abs() < 0.15, "{auto:?}");
    // W^3 - W0^3 is then not linear in t - t0.
    let p = s.cube_exponent.unwrap().exponent;
    assert!((p - 1.0).abs() > 0.05, "W^3 exponent {p}");
}

#[test]
fn the_w_cubed_law_is_recognised_when_it_holds() {
    let t: Vec<f64> = (0..=8 * 40).map(|i| i as f64 / 8.0).collect();
    let w: Vec<f64> = t
        .iter()
        .map(|&t| (50f64.powi(3) + 2.0e4 * (t - 5.0).max(0.0)).cbrt())
        .collect();
    let r = REGIMES;
    let s = spreading(&t, &w, r);
    let p = s.cube_exponent.unwrap();
    assert!((p.exponent - 1.0).abs() < 0.01, "{p:?}");
    assert!(s.cube_line.unwrap().r2 > 0.9999, "{:?}", s.cube_line);
}

/// Monodisperse spheres (d = 1) on a simple cubic lattice, in columns of the given heights,
/// each row along y shifted by a random phase (periodic in y, ly = 10): phi = pi/6.
fn lattice_heap(heights: &[(f64, usize)], seed: u64) -> Frame {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut f = Frame::default();
    for &(x, n) in heights {
        for k in 0..n {
            let shift: f64 = rng.random();
            for j in 0..10 {
                let y = (j as f64 + 0.5 + shift) % 10.0;
                f.positions
                    .push([x as f32, y as f32, (k as f64 + 0.5) as f32]);
                f.radii.push(0.5);
                f.velocities.push([0.0; 3]);
                f.spins.push([0.0; 3]);
                f.masses.push(1.0);
            }
        }
    }
    f
}

fn columns(w: f64, h: f64, law: impl Fn(f64) -> f64) -> Vec<(f64, usize)> {
    (0..120)
        .map(|i| -60.0 + i as f64 + 0.5)
        .filter(|x| x.abs() < w / 2.0)
        .map(|x| (x, (h * law(2.0 * x / w)).round() as usize))
        .collect()
}

#[test]
fn exact_parabolic_and_triangular_heaps_give_w_h_shape_and_phi() {
    let grid = ProfileGrid::flat(-60.0, 60.0, 10.0, 0.5, 0.0);
    let phi_true = PI / 6.0;
    let par = lattice_heap(&columns(80.0, 20.0, |u| 1.0 - u * u), 1);
    let tri = lattice_heap(&columns(80.0, 20.0, |u| 1.0 - u.abs()), 2);
    let mut idx = Vec::new();
    for (name, f) in [("parabola", &par), ("triangle", &tri)] {
        let p = grid.measure(&f.positions, &f.radii, 0.0);
        assert!((p.height - 20.0).abs() < 1e-6, "{name}: H {}", p.height);
        assert!((p.width - 80.0).abs() <= 2.0, "{name}: W {}", p.width);
        assert!(p.centre.abs() < 1.0, "{name}: centre {}", p.centre);
        let phi = packing_fraction(&p, &f.positions, &f.radii, 0.5, 10.0, true).unwrap();
        assert!(
            (phi - phi_true).abs() < 0.01,
            "{name}: phi {phi} vs {phi_true}"
        );
        idx.push(shape(&p).unwrap());
    }
    assert!(idx[0].shape_index > 0.5, "parabola: {:?}", idx[0]);
    assert!(idx[1].shape_index < -0.5, "triangle: {:?}", idx[1]);
    // The parabolic fit of the parabola: curvature -4 H / W^2 within 5 %.
    let c2 = idx[0].parabola[2];
    assert!(
        (c2 / (-4.0 * 20.0 / 6400.0) - 1.0).abs() < 0.05,
        "{:?}",
        idx[0]
    );
}

#[test]
fn uniform_velocity_field_is_recovered_exactly() {
    let mut f = lattice_heap(&columns(40.0, 10.0, |u| 1.0 - u * u), 3);
    for v in f.velocities.iter_mut() {
        *v = [0.375, -0.25, -0.125];
    }
    let speed = (0.375f64.powi(2) + 0.25f64.powi(2) + 0.125f64.powi(2)).sqrt();
    let mut field = VelocityField::new(3.0, 25.0, -1.0, 14.0);
    field.add(&f.positions, &f.velocities, 0.0, 0.0);
    field.add(&f.positions, &f.velocities, 0.0, 0.0);
    let nodes = field.nodes();
    assert!(nodes.len() > 1000, "{} nodes", nodes.len());
    for n in &nodes {
        assert_eq!((n.vx, n.vz), (0.375, -0.125), "{n:?}");
        assert!((n.speed - speed as f32 as f64).abs() < 1e-6, "{n:?}");
        assert!(n.x >= 0.0);
    }
    // Nodes far from every grain have none: the column at x = 0 ends at the last grid node
    // within 2.5 d of the top grain (centre x = 0.5, z = 9.5): z <= 9.5 + sqrt(2.5^2 - 0.5^2).
    let col = field.vertical_profile(0.0);
    let top = col.last().unwrap().z;
    let reach = 9.5 + (2.5f64.powi(2) - 0.25).sqrt();
    assert!(
        top <= reach && top > reach - 0.2,
        "top of column {top}, reach {reach}"
    );
}

/// A field whose window is over keeps its nodes' means only: the same nodes, means and column
/// means as the accumulating field to f32's rounding, in 16 bytes a node against 28; the
/// analyzer finishes each field at the first frame past its window.
#[test]
fn a_finished_velocity_field_keeps_its_means_in_under_60_percent_of_the_bytes() {
    let mut rng = Pcg64::seed_from_u64(11);
    let mut field = VelocityField::new(3.0, 25.0, -1.0, 14.0);
    for frame in 0..4 {
        let mut f = lattice_heap(&columns(40.0, 10.0, |u| 1.0 - u * u), frame);
        for v in f.velocities.iter_mut() {
            *v = [0.0; 3].map(|_| rng.random::<f32>() - 0.5);
        }
        field.add(&f.positions, &f.velocities, 0.0, 0.01);
    }
    let before = (
        field.nodes(),
        field.column_mean(3.0),
        field.column_mean(12.0),
    );
    let bytes_before = bincode::serialize(&field).unwrap().len();
    assert!(!field.is_finished());
    field.finish();
    assert!(field.is_finished());
    let after = (
        field.nodes(),
        field.column_mean(3.0),
        field.column_mean(12.0),
    );
    // What a checkpoint carries of it: its own form and, after the analysis, its means.
    let bytes_after = bincode::serialize(&field).unwrap().len()
        + bincode::serialize(&field.finished_means()).unwrap().len();
    assert_eq!(before.0.len(), after.0.len());
    assert!(before.0.len() > 1000);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(1e-3);
    for (a, b) in before.0.iter().zip(&after.0) {
        assert_eq!((a.x, a.z, a.samples), (b.x, b.z, b.samples));
        assert!(
            close(a.vx, b.vx) && close(a.vz, b.vz) && close(a.speed, b.speed),
            "{a:?} {b:?}"
        );
    }
    for (a, b) in [(before.1, after.1), (before.2, after.2)] {
        let ((ax, az), (bx, bz)) = (a.unwrap(), b.unwrap());
        assert!(close(ax, bx) && close(az, bz), "{a:?} {b:?}");
    }
    assert!(
        (bytes_after as f64) < 0.6 * bytes_before as f64,
        "{bytes_after} bytes finished against {bytes_before}"
    );

    // The analyzer: the 3 T field (window 3 T +/- half a window) is finished once a frame is
    // past it, the 10 T one not yet.
    let s = common::scenario(&[]);
    let mut an = Analyzer::new(&s, &[]);
    let period = an.derived.period;
    let half = an.options.window_periods / 2.0;
    let last = ((3.0 + half) * 8.0) as usize + 1;
    for k in 0..=last {
        let mut f = lattice_heap(&columns(30.0, 6.0, |u| 1.0 - u * u), k as u64);
        f.t = k as f64 * period / 8.0;
        an.add(&f, None);
    }
    let finished = |tc: f64| {
        an.fields
            .iter()
            .find(|f| (f.t_over_period - tc).abs() < 1e-9)
            .map(|f| f.is_finished())
    };
    assert_eq!(finished(3.0), Some(true), "{last} frames");
    assert_eq!(finished(10.0), None);
}

/// The analysis's share of a checkpoint or relay: one with finished fields' means resumes to
/// the same share byte for byte; one written before fields were finished (the state and the
/// pending force, no means after them) resumes as every field open, and its field is finished
/// at the next frame past its window; a truncated share is refused as not decoding.
#[test]
fn the_analysis_share_resumes_with_its_means_and_without_them() {
    use grainspread::analysis::basal_friction::BasalForce;
    use grainspread::analysis::velocity_field::NodeMeans;
    use grainspread::output::analysis_output::AnalysisOutput;
    use grainspread::output::{Output, RunInfo};
    let s = common::scenario(&[]);
    let derived = grainspread::scenario::Derived::of(&s);
    let info = RunInfo {
        scenario: &s,
        derived: &derived,
        resolved_ron: "",
        source_ron: "",
        bumps: &[],
        n_grains: 0,
    };
    let frames = |an: &mut Analyzer, ks: std::ops::RangeInclusive<usize>| {
        for k in ks {
            let mut f = lattice_heap(&columns(30.0, 6.0, |u| 1.0 - u * u), k as u64);
            f.t = k as f64 * an.derived.period / 8.0;
            an.add(&f, None);
        }
    };
    let mut an = Analyzer::new(&s, &[]);
    let half = an.options.window_periods / 2.0;
    let open_to = ((3.0 + half) * 8.0) as usize; // the last frame within the 3 T window
    frames(&mut an, 0..=open_to);
    assert!(an.fields.iter().all(|f| !f.is_finished()));
    let earlier = bincode::serialize(&(Some(an.state()), None::<BasalForce>)).unwrap();

    let mut out = AnalysisOutput::new(std::env::temp_dir());
    out.resume(&info, &earlier).unwrap();
    let open: Vec<Option<NodeMeans>> = vec![None; an.fields.len()];
    assert_eq!(
        out.checkpoint().unwrap(),
        bincode::serialize(&(Some(an.state()), None::<BasalForce>, open)).unwrap()
    );

    frames(&mut an, open_to + 1..=open_to + 1);
    assert!(an.fields[0].is_finished(), "the 3 T field");
    let share =
        bincode::serialize(&(Some(an.state()), None::<BasalForce>, an.field_means())).unwrap();
    let mut out = AnalysisOutput::new(std::env::temp_dir());
    out.resume(&info, &share).unwrap();
    assert_eq!(out.checkpoint().unwrap(), share);

    let cut = &share[..share.len() - 5];
    let e = AnalysisOutput::new(std::env::temp_dir())
        .resume(&info, cut)
        .unwrap_err();
    assert!(e.to_string().contains("does not decode"), "{e}");
}

/// A rigid block of 200 grains on a plate x_p = a sin(w t), Gamma = 4, Coulomb mu_p = 0.5,
/// integrated exactly per step, on a bottom layer of `locked` x its mass that moves with the
/// plate (the grains in the bumps' pockets). The plate's force on both feeds one meter, the
/// force on the block (the grains above the cut plane) another, as in a run.
fn sliding_block(locked: f64) -> Analyzer {
    use grainspread::analysis::basal_friction::AboveCut;
    let s = common::scenario(&[
        ("plate: Bumpy(lambda: 1.0)", "plate: Smooth"),
        ("gamma: 1.10", "gamma: 4.0"),
    ]);
    let mut an = Analyzer::new(&s, &[]);
    let (a, w, mu_p, g) = (1.0f64, 2.0f64, 0.5f64, 1.0f64);
    let period = 2.0 * PI / w;
    let dt = period / 8000.0;
    let block = lattice_heap(&columns(20.0, 2.0, |_| 1.0), 4);
    let mass: f64 = block.masses.iter().map(|&m| m as f64).sum();
    let layer = locked * mass;
    let (mut x, mut v) = (0.0f64, a * w);
    let (mut plate, mut above) = (BasalForceMeter::new(), BasalForceMeter::new());
    plate.reset([(mass + layer) * v, 0.0, 0.0]);
    above.reset([mass * v, 0.0, 0.0]);
    for step in 1..=8000 * 12 {
        let t = step as f64 * dt;
        let vp = a * w * (w * (t - dt / 2.0)).cos();
        let ap = -a * w * w * (w * (t - dt / 2.0)).sin();
        let rel = v - vp;
        // Sliding: friction against the relative velocity; sticking if it can hold the block.
        let acc = if rel.abs() > 1e-9 {
            -mu_p * g * rel.signum()
        } else if ap.abs() <= mu_p * g {
            ap
        } else {
            mu_p * g * ap.signum()
        };
        let v_new = v + acc * dt;
        let vp_new = a * w * (w * t).cos();
        v = if (v - vp) * (v_new - vp_new) < 0.0 {
            vp_new
        } else {
            v_new
        };
        x += v * dt;
        plate.step([mass * v + layer * vp_new, 0.0, 0.0], mass + layer, dt);
        above.step([mass * v, 0.0, 0.0], mass, dt);
        if step % 1000 == 0 {
            let mut f = block.clone();
            for p in f.positions.iter_mut() {
                p[0] += x as f32;
            }
            for u in f.velocities.iter_mut() {
                u[0] = v as f32;
            }
            f.t = t;
            f.plate_x = a * (w * t).sin();
            let b = plate.take().map(|mut b| {
                b.above = above.take().map(AboveCut::from);
                b
            });
            an.add(&f, b);
        }
    }
    an
}

#[test]
fn sliding_block_gives_mu_p_within_0_02() {
    let an = sliding_block(0.0);
    let mus: Vec<f64> = an.rows.iter().filter_map(|r| r.mu).collect();
    assert!(mus.len() > 70, "{} windows", mus.len());
    for m in &mus {
        assert!((m - 0.5).abs() < 0.02, "mu {m}");
    }
    let p = an.report().mu_plateau.unwrap();
    assert!((p.mean - 0.5).abs() < 0.02, "{p:?}");
}

#[test]
fn a_bottom_layer_locked_to_the_plate_lifts_mu_plate_but_not_mu() {
    // 30 % of the block's mass locked to the plate (a 5 d heap on lambda = 1 has ~30 % of its
    // grains in the pockets): the plate's force carries that layer's inertia, 0.3 x Gamma x 2/pi
    // of the block's weight on average, on top of the block's friction.
    let an = sliding_block(0.3);
    let r = an.report();
    let mu = r.mu_plateau.unwrap().mean;
    let mu_plate = r.mu_plate_plateau.unwrap().mean;
    assert!((mu - 0.5).abs() < 0.02, "mu above the cut {mu}");
    // Per unit load (1.3 block weights), <|F_block + F_layer|> is at most the sum of the means.
    let bound = (0.5 + 0.3 * 4.0 * 2.0 / PI) / 1.3;
    assert!(
        mu_plate > mu + 0.1 && mu_plate <= bound + 0.01,
        "mu_plate {mu_plate}, mu {mu}, bound {bound:.3}"
    );
}

#[test]
fn live_analysis_and_analyze_of_the_log_agree_and_write_every_file() {
    use grainspread::pipeline::analyze::analyze_log;
    use grainspread::pipeline::run::{run, RunOptions};
    let mut s = common::small("analysed", 400, 3.0);
    s.analysis.velocity_at_periods = vec![1.5];
    s.analysis.t0_periods = 0.5;
    s.analysis.break_periods = 1.0;
    let dir = common::temp_dir("analysis-live");
    let opts = RunOptions::in_dir(&dir);
    let summary = run(&s, &s.to_ron(), &opts).expect("run");
    let live = dir.join("analysed.analysis");
    for f in [
        "series.csv",
        "profiles.csv",
        "analysis.json",
        "velocity_field_1p5T.csv",
        "velocity_profiles_1p5T.csv",
    ] {
        assert!(live.join(f).is_file(), "missing {f}");
    }
    for stem in common::RUN_FIGURES
        .into_iter()
        .chain(["velocity_map_1p5T", "velocity_profiles_1p5T"])
    {
        let svg = std::fs::read_to_string(live.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{stem}.svg");
        let png = std::fs::read(live.join(format!("{stem}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{stem}.png");
        assert!(
            summary
                .files
                .iter()
                .any(|f| f.ends_with(&format!("{stem}.png"))),
            "summary does not name {stem}.png"
        );
    }
    let again = dir.join("from-log");
    let (report, _) = analyze_log(&dir.join("analysed.mcap"), &again, |_| {}).expect("analyze");
    for f in [
        "series.csv",
        "profiles.csv",
        "analysis.json",
        "velocity_field_1p5T.csv",
    ] {
        let a = std::fs::read(live.join(f)).unwrap();
        let b = std::fs::read(again.join(f)).unwrap();
        assert!(a == b, "{f} differs between the live run and the log");
    }
    // The run itself: a real heap with a packing fraction, a friction below mu_p, 13 frames.
    assert_eq!(report.frames, 13);
    let last = report.last.unwrap();
    let phi = last.phi.unwrap();
    assert!((0.45..0.7).contains(&phi), "phi {phi}");
    let mu = report.mu_max.unwrap();
    assert!(mu > 0.02 && mu < 0.5, "mu {mu}");
    // The force above the friction cut plane reached the log: the grains above it carry less
    // than the whole weight, and lambda = 1 pockets hold some grains below it.
    let b = last.basal.unwrap();
    let above = b.above.expect("force above the cut plane");
    assert!(above.fz > 0.3 * b.fz && above.fz < 0.98 * b.fz, "{b:?}");
    let mu_plate = last.mu_plate.expect("mu_plate");
    assert!(mu_plate != last.mu.unwrap(), "mu_plate {mu_plate}");
}

#[test]
fn analyze_refuses_a_file_that_is_not_a_log_with_exit_code_2() {
    let dir = common::temp_dir("analysis-bad");
    let bad = dir.join("notes.mcap");
    std::fs::write(&bad, "not an mcap file").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_grainspread"))
        .args(["analyze", bad.to_str().unwrap(), "--quiet", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("notes.mcap") && err.contains("not an MCAP file"),
        "{err}"
    );
    assert!(!dir.join("out").join("notes.analysis").exists());
}

#[test]
fn across_runs_fits_mu_and_phi_linear_in_i_per_plate() {
    use grainspread::analysis::analyzer::Plateau;
    use grainspread::pipeline::analyze::across_runs;
    // One real (synthetic) report as a template; the plateaus set on a known line per run.
    let s = common::scenario(&[]);
    let mut an = Analyzer::new(&s, &[]);
    an.add(&lattice_heap(&columns(20.0, 4.0, |_| 1.0), 5), None);
    let template = an.report();
    let plateau = |mean| Plateau {
        mean,
        std: 0.0,
        n: 16,
        from_t_over_period: 21.0,
        second_regime: true,
    };
    let mut reports = Vec::new();
    for (lambda, mu0, a, phi0, b) in [(1.0, 0.2, 0.05, 0.6, 0.02), (0.5, 0.15, 0.04, 0.61, 0.03)] {
        for &i in &[0.62, 0.89, 1.05, 1.26, 1.57] {
            let mut r = template.clone();
            r.lambda = lambda;
            r.inertial_number = i;
            r.mu_plateau = Some(plateau(mu0 + a * i));
            r.phi_plateau = Some(plateau(phi0 - b * i));
            reports.push(r);
        }
    }
    let dir = common::temp_dir("across-runs");
    let (plates, files) = across_runs(&reports, &dir).unwrap();
    assert_eq!(plates.len(), 2);
    for (g, (mu0, a, phi0, b)) in plates
        .iter()
        .zip([(0.2, 0.05, 0.6, 0.02), (0.15, 0.04, 0.61, 0.03)])
    {
        let (m, p) = (g.mu_of_i.unwrap(), g.phi_of_i.unwrap());
        assert!(
            (m.intercept - mu0).abs() < 1e-9 && (m.slope - a).abs() < 1e-9,
            "{m:?}"
        );
        assert!(
            (p.intercept - phi0).abs() < 1e-9 && (p.slope + b).abs() < 1e-9,
            "{p:?}"
        );
    }
    for stem in [
        "across_runs.json",
        "mu_of_I.svg",
        "mu_of_I.png",
        "phi_of_I.svg",
        "phi_of_I.png",
    ] {
        assert!(
            files.iter().any(|f| f.ends_with(stem)),
            "{stem} not written"
        );
    }
}

/// `output.grains_every_frames`: the log holds the grains of every k-th frame only, while the live
/// analysis (and `/metrics`) still takes every frame; `analyze` of that log sees the logged
/// frames, and the first frame's `/scene` still gives it the plate.
#[test]
fn grains_every_frames_thins_the_log_not_the_live_analysis() {
    use grainspread::pipeline::analyze::analyze_log;
    use grainspread::pipeline::run::{run, RunOptions};
    let mut s = common::small("sparse", 300, 2.0);
    s.output.grains_every_frames = 3;
    s.output.lammps_dump = true;
    let dir = common::temp_dir("grains-every");
    let opts = RunOptions::in_dir(&dir);
    let summary = run(&s, &s.to_ron(), &opts).expect("run");
    // 2 periods, a frame every 2/8 T: frames 0..=8; grains logged at frames 0, 3, 6.
    assert_eq!(summary.frames, 9);
    let log = grainspread::io::mcap_frames::read(&std::fs::read(dir.join("sparse.mcap")).unwrap())
        .expect("log");
    let times: Vec<u64> = log.frames.iter().map(|f| f.log_time).collect();
    let period = grainspread::scenario::Derived::of(&s).period;
    let expected: Vec<u64> = [0.0, 0.75, 1.5]
        .iter()
        .map(|p: &f64| (p * period * 1e9).round() as u64)
        .collect();
    assert_eq!(times.len(), 3, "log times {times:?}");
    for (t, e) in times.iter().zip(&expected) {
        assert!(
            (*t as i64 - *e as i64).abs() < 20_000_000,
            "{times:?} vs {expected:?}"
        );
    }
    assert!(!log.bumps.is_empty(), "the first frame's scene is logged");
    let dumps: Vec<_> = std::fs::read_dir(dir.join("sparse.dumps"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(dumps.len(), 3, "{dumps:?}");
    let live: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("sparse.analysis/analysis.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(live["frames"], 9, "the live analysis takes every frame");
    let (replay, _) =
        analyze_log(&dir.join("sparse.mcap"), &dir.join("again"), |_| {}).expect("analyze");
    assert_eq!(replay.frames, 3, "the replay takes the logged frames");
    // Where both have a frame, they measure the same frame (t .. ke_rot: the per-frame columns;
    // the window means after them see other frames).
    let rows = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| l.split(',').take(10).collect::<Vec<_>>().join(","))
            .collect()
    };
    let a = rows(&dir.join("sparse.analysis/series.csv"));
    let b = rows(&dir.join("again/series.csv"));
    assert_eq!(a[0], b[0], "same columns");
    assert_eq!(b.len(), 4);
    for (k, row) in b.iter().enumerate().skip(1) {
        assert_eq!(row, &a[1 + 3 * (k - 1)], "replay row {k}");
    }
}

/// The depth-averaged column velocity of a field (`Report::velocity_columns`) is, at each of
/// `velocity_profiles_at`, the mean over every (grain, node) pair of the column nearest x = q W/2
/// with the grain within 2.5 d of the node: recomputed here by brute force over the grains. The
/// validation sets it beside the study's bulk flow and checks its signs.
#[test]
fn column_velocity_is_the_sample_weighted_depth_mean_and_is_checked_for_its_signs() {
    use grainspread::validation::checks::run_checks;
    use grainspread::validation::reference::{load_reference, BulkVelocity, Reference};
    let mut f = lattice_heap(&columns(40.0, 12.0, |u| 1.0 - u * u), 4);
    // Outward flow growing with height and with x, sinking faster near the top, on a drift of
    // the whole droplet at -0.3 (larger than the flow: the lab v_x is negative everywhere).
    const DRIFT: f64 = -0.3;
    for (p, v) in f.positions.iter().zip(f.velocities.iter_mut()) {
        let (x, z) = (p[0] as f64, p[2] as f64);
        *v = [
            (DRIFT + x.signum() * (0.02 + 0.01 * z + 0.002 * x.abs())) as f32,
            0.0,
            (-0.005 - 0.002 * z) as f32,
        ];
    }
    let s = common::scenario(&[]);
    let mut an = Analyzer::new(&s, &[]);
    an.options.velocity_at_periods = vec![0.0];
    an.options.velocity_profiles_at = vec![0.25, 0.5, 0.75];
    an.add(&f, None);
    let r = an.report();
    assert_eq!(r.velocity_columns.len(), 3, "{:?}", r.velocity_columns);
    let (last, z0) = (r.last.unwrap(), an.fields[0].z0);
    for c in &r.velocity_columns {
        assert!((c.x - c.x_over_half_width * last.width / 2.0).abs() < 1e-12);
        let xc = (c.x / 0.2).round() * 0.2;
        let (mut sx, mut sz, mut n) = (0.0, 0.0, 0u64);
        for k in 0..an.fields[0].nz {
            let zk = z0 + k as f64 * 0.2;
            for (p, v) in f.positions.iter().zip(&f.velocities) {
                let (dx, dz) = (p[0] as f64 - last.centre - xc, p[2] as f64 - zk);
                if p[0] as f64 >= last.centre && dx * dx + dz * dz <= 2.5 * 2.5 {
                    sx += v[0] as f64;
                    sz += v[2] as f64;
                    n += 1;
                }
            }
        }
        assert!(n > 1000, "{n} samples");
        let (vx, vz) = (sx / n as f64, sz / n as f64);
        assert!(
            (c.vx - vx).abs() < 1e-9 && (c.vz - vz).abs() < 1e-9,
            "{c:?}: brute force {vx} {vz}"
        );
        // The heap is symmetric: its centre-of-mass v_x is the drift.
        assert!((c.drift_vx - DRIFT).abs() < 1e-6, "{c:?}");
        assert!(
            c.vx < 0.0 && c.vx - c.drift_vx > 0.05 && c.vz < -0.01,
            "{c:?}"
        );
    }
    // The columns differ (not one number copied three times): the outer one is shallower.
    let (inner, outer) = (r.velocity_columns[0], r.velocity_columns[2]);
    assert!((outer.vx - inner.vx).abs() > 0.005, "{inner:?} {outer:?}");
    // The validation's rows: the study's bulk velocity at this field's t/T, signs checked.
    let mut reference =
        load_reference(std::path::Path::new("validation/reference/study.ron")).unwrap();
    let tol = reference.tiers["full"].clone();
    let study = reference.bulk_velocity.unwrap();
    assert_eq!(
        (study.t_over_period, study.vx, study.vz),
        (30.0, 0.1, -0.02)
    );
    reference.bulk_velocity = Some(BulkVelocity {
        t_over_period: 0.0,
        ..study
    });
    let rows_with = |r: &grainspread::analysis::analyzer::Report, reference: &Reference| {
        run_checks(r, r.exponent_band, 1, reference, &tol)
            .into_iter()
            .filter(|c| c.finding.contains("bulk flow"))
            .map(|c| (c.grainspread, c.pass == Some(true)))
            .collect::<Vec<_>>()
    };
    let at_zero = reference.clone();
    let rows = |r: &grainspread::analysis::analyzer::Report| rows_with(r, &at_zero);
    let mid = r.velocity_columns[1];
    // Outward is judged on v_x - drift (the lab value is negative here).
    assert_eq!(
        rows(&r),
        vec![
            (format!("{:.3}", mid.vx - mid.drift_vx), true),
            (format!("{:.3}", mid.vz), true)
        ]
    );
    let mut reversed = r.clone();
    for c in reversed.velocity_columns.iter_mut() {
        (c.vx, c.vz, c.drift_vx) = (-c.vx, -c.vz, -c.drift_vx);
    }
    assert!(rows(&reversed).iter().all(|(_, pass)| !pass));
    // At the study's own Gamma and plate the magnitudes count too: within the factor passes,
    // beyond it fails, both ways.
    let (ox, oz) = (mid.vx - mid.drift_vx, mid.vz);
    let at_study = |sx: f64, sz: f64| {
        let mut own = at_zero.clone();
        own.bulk_velocity = Some(BulkVelocity {
            gamma: r.gamma,
            lambda: r.lambda,
            vx: sx,
            vz: sz,
            ..at_zero.bulk_velocity.unwrap()
        });
        rows_with(&r, &own)
            .into_iter()
            .map(|(_, p)| p)
            .collect::<Vec<_>>()
    };
    assert_eq!(study.factor, 3.0);
    assert_eq!(at_study(2.9 * ox, oz / 2.9), vec![true, true]);
    assert_eq!(at_study(3.1 * ox, oz), vec![false, true]);
    assert_eq!(at_study(ox, oz / 3.1), vec![true, false]);
    assert_eq!(at_study(-ox, oz), vec![false, true]);
    // A run that reached the study's time without the field fails the rows ("could not be
    // measured"); one that ended before it has none.
    // Only the tiers that ask for it (full): the quick tier's reduced heaps have no such row.
    let quick = &reference.tiers["quick"];
    assert!(!quick.bulk_velocity);
    assert!(!run_checks(&r, r.exponent_band, 1, &at_zero, quick)
        .iter()
        .any(|c| c.finding.contains("bulk flow")));
    let mut missing = r.clone();
    missing.velocity_columns.clear();
    assert_eq!(rows(&missing).len(), 2);
    assert!(rows(&missing)
        .iter()
        .all(|(v, pass)| v == "could not be measured" && !pass));
    reference.bulk_velocity = Some(study);
    assert!(rows_with(&missing, &reference).is_empty());
}

/// The live analysis keeps the profiles its report and drawn profiles read (the first frame's,
/// the last's, the nearest to each of `profiles_at_periods` and 3 T) and no others, so that a
/// long run's checkpoint and relay stay small; what it reads from them, and W_body of every
/// frame, equal what each frame analysed alone gives.
#[test]
fn the_live_analysis_keeps_only_the_profiles_it_reads() {
    let s = common::scenario(&[]);
    let mut an = Analyzer::new(&s, &[]);
    let period = an.derived.period;
    let frame = |k: usize| {
        let t = k as f64 * period / 8.0;
        let mut f = lattice_heap(
            &columns(20.0 + k as f64 / 8.0, 6.0, |u| 1.0 - u * u),
            k as u64,
        );
        f.t = t;
        f
    };
    let n = 40 * 8 + 3;
    for k in 0..n {
        an.add(&frame(k), None);
    }
    let alone = |k: usize| {
        let mut one = Analyzer::new(&s, &[]);
        one.add(&frame(k), None);
        one
    };
    let state = serde_json::to_value(an.state()).unwrap();
    let kept = state["profiles"].as_array().unwrap().len();
    let targets = an.options.profiles_at_periods.len();
    assert!(kept <= targets + 3, "{kept} profiles kept of {n} frames");
    let drawn = an.drawn_profiles();
    assert!(drawn.len() >= 5, "{drawn:?}");
    for &k in drawn.iter().chain(&[0, an.nearest(3.0).unwrap()]) {
        let p = an
            .profile(k)
            .unwrap_or_else(|| panic!("row {k}'s profile was dropped"));
        assert_eq!(p.z, alone(k).profile(0).unwrap().z, "row {k}");
    }
    assert_eq!(an.profile(n / 2), None);
    let wb = an.body_widths();
    assert_eq!(wb.len(), n);
    for k in [1, 17, n / 2, n - 2] {
        assert_eq!(wb[k], alone(k).body_widths()[0], "row {k}");
        assert!(wb[k] > 0.0);
    }
    let k3 = an.nearest(3.0).unwrap();
    let r = an.report();
    assert_eq!(
        r.shape_at_3t.map(|s| s.1),
        alone(k3).report().shape_last.map(|s| s.1)
    );
    assert!(r.exponent_band.is_some());
}
