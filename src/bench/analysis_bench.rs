//! `grainspread bench-analysis`: the cost of the analysis on a full-size frame (47,000 grains),
//! live (per frame, with and without a velocity-field window open) and from a log (read, decode,
//! analyse, per frame, projected to a whole 960-frame log). A benchmark, not a test.

use crate::analysis::analyzer::Analyzer;
use crate::analysis::basal_friction::BasalForce;
use crate::analysis::frame::Frame;
use crate::analysis::profile::ProfileGrid;
use crate::geometry::{grain_mass, heap, plate};
use crate::output::mcap_recorder::McapRecorder;
use crate::output::{Output, RunInfo, Sample};
use crate::pipeline::analyze::analyze_log;
use crate::scenario::{self, Derived, Heap, Scenario};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::fmt::Write as _;
use std::time::Instant;

/// The full-size scene of the study (lambda = 1, Gamma = 1.10) with `grains` grains.
pub fn full_size(grains: u64) -> Scenario {
    let mut s = scenario::parse_str(scenario::QUICK_RON, "<embedded quick.ron>")
        .expect("the embedded scenario is valid");
    s.name = "bench-analysis".into();
    s.grains.heap = Heap::Count(grains);
    s.domain.lx = 900.0;
    s.domain.lz = 60.0;
    s.duration_periods = 120.0;
    s
}

/// A frame of the generated heap with random velocities and spins, at time t.
fn frame_of(s: &Scenario, t: f64, rng: &mut Pcg64) -> Frame {
    let mut f = Frame {
        t,
        ..Default::default()
    };
    for g in heap::grains(s) {
        let r = g.radius as f32;
        f.positions
            .push([g.centre[0] as f32, g.centre[1] as f32, g.centre[2] as f32]);
        f.radii.push(r);
        f.velocities.push([
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.1..0.1),
        ]);
        f.spins.push([rng.random_range(-1.0..1.0); 3]);
        f.masses.push(grain_mass(s.grains.density, r));
    }
    f
}

/// Runs the benchmark; returns a Markdown report. `log_frames` frames go into the test log.
pub fn bench_analysis(grains: u64, log_frames: usize, mut log: impl FnMut(&str)) -> String {
    let mut s = full_size(grains);
    let der = Derived::of(&s);
    let bumps = plate::bumps(&s);
    let mut rng = Pcg64::seed_from_u64(3);
    let base = frame_of(&s, 0.0, &mut rng);
    let n = base.len();
    log(&format!(
        "bench-analysis: {n} grains, {} bumps",
        bumps.len()
    ));
    // Live: 8 frames outside any velocity window, then 8 inside one.
    s.analysis.velocity_at_periods = vec![2.0];
    let mut an = Analyzer::new(&s, &bumps);
    let basal = Some(BasalForce {
        fx: 1.0,
        abs_fx: 2.0,
        fz: n as f64,
        duration: der.period / 8.0,
        above: None,
    });
    let (mut out_w, mut in_w) = (Vec::new(), Vec::new());
    for k in 0..16 {
        let mut f = base.clone();
        f.t = (k as f64 / 8.0 + if k >= 8 { 1.0 } else { -0.5 }).max(0.0) * der.period;
        let t0 = Instant::now();
        an.add(&f, basal);
        let dt = t0.elapsed().as_secs_f64();
        if k < 8 { &mut out_w } else { &mut in_w }.push(dt);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    // From a log: write `log_frames` frames with the run's recorder, then analyse the file.
    let dir =
        std::env::temp_dir().join(format!("grainspread-bench-analysis-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("bench-analysis.mcap");
    let mut rec = McapRecorder::new(path.clone());
    let ron = s.to_ron();
    let grid = ProfileGrid::for_plate(&s, der.r_max, &bumps);
    let t_write = Instant::now();
    let ok = rec
        .setup(&RunInfo {
            scenario: &s,
            derived: &der,
            resolved_ron: &ron,
            source_ron: &ron,
            bumps: &bumps,
            n_grains: n,
        })
        .is_ok();
    for k in 0..log_frames {
        let mut f = base.clone();
        f.t = k as f64 * der.period / 8.0;
        let profile = grid.measure(&f.positions, &f.radii, 0.0);
        let _ = rec.write(&Sample {
            index: k as u64,
            frame: &f,
            profile: &profile,
            ke_per_grain: 0.0,
            is_frame: true,
            frame_index: k as u64,
            grains_logged: true,
            basal,
        });
    }
    let _ = rec.finish();
    let write_s = t_write.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    log(&format!(
        "bench-analysis: analysing a {log_frames}-frame log ..."
    ));
    let t_read = Instant::now();
    let analysed = ok && analyze_log(&path, &dir.join("analysis"), |_| {}).is_ok();
    let read_s = t_read.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let per_frame_log = read_s / log_frames.max(1) as f64;
    let mut r = String::new();
    let _ = writeln!(
        r,
        "# Analysis speed\n\nGenerated by `grainspread bench-analysis --grains {grains} --log-frames {log_frames}` \
         (release build, this machine). The frame is the generated {n}-grain full-size heap \
         (box 900 x 10 d, lambda = 1 plate with {} bumps) with random velocities.\n",
        bumps.len()
    );
    let _ = writeln!(r, "| measurement | value | bar |\n|---|---|---|");
    let _ = writeln!(
        r,
        "| live analysis of one frame, no velocity window (mean / max of 8) | {:.3} s / {:.3} s | < 1 s |",
        mean(&out_w),
        max(&out_w)
    );
    let _ = writeln!(
        r,
        "| live analysis of one frame inside a velocity-field window (mean / max of 8) | {:.3} s / {:.3} s | < 1 s |",
        mean(&in_w),
        max(&in_w)
    );
    let _ = writeln!(
        r,
        "| writing the {log_frames}-frame log (MCAP, zstd) | {write_s:.2} s, {:.1} MB | |",
        bytes as f64 / 1e6
    );
    let _ = writeln!(
        r,
        "| `analyze` of that log: read, decode, analyse, write files and plots | {read_s:.2} s ({per_frame_log:.3} s per frame){} | |",
        if analysed { "" } else { " FAILED" }
    );
    let _ = writeln!(
        r,
        "| projected `analyze` of a full-size 960-frame log (120 T, a frame every T/8) | {:.0} s | < 600 s |",
        per_frame_log * 960.0
    );
    r
}
