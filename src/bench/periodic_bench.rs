//! `grainspread bench-periodic`: the periodic y boundary against the frictionless walls, same
//! generated heap and drive. Both simulations are settled, then driven side by side in blocks
//! of [`BLOCK`] steps, alternating, so that both see the same machine load: the cost is the
//! median over blocks of the wall-clock and process-CPU time per grain-step (settling
//! excluded). The droplet's W(t), H(t) and phi(t) (the study's definitions, src/analysis) of
//! both runs are written as a second table and one figure.

use crate::analysis::analyzer::{Analyzer, Row};
use crate::pipeline::process_stats::process_cpu_s;
use crate::pipeline::simulation::Simulation;
use crate::plot::{Figure, Mark, Series};
use crate::scenario::{Heap, Scenario, YBoundary};
use std::fmt::Write;
use std::io;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Driven steps per timed block.
pub const BLOCK: u64 = 20;

/// One boundary's run.
pub struct BoundaryRun {
    pub y_boundary: YBoundary,
    pub n_grains: usize,
    /// Settling time, in sqrt(d/g).
    pub settle_time: f64,
    /// Ghost grains at the end (periodic only).
    pub ghosts: usize,
    /// Per block: wall-clock and process-CPU microseconds per grain-step.
    pub wall_us: Vec<f64>,
    pub cpu_us: Vec<f64>,
    pub rows: Vec<Row>,
    pub error: Option<String>,
}

