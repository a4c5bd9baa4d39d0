//! `grainspread bench-scale`: the cost of the driven run at the study's scale.
//!
//! Heaps of the study's shape (220 : 74 : 29, `heap: Count(N)` of the base scenario
//! `validation/scale/base.ron`) are generated and settled (`settle` section, KE per grain below
//! its threshold) once and cached as heap files; each is then driven for a few periods with the
//! scenario's solver settings and the standard observers (MCAP log, time series, live analysis,
//! written to a scratch folder and removed), timed stage by stage ([`StepTimes`]). Settling is
//! never part of the figures. The table (`validation/speed/scale.md`), its JSON and a plot of cost
//! against grains are written; with `--lammps` the peer runs the same heaps too (`peer_bench`).

use crate::analysis::overlap::OverlapCounts;
use crate::io::atomic_file::AtomicFile;
use crate::io::heap_file::{self, HeapFile};
use crate::pipeline::process_stats::{peak_mem_mib, process_cpu_s, reset_peak_mem};
use crate::pipeline::run::{run_with, standard_outputs, RunOptions};
use crate::pipeline::simulation::Simulation;
use crate::pipeline::step_times::StepTimes;
use crate::plot::{Figure, Mark, Series};
use crate::scenario::{Derived, Heap, Scenario, Start};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The sizes measured when `--grains` is not given (the issue's ~5,000, ~20,000 and ~47,000).
pub const DEFAULT_SIZES: [u64; 3] = [5_000, 20_000, 47_000];

/// One measured size.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleRow {
    /// Grains in the heap (as generated from `Count(N)`).
    pub grains: usize,
    /// W and H of the settled heap (profile rule), in d.
    pub width: f64,
    pub height: f64,
    /// Driven run: dt (sqrt(d/g)), substeps, steps taken, periods simulated.
    pub dt: f64,
    pub substeps: u32,
    pub steps: u64,
    pub periods: f64,
    /// Wall and process CPU time of the driven steps (with observers), in s.
    pub wall_s: f64,
    pub cpu_s: f64,
    pub us_per_grain_step_wall: f64,
    pub us_per_grain_step_cpu: f64,
    pub steps_per_s: f64,
    /// Wall time per simulated time unit sqrt(d/g) and per period T, in s.
    pub wall_per_time_unit: f64,
    pub wall_per_period: f64,
    /// Projected wall time of a 120-period run, in hours.
    pub projected_120_periods_h: f64,
    /// Peak resident memory while driving this heap, in MiB (VmHWM, reset before the run).
    pub peak_mem_mib: f64,
    /// Threads rapier ran on.
    pub threads: usize,
    /// Where the time went.
    pub times: StepTimes,
    /// Deepest overlaps of the driven run (grain/grain, grain/plate), in d.
    pub max_overlap_grain: f64,
    pub max_overlap_plate: f64,
    /// The same after the first period (the start-up transient left out), in d.
    pub steady_overlap_grain: f64,
    pub steady_overlap_plate: f64,
    /// Where the deepest grain/grain overlap after the first period was: its height above the
    /// plate, in d.
    pub steady_overlap_grain_z: f64,
    /// The grain/grain overlaps' distribution after the first period (pair-steps).
    pub steady_overlap_counts: OverlapCounts,
    /// Settling: simulated time and wall time when it ran now (None: from the cache).
    pub settle_time: f64,
    pub settle_wall_s: Option<f64>,
    /// The cached settled heap.
    pub heap: String,
}

/// The base scenario with `Count(n)` grains, named `scale_<n>`.
pub fn sized(base: &Scenario, n: u64) -> Scenario {
    let mut s = base.clone();
    s.grains.heap = Heap::Count(n);
    s.name = format!("scale_{n}");
    s.start = Start::Generated;
    s
}

/// Where the settled heap of `s` is cached in `cache`: keyed by the preparation hash (grains,
/// box, plate, contacts, seed) and the settle section, like validate's shared heaps.
pub fn cache_path(s: &Scenario, cache: &Path) -> PathBuf {
    cache.join(format!(
        "settled-{}.heap.json",
        heap_file::settled_heap_key(s)
    ))
}

/// The settled heap of `s`: read from the cache, or generated, settled and written there.
/// Returns it with the settling wall time when it was settled now.
pub fn cached_settled_heap(
    s: &Scenario,
    cache: &Path,
    log: &mut impl FnMut(&str),
) -> Result<(HeapFile, Option<f64>, PathBuf), String> {
    let path = cache_path(s, cache);
    if path.is_file() {
        let heap = HeapFile::read(&path).map_err(|e| e.to_string())?;
        log(&format!("{}: settled heap from {}", s.name, path.display()));
        return Ok((heap, None, path));
    }
    let t0 = Instant::now();
    let mut sim = Simulation::new(s);
    log(&format!(
        "{}: settling {} grains (KE/grain < {:.0e}, at most {} time units) -> {}",
        s.name,
        sim.n_grains(),
        s.settle.ke_threshold,
        s.settle.max_time,
        path.display()
    ));
    let mut next = 0.0;
    let report = sim
        .settle(|t, ke| {
            if t >= next {
                log(&format!(
                    "  settling t = {t:.1}, KE/grain {ke:.2e}, {:.0} s",
                    t0.elapsed().as_secs_f64()
                ));
                next = t + 5.0;
            }
        })
        .map_err(|e| format!("{}: settling failed: {e}", s.name))?;
    if !report.converged {
        return Err(format!(
            "{}: the heap did not settle within settle.max_time = {} (KE/grain {:.2e} >= {:.0e})",
            s.name, s.settle.max_time, report.ke_per_grain, s.settle.ke_threshold
        ));
    }
    let heap = sim.heap_file(
        s,
        "quick settling (settle section), bench-scale cache".into(),
        serde_json::to_value(&report).unwrap_or_default(),
    );
    std::fs::create_dir_all(cache).map_err(|e| format!("{}: {e}", cache.display()))?;
    AtomicFile::write_all(&path, heap.to_json().as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let wall = t0.elapsed().as_secs_f64();
    log(&format!(
        "{}: settled in {:.1} time units, {wall:.0} s",
        s.name, report.time
    ));
    Ok((heap, Some(wall), path))
}

/// Drives `sim` (at rest at t = 0) for the scenario's periods with the standard observers in a
/// scratch folder, timing every stage; returns the summary, the stage times and the CPU time.
pub fn timed_run(
    sim: &mut Simulation,
    scratch: &Path,
) -> Result<(crate::output::summary::RunSummary, StepTimes, f64, f64), String> {
    let timer = Arc::new(AtomicU64::new(0));
    sim.hooks.timer = Some(timer.clone());
    sim.times = StepTimes::default();
    let _ = std::fs::remove_dir_all(scratch);
    std::fs::create_dir_all(scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    let outputs = standard_outputs(&sim.scenario, scratch);
    let opts = RunOptions {
        out_dir: scratch.to_path_buf(),
        progress: false,
        interrupt: Default::default(),
        checkpoints: None,
    };
    reset_peak_mem();
    let cpu0 = process_cpu_s().unwrap_or(0.0);
    let res = run_with(sim, "", outputs, &opts);
    let cpu = process_cpu_s().unwrap_or(0.0) - cpu0;
    let peak = peak_mem_mib();
    let _ = std::fs::remove_dir_all(scratch);
    let summary = res.map_err(|e| e.to_string())?;
    let mut times = sim.times;
    times.hooks = timer.load(Ordering::Relaxed) as f64 * 1e-9;
    sim.hooks.timer = None;
    Ok((summary, times, cpu, peak))
}

/// Measures one size: settles (or reads) its heap, drives it, fills a row.
/// `settled_with` is the scenario the heap is settled (and cached) with: the base as written,
/// so that `--set` overrides of the driven run share one settled heap.
pub fn measure(
    base: &Scenario,
    settled_with: &Scenario,
    n: u64,
    cache: &Path,
    mut log: impl FnMut(&str),
) -> Result<ScaleRow, String> {
    let s = sized(base, n);
    let (heap, settle_wall, path) = cached_settled_heap(&sized(settled_with, n), cache, &mut log)?;
    let mut run_s = s.clone();
    run_s.start = Start::HeapFile(path.display().to_string());
    let mut sim = crate::pipeline::start::from_heap(&run_s, &heap);
    let der = Derived::of(&run_s);
    let grid = crate::pipeline::run::profile_grid(&sim);
    let f = sim.frame();
    let profile = grid.measure(&f.positions, &f.radii, f.plate_x);
    log(&format!(
        "{}: driving {} grains for {} periods (dt {}, {} substeps, {} steps) ...",
        s.name,
        sim.n_grains(),
        run_s.duration_periods,
        run_s.solver.dt,
        run_s.solver.substeps,
        der.n_steps
    ));
    let scratch =
        std::env::temp_dir().join(format!("grainspread-scale-{}-{}", std::process::id(), n));
    let (summary, times, cpu, peak) = timed_run(&mut sim, &scratch)?;
    if let Some(e) = &summary.error {
        return Err(format!("{}: the driven run failed: {e}", s.name));
    }
    let grains = sim.n_grains();
    let steps = summary.steps.max(1);
    let sim_time = steps as f64 * run_s.solver.dt;
    let wall = summary.run_wall_s;
    let per_unit = wall / sim_time;
    let settle_time = heap
        .report
        .get("time")
        .and_then(|v| v.as_f64())
        .unwrap_or(f64::NAN);
    let row = ScaleRow {
        grains,
        width: profile.width,
        height: profile.height,
        dt: run_s.solver.dt,
        substeps: run_s.solver.substeps,
        steps,
        periods: summary.periods_done,
        wall_s: wall,
        cpu_s: cpu,
        us_per_grain_step_wall: 1e6 * wall / (steps as f64 * grains as f64),
        us_per_grain_step_cpu: 1e6 * cpu / (steps as f64 * grains as f64),
        steps_per_s: steps as f64 / wall,
        wall_per_time_unit: per_unit,
        wall_per_period: per_unit * der.period,
        projected_120_periods_h: per_unit * der.period * 120.0 / 3600.0,
        peak_mem_mib: peak,
        threads: rayon::current_num_threads(),
        times,
        max_overlap_grain: summary.max_overlap.grain_grain.overlap,
        max_overlap_plate: summary.max_overlap.grain_plate.overlap,
        steady_overlap_grain: summary.max_overlap_after_first_period.grain_grain.overlap,
        steady_overlap_plate: summary.max_overlap_after_first_period.grain_plate.overlap,
        steady_overlap_grain_z: summary.max_overlap_after_first_period.grain_grain.z,
        steady_overlap_counts: summary.max_overlap_after_first_period.counts,
        settle_time,
        settle_wall_s: settle_wall,
        heap: path.display().to_string(),
    };
    log(&format!(
        "{}: {:.2} us per grain-step (wall), {:.2} s per time unit, {:.1} h per 120 periods",
        s.name, row.us_per_grain_step_wall, row.wall_per_time_unit, row.projected_120_periods_h
    ));
    let steady = &summary.max_overlap_after_first_period;
    log(&format!(
        "{}: deepest overlaps after T: grain/grain {:.4} d at height {:.1} d, grain/plate {:.4} d at {:.1} d (heap height {:.1} d)",
        s.name,
        steady.grain_grain.overlap,
        steady.grain_grain.z,
        steady.grain_plate.overlap,
        steady.grain_plate.z,
        row.height
    ));
    let c = &steady.counts;
    log(&format!(
        "{}: grain/grain overlaps after T: {} touching pair-steps; above 0.002/0.005/0.01/0.02/0.05 d: {:.4}/{:.4}/{:.5}/{:.6}/{:.6} %",
        s.name,
        c.touching,
        c.percent_above(0),
        c.percent_above(1),
        c.percent_above(2),
        c.percent_above(3),
        c.percent_above(4)
    ));
    Ok(row)
}

/// The shares of touching grain/grain pair-steps deeper than 0.005 d and 0.01 d, in per cent.
pub fn overlap_shares(c: &OverlapCounts) -> String {
    format!("{:.3} %, {:.4} %", c.percent_above(1), c.percent_above(2))
}

/// The Markdown table of the rows (and of the peer comparison, if any).
pub fn render(base: &Scenario, rows: &[ScaleRow], peer: &str, wall: f64, command: &str) -> String {
    let der = Derived::of(base);
    let mut md = format!(
        "# Cost of the driven run at the study's scale\n\nGenerated by `{command}` \
         (`src/bench/scale_bench.rs`) from `{}`: heaps of the study's shape (220 : 74 : 29), \
         box {} x {} d ({:?} y), Gamma {:.2} (T = {:.2}), driven for {} periods from a settled heap \
         (settling excluded; settled heaps cached), with the run's observers (MCAP log, time \
         series, live analysis). Wall and CPU time on this machine ({} cores), nothing else \
         running unless said; whole benchmark {wall:.0} s.\n\n",
        base.name,
        base.domain.lx,
        base.domain.ly,
        base.domain.y_boundary,
        der.gamma,
        der.period,
        base.duration_periods,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
    );
    md.push_str(
        "| grains | W x H (d) | dt | substeps | threads | steps | us/grain-step (wall) | us/grain-step (CPU) | steps/s | wall s / time unit | wall s / period | 120 periods (h) | peak MiB | max overlap g/g, g/p (d) | after T: g/g, g/p (d) | after T: g/g pairs > 0.005, > 0.01 d |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {:.1} x {:.1} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} | {:.0} | {:.4}, {:.4} | {:.4}, {:.4} | {} |",
            r.grains,
            r.width,
            r.height,
            r.dt,
            r.substeps,
            r.threads,
            r.steps,
            r.us_per_grain_step_wall,
            r.us_per_grain_step_cpu,
            r.steps_per_s,
            r.wall_per_time_unit,
            r.wall_per_period,
            r.projected_120_periods_h,
            r.peak_mem_mib,
            r.max_overlap_grain,
            r.max_overlap_plate,
            r.steady_overlap_grain,
            r.steady_overlap_plate,
            overlap_shares(&r.steady_overlap_counts)
        );
    }
    md.push_str(
        "\n## Where a step's time goes (us per grain-step, share of the step's wall time)\n\n",
    );
    md.push_str("| stage |");
    for r in rows {
        let _ = write!(md, " {} grains |", r.grains);
    }
    md.push_str("\n|---|");
    for _ in rows {
        md.push_str("---|");
    }
    md.push('\n');
    let names: Vec<&str> = rows
        .first()
        .map(|r| r.times.stages().iter().map(|s| s.0).collect())
        .unwrap_or_default();
    for (k, name) in names.iter().enumerate() {
        let _ = write!(md, "| {name} |");
        for r in rows {
            let v = r.times.stages()[k].1;
            let per = 1e6 * v / (r.steps as f64 * r.grains as f64);
            let _ = write!(md, " {per:.3} ({:.1} %) |", 100.0 * v / r.wall_s.max(1e-12));
        }
        md.push('\n');
    }
    md.push_str("| whole driven loop (wall) |");
    for r in rows {
        let _ = write!(md, " {:.3} (100 %) |", r.us_per_grain_step_wall);
    }
    md.push_str(
        "\n\nrapier's stages are its own timers (`profiler` feature, `PhysicsPipeline::counters`); \
         \"rapier: other\" is the rest of its step (user changes, body updates). The hooks are \
         timed inside the narrow phase and summed over the threads that ran them, so on 2 threads \
         their share can exceed their part of the narrow phase's wall time. Logging and analysis \
         run every T/8.\n",
    );
    if !peer.is_empty() {
        md.push_str(peer);
    }
    md.push_str("\n![cost against grains](scale.svg)\n");
    md
}

/// Writes the table, the JSON and the plot beside `table`; returns the files.
pub fn write_outputs(
    table: &Path,
    markdown: &str,
    json: &serde_json::Value,
    rows: &[ScaleRow],
) -> Result<Vec<PathBuf>, String> {
    let (dir, stem) = super::settings_bench::table_parts(table, "scale");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let put = |p: PathBuf, text: &str| {
        AtomicFile::write_all(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))
    };
    let mut files = vec![put(dir.join(format!("{stem}.md")), markdown)?];
    let text = serde_json::to_string_pretty(json).map_err(|e| e.to_string())?;
    files.push(put(dir.join(format!("{stem}.json")), &text)?);
    let fig = Figure {
        title: "Driven run at the study's shape: cost against heap size".into(),
        x_label: "grains".into(),
        y_label: "us per grain-step (wall) / s per time unit (wall)".into(),
        log_x: true,
        log_y: true,
        series: vec![
            Series::new(
                "us per grain-step (wall)",
                rows.iter()
                    .map(|r| (r.grains as f64, r.us_per_grain_step_wall))
                    .collect(),
                Mark::Line,
                0,
            ),
            Series::new(
                "us per grain-step (CPU)",
                rows.iter()
                    .map(|r| (r.grains as f64, r.us_per_grain_step_cpu))
                    .collect(),
                Mark::Dashed,
                0,
            ),
            Series::new(
                "wall s per simulated time unit",
                rows.iter()
                    .map(|r| (r.grains as f64, r.wall_per_time_unit))
                    .collect(),
                Mark::Line,
                1,
            ),
        ],
    };
    files.extend(
        fig.save(&dir, &stem)
            .map_err(|e| format!("{}: {e}", dir.display()))?,
    );
    Ok(files)
}