/// The two reports of [`bench_periodic`] and the runs (for the figure).
pub struct PeriodicBench {
    /// Cost table (validation/speed/periodic_cost.md).
    pub cost: String,
    /// W, H, phi of both boundaries (validation/speed/periodic_vs_walls.md).
    pub comparison: String,
    pub runs: Vec<BoundaryRun>,
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

struct Lane {
    run: BoundaryRun,
    sim: Simulation,
    analyzer: Analyzer,
    next_sample: u64,
}

/// Runs `base` with `grains` grains for `periods` periods with walls and with periodic y.
pub fn bench_periodic(
    base: &Scenario,
    grains: u64,
    periods: f64,
    mut log: impl FnMut(&str),
) -> PeriodicBench {
    let mut lanes = Vec::new();
    for yb in [YBoundary::Walls, YBoundary::Periodic] {
        let mut s = base.clone();
        s.grains.heap = Heap::Count(grains);
        s.duration_periods = periods;
        s.domain.y_boundary = yb;
        log(&format!("bench-periodic: {yb:?}: settling ..."));
        let mut sim = Simulation::new(&s);
        let settled = sim.settle(|_, _| {});
        let mut run = BoundaryRun {
            y_boundary: yb,
            n_grains: sim.n_grains(),
            settle_time: 0.0,
            ghosts: 0,
            wall_us: Vec::new(),
            cpu_us: Vec::new(),
            rows: Vec::new(),
            error: None,
        };
        match settled {
            Ok(r) => run.settle_time = r.time,
            Err(e) => run.error = Some(format!("settling: {e}")),
        }
        sim.start_drive();
        let analyzer = Analyzer::new(&s, &sim.scene.bumps);
        lanes.push(Lane {
            run,
            sim,
            analyzer,
            next_sample: 0,
        });
    }
    let n_steps = lanes[0].sim.derived.n_steps;
    log(&format!(
        "bench-periodic: driving both, {n_steps} steps in blocks of {BLOCK}, alternating ..."
    ));
    let mut done = 0u64;
    while done < n_steps {
        let block = BLOCK.min(n_steps - done);
        for lane in lanes.iter_mut().filter(|l| l.run.error.is_none()) {
            let (w0, c0) = (Instant::now(), process_cpu_s());
            for _ in 0..block {
                // A frame every T/8 (the study's profile interval), before the step.
                let sample_dt = lane.sim.derived.period / 8.0;
                let dt = lane.sim.scenario.solver.dt;
                if lane.sim.t >= lane.next_sample as f64 * sample_dt - dt / 2.0 {
                    let f = lane.sim.frame();
                    lane.analyzer.add(&f, None);
                    lane.next_sample += 1;
                }
                if let Err(e) = lane.sim.step() {
                    lane.run.error = Some(e.to_string());
                    break;
                }
            }
            let per = 1e6 / (block as f64 * lane.run.n_grains.max(1) as f64);
            lane.run.wall_us.push(w0.elapsed().as_secs_f64() * per);
            if let (Some(a), Some(b)) = (c0, process_cpu_s()) {
                lane.run.cpu_us.push((b - a) * per);
            }
        }
        done += block;
        if done % (10 * BLOCK) == 0 || done == n_steps {
            log(&format!(
                "bench-periodic: {done}/{n_steps} steps; median us/grain-step so far: {}",
                lanes
                    .iter()
                    .map(|l| format!("{:?} {:.2}", l.run.y_boundary, median(&l.run.wall_us)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
    }
    let runs: Vec<BoundaryRun> = lanes
        .into_iter()
        .map(|mut l| {
            let f = l.sim.frame();
            l.analyzer.add(&f, None);
            l.run.ghosts = l.sim.scene.periodic.as_ref().map_or(0, |p| p.n_ghosts());
            l.run.rows = std::mem::take(&mut l.analyzer.rows);
            l.run
        })
        .collect();
    let header = format!(
        "Generated by `grainspread bench-periodic --grains {grains} --periods {periods}` (scenario `{}`, \
         ly = {}, Gamma = {:.2}, dt = {}, {} substeps, plate {:?}).",
        base.name,
        base.domain.ly,
        crate::scenario::Derived::of(base).gamma,
        base.solver.dt,
        base.solver.substeps,
        base.plate
    );
    PeriodicBench {
        cost: cost_table(&header, &runs),
        comparison: comparison_table(&header, &runs),
        runs,
    }
}

fn cost_table(header: &str, runs: &[BoundaryRun]) -> String {
    let mut out = String::new();
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "default".into());
    let _ = writeln!(
        out,
        "# Periodic y boundary against frictionless walls: cost\n\n{header} Driven steps only \
         (settling excluded), both heaps driven side by side in alternating blocks of {BLOCK} \
         steps (same machine load); medians over blocks, and the quartiles of the per-block \
         ratio periodic / walls. RAYON_NUM_THREADS = {threads}.\n"
    );
    let _ = writeln!(out, "| y boundary | grains | ghosts (end) | settle (t) | blocks | us / grain-step (wall, median) | us / grain-step (CPU, median) | error |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for r in runs {
        let _ = writeln!(
            out,
            "| {:?} | {} | {} | {:.1} | {} | {:.2} | {:.2} | {} |",
            r.y_boundary,
            r.n_grains,
            r.ghosts,
            r.settle_time,
            r.wall_us.len(),
            median(&r.wall_us),
            median(&r.cpu_us),
            r.error.as_deref().unwrap_or("-")
        );
    }
    if let (Some(w), Some(p)) = (
        runs.iter().find(|r| r.y_boundary == YBoundary::Walls),
        runs.iter().find(|r| r.y_boundary == YBoundary::Periodic),
    ) {
        for (what, a, b) in [
            ("wall", &w.wall_us, &p.wall_us),
            ("CPU", &w.cpu_us, &p.cpu_us),
        ] {
            let mut ratio: Vec<f64> = a
                .iter()
                .zip(b)
                .filter(|(x, _)| **x > 0.0)
                .map(|(x, y)| y / x)
                .collect();
            ratio.sort_by(f64::total_cmp);
            if ratio.is_empty() {
                continue;
            }
            let q = |f: f64| ratio[((ratio.len() - 1) as f64 * f).round() as usize];
            let _ = writeln!(
                out,
                "\nOverhead of periodic y ({what} time): {:+.1} % (median of {} block ratios; quartiles {:+.1} % to {:+.1} %).",
                100.0 * (median(&ratio) - 1.0),
                ratio.len(),
                100.0 * (q(0.25) - 1.0),
                100.0 * (q(0.75) - 1.0)
            );
        }
    }
    out
}

/// The row nearest t/T, if any.
fn at(rows: &[Row], t: f64) -> Option<&Row> {
    rows.iter().min_by(|a, b| {
        (a.t_over_period - t)
            .abs()
            .total_cmp(&(b.t_over_period - t).abs())
    })
}

fn comparison_table(header: &str, runs: &[BoundaryRun]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Periodic y boundary against frictionless walls: W(t), H(t), phi(t)\n\n{header} \
         Same generated heap and drive; W, H and phi as the study defines them (src/analysis; \
         phi cuts periodic in y only with the periodic boundary). Figure: \
         `periodic_vs_walls.svg` / `.png`.\n"
    );
    let _ = writeln!(
        out,
        "| t/T | W walls | W periodic | H walls | H periodic | phi walls | phi periodic |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    let (Some(w), Some(p)) = (
        runs.iter().find(|r| r.y_boundary == YBoundary::Walls),
        runs.iter().find(|r| r.y_boundary == YBoundary::Periodic),
    ) else {
        let _ = writeln!(out, "| (a run failed) | | | | | | |");
        return out;
    };
    let end = w
        .rows
        .last()
        .map_or(0.0, |r| r.t_over_period)
        .min(p.rows.last().map_or(0.0, |r| r.t_over_period));
    let phi = |r: Option<&Row>| {
        r.and_then(|r| r.phi)
            .map_or("-".into(), |v| format!("{v:.4}"))
    };
    let mut t = 0.0;
    while t <= end + 1e-9 {
        let (a, b) = (at(&w.rows, t), at(&p.rows, t));
        let f =
            |r: Option<&Row>, g: fn(&Row) -> f64| r.map_or("-".into(), |r| format!("{:.2}", g(r)));
        let _ = writeln!(
            out,
            "| {t:.2} | {} | {} | {} | {} | {} | {} |",
            f(a, |r| r.width),
            f(b, |r| r.width),
            f(a, |r| r.height),
            f(b, |r| r.height),
            phi(a),
            phi(b)
        );
        t += 0.5;
    }
    // Mean differences over the run (periodic - walls), matched by frame.
    let n = w.rows.len().min(p.rows.len());
    if n > 0 {
        let mean = |g: &dyn Fn(&Row) -> Option<f64>| {
            let d: Vec<f64> = (0..n)
                .filter_map(|i| Some(g(&p.rows[i])? - g(&w.rows[i])?))
                .collect();
            d.iter().sum::<f64>() / d.len().max(1) as f64
        };
        let _ = writeln!(
            out,
            "\nMean over {n} frames, periodic - walls: W {:+.2} d, H {:+.2} d, phi {:+.4}.",
            mean(&|r| Some(r.width)),
            mean(&|r| Some(r.height)),
            mean(&|r| r.phi)
        );
    }
    out
}

/// Draws W(t), H(t) and phi(t) of both runs (three panels) as `<stem>.svg/.png`.
pub fn plot(runs: &[BoundaryRun], dir: &Path, stem: &str) -> io::Result<Vec<PathBuf>> {
    let fig = |title: &str, y: &str| Figure {
        title: title.into(),
        x_label: "t / T".into(),
        y_label: y.into(),
        ..Default::default()
    };
    let mut w = fig(
        "Contact width W: periodic y (solid) against walls (dashed)",
        "W (d)",
    );
    let mut h = fig("Height H", "H (d)");
    let mut phi = fig("Packing fraction phi", "phi");
    for r in runs {
        let (mark, tag, c) = match r.y_boundary {
            YBoundary::Walls => (Mark::Dashed, "walls", 0),
            YBoundary::Periodic => (Mark::Line, "periodic", 3),
        };
        let pts = |g: &dyn Fn(&Row) -> Option<f64>| {
            r.rows
                .iter()
                .filter_map(|x| Some((x.t_over_period, g(x)?)))
                .collect::<Vec<_>>()
        };
        w.series
            .push(Series::new(tag, pts(&|x| Some(x.width)), mark, c));
        h.series
            .push(Series::new(tag, pts(&|x| Some(x.height)), mark, c));
        phi.series.push(Series::new(tag, pts(&|x| x.phi), mark, c));
    }
    let figs = [w, h, phi];
    crate::plot::save_both(
        dir,
        stem,
        |root| {
            for (f, a) in figs.iter().zip(root.split_evenly((3, 1))) {
                f.draw(&a)?;
            }
            Ok(())
        },
        |root| {
            for (f, a) in figs.iter().zip(root.split_evenly((3, 1))) {
                f.draw(&a)?;
            }
            Ok(())
        },
    )
}
