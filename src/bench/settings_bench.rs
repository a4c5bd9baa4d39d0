//! `grainspread bench-settings`: speed against error of the droplet run itself.
//!
//! One reduced heap (`validation/settings/base.ron`: the most accurate setting, the reference) is
//! settled once; every setting then starts from that same heap and changes ONE factor of the
//! reference (one-at-a-time design): dt, substeps, hook mode, plate representation, y boundary;
//! plus the project's default (all factors at their defaults together) and a noise floor (the
//! reference again from the heap with every grain velocity perturbed by 1e-4 sqrt(g d): a granular
//! run is chaotic, so no setting can agree with the reference better than this).
//!
//! Per setting: wall time per simulated period, us per grain-step, and against the reference:
//! the largest relative deviation of W(t) and of H(t) over the run (period means of the T/8
//! samples, so the sloshing at the drive frequency does not count), |m - m_ref|, |n - n_ref|
//! (the exponents of the base scenario's `analysis` regimes) and the relative deviation of the
//! mu plateau. Writes a Markdown table, JSON, and a plot of error against cost (SVG + PNG).

use crate::analysis::analyzer::Report;
use crate::analysis::spreading::period_means;
use crate::io::atomic_file::AtomicFile;
use crate::io::heap_file::HeapFile;
use crate::output::analysis_output::AnalysisOutput;
use crate::output::summary::RunSummary;
use crate::output::Output;
use crate::pipeline::run::{run_with, RunOptions};
pub use crate::pipeline::start::settled_heap;
use crate::plot::{Figure, Mark, Series};
use crate::scenario::{Scenario, Start};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use super::settings_list::Setting;

/// One measured setting.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub name: String,
    pub what: String,
    pub dt: f64,
    pub substeps: u32,
    pub wall_s_per_period: f64,
    /// Wall time per simulated time unit sqrt(d/g), in s.
    pub wall_s_per_time_unit: f64,
    pub us_per_grain_step: f64,
    /// Deepest overlaps of the driven run, grain/grain and grain/plate, in d.
    pub max_overlap_grain: f64,
    pub max_overlap_plate: f64,
    /// The same after the first period (the start-up transient left out), in d.
    pub steady_overlap_grain: f64,
    pub steady_overlap_plate: f64,
    pub w_end: f64,
    pub h_end: f64,
    pub m: Option<f64>,
    pub n: Option<f64>,
    pub mu_plateau: Option<f64>,
    /// Max |W - W_ref| / W_ref over the period means.
    pub err_w: Option<f64>,
    pub err_h: Option<f64>,
    pub err_m: Option<f64>,
    pub err_n: Option<f64>,
    /// |mu - mu_ref| / mu_ref of the plateau.
    pub err_mu: Option<f64>,
    pub error: Option<String>,
}

/// The measured sweep.
pub struct Sweep {
    pub rows: Vec<Row>,
    pub markdown: String,
    pub files: Vec<PathBuf>,
}

/// The folder and file stem of a table path (`fallback` if it has no stem); its JSON and plots
/// go beside it with the same stem.
pub fn table_parts(table: &Path, fallback: &str) -> (PathBuf, String) {
    let stem = table
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or(fallback.into());
    let dir = table
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    (dir, stem)
}

/// Largest |a - b| / b over the common periods.
fn max_rel(a: &[(f64, f64)], b: &[(f64, f64)]) -> Option<f64> {
    let n = a.len().min(b.len());
    (n > 0).then(|| {
        (0..n)
            .map(|k| ((a[k].1 - b[k].1) / b[k].1).abs())
            .fold(0.0, f64::max)
    })
}

/// Columns `t_over_T`, `H`, `W` of an analysis `series.csv`.
pub fn read_series(path: &Path) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), String> {
    let s = crate::io::series_csv::RunSeries::read(path)?;
    Ok((s.t_over_period, s.height, s.width))
}

/// Runs every setting for the base scenario's `duration_periods`; outputs in `work` (removed
/// after reading), table/plot/JSON under `table` (`<stem>.md`, `.json`, `.svg`, `.png`).
pub fn bench_settings(
    base: &Scenario,
    table: &Path,
    mut log: impl FnMut(&str),
) -> Result<Sweep, String> {
    let wall0 = std::time::Instant::now();
    log("bench-settings: settling the reference heap ...");
    let heap = settled_heap(base)?;
    let what = "Speed against error of the droplet run";
    sweep(
        base,
        &heap,
        &super::settings_list::settings(),
        table,
        what,
        wall0,
        log,
    )
}

/// Runs every setting from `heap` for the base scenario's `duration_periods` (outputs in a
/// scratch folder, removed after reading) and writes the table, JSON and plot under `table`
/// (`<stem>.md`, `.json`, `.svg`, `.png`), titled `what`. Errors are measured against the first
/// setting (or the one a setting names in `against`).
pub fn sweep(
    base: &Scenario,
    heap: &HeapFile,
    all: &[Setting],
    table: &Path,
    what: &str,
    wall0: std::time::Instant,
    mut log: impl FnMut(&str),
) -> Result<Sweep, String> {
    let mut perturbed = heap.clone();
    {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(base.seed ^ 0x5eed);
        for g in perturbed.grains.iter_mut() {
            for v in &mut g[4..7] {
                *v += rng.random_range(-1e-4f32..1e-4f32);
            }
        }
    }
    let work = std::env::temp_dir().join(format!("grainspread-settings-{}", std::process::id()));
    let mut measured: Vec<(
        &Setting,
        Scenario,
        Result<(RunSummary, Report, Vec<f64>), String>,
    )> = Vec::new();
    for (k, st) in all.iter().enumerate() {
        let mut s = base.clone();
        (st.apply)(&mut s);
        s.name = format!("setting_{k}");
        s.start = Start::HeapFile("(the reference's settled heap, in memory)".into());
        s.analysis.plots = false;
        log(&format!(
            "bench-settings: {}/{}: {} ...",
            k + 1,
            all.len(),
            st.name
        ));
        let dir = work.join(&s.name);
        let _ = std::fs::create_dir_all(&dir);
        let own;
        let start = if st.own_heap {
            let mut b = base.clone();
            (st.apply)(&mut b);
            own = settled_heap(&b)?;
            &own
        } else if st.perturbed {
            &perturbed
        } else {
            heap
        };
        let mut sim = crate::pipeline::start::from_heap(&s, start);
        let outputs: Vec<Box<dyn Output>> = vec![Box::new(AnalysisOutput::new(
            dir.join(format!("{}.analysis", s.name)),
        ))];
        let opts = RunOptions {
            out_dir: dir.clone(),
            progress: false,
            interrupt: Default::default(),
            checkpoints: None,
        };
        let res = match run_with(&mut sim, "", outputs, &opts) {
            Ok(summary) => {
                let adir = dir.join(format!("{}.analysis", s.name));
                std::fs::read_to_string(adir.join("analysis.json"))
                    .map_err(|e| e.to_string())
                    .and_then(|t| serde_json::from_str::<Report>(&t).map_err(|e| e.to_string()))
                    .and_then(|r| {
                        let (t, h, w) = read_series(&adir.join("series.csv"))?;
                        let mut packed = t;
                        packed.extend(h);
                        packed.extend(w);
                        Ok((summary, r, packed))
                    })
            }
            Err(e) => Err(e.to_string()),
        };
        let _ = std::fs::remove_dir_all(&dir);
        if let Err(e) = &res {
            log(&format!("bench-settings: {} failed: {e}", st.name));
        }
        measured.push((st, s, res));
    }
    let _ = std::fs::remove_dir_all(&work);
    let unpack = |p: &Vec<f64>| {
        let n = p.len() / 3;
        (p[..n].to_vec(), p[n..2 * n].to_vec(), p[2 * n..].to_vec())
    };
    let reference = measured
        .first()
        .and_then(|m| m.2.as_ref().ok())
        .ok_or("the reference run failed")?;
    let mut rows = Vec::new();
    for (st, s, res) in &measured {
        let against = st
            .against
            .and_then(|name| measured.iter().find(|m| m.0.name == name))
            .and_then(|m| m.2.as_ref().ok())
            .unwrap_or(reference);
        let (rt, rh, rw) = unpack(&against.2);
        let (ref_w, ref_h) = (period_means(&rt, &rw), period_means(&rt, &rh));
        let ref_m = against.1.spreading.first.map(|f| f.exponent);
        let ref_n = against.1.spreading.second.map(|f| f.exponent);
        let ref_mu = against.1.mu_plateau.map(|p| p.mean);
        let mut row = Row {
            name: st.name.into(),
            what: st.what.into(),
            dt: s.solver.dt,
            substeps: s.solver.substeps,
            wall_s_per_period: f64::NAN,
            wall_s_per_time_unit: f64::NAN,
            us_per_grain_step: f64::NAN,
            max_overlap_grain: f64::NAN,
            max_overlap_plate: f64::NAN,
            steady_overlap_grain: f64::NAN,
            steady_overlap_plate: f64::NAN,
            w_end: f64::NAN,
            h_end: f64::NAN,
            m: None,
            n: None,
            mu_plateau: None,
            err_w: None,
            err_h: None,
            err_m: None,
            err_n: None,
            err_mu: None,
            error: None,
        };
        match res {
            Ok((sum, rep, packed)) => {
                let (t, h, w) = unpack(packed);
                row.wall_s_per_period = sum.run_wall_s / sum.periods_done.max(1e-9);
                row.us_per_grain_step = sum.us_per_grain_step;
                row.wall_s_per_time_unit = sum.run_wall_s / (sum.steps.max(1) as f64 * s.solver.dt);
                row.max_overlap_grain = sum.max_overlap.grain_grain.overlap;
                row.max_overlap_plate = sum.max_overlap.grain_plate.overlap;
                let steady = &sum.max_overlap_after_first_period;
                row.steady_overlap_grain = steady.grain_grain.overlap;
                row.steady_overlap_plate = steady.grain_plate.overlap;
                row.w_end = sum.end.width;
                row.h_end = sum.end.height;
                row.m = rep.spreading.first.map(|f| f.exponent);
                row.n = rep.spreading.second.map(|f| f.exponent);
                row.mu_plateau = rep.mu_plateau.map(|p| p.mean);
                row.err_w = max_rel(&period_means(&t, &w), &ref_w);
                row.err_h = max_rel(&period_means(&t, &h), &ref_h);
                row.err_m = row.m.zip(ref_m).map(|(a, b)| (a - b).abs());
                row.err_n = row.n.zip(ref_n).map(|(a, b)| (a - b).abs());
                row.err_mu = row.mu_plateau.zip(ref_mu).map(|(a, b)| ((a - b) / b).abs());
                row.error = sum.error.clone();
            }
            Err(e) => row.error = Some(e.clone()),
        }
        rows.push(row);
    }
    let wall = wall0.elapsed().as_secs_f64();
    let (dir, stem) = table_parts(table, "settings_sweep");
    let markdown = render(base, &rows, wall, reference.0.n_grains, what, &stem);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = Vec::new();
    let put = |p: PathBuf, text: &str| {
        AtomicFile::write_all(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))
    };
    files.push(put(dir.join(format!("{stem}.md")), &markdown)?);
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "base": base.name, "periods": base.duration_periods, "wall_s": wall, "rows": rows,
    }))
    .map_err(|e| e.to_string())?;
    files.push(put(dir.join(format!("{stem}.json")), &json)?);
    let fig = Figure {
        title: format!("{what}: error in W(t) against cost"),
        x_label: "wall time per simulated period (s, this machine)".into(),
        y_label: "max relative deviation of W(t) from the reference".into(),
        log_x: true,
        log_y: true,
        series: rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.name != "reference")
            .filter_map(|(k, r)| {
                let e = r.err_w?.max(1e-4);
                r.wall_s_per_period.is_finite().then(|| {
                    Series::new(
                        r.name.clone(),
                        vec![(r.wall_s_per_period, e)],
                        Mark::Points,
                        k,
                    )
                })
            })
            .collect(),
    };
    files.extend(
        fig.save(&dir, &stem)
            .map_err(|e| format!("{}: {e}", dir.display()))?,
    );
    Ok(Sweep {
        rows,
        markdown,
        files,
    })
}

fn f3(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

fn pct(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.1} %", 100.0 * v))
}

fn render(base: &Scenario, rows: &[Row], wall: f64, n: usize, what: &str, stem: &str) -> String {
    let der = crate::scenario::Derived::of(base);
    let a = &base.analysis;
    let mut md = format!(
        "# {what}\n\nGenerated by `grainspread {}` \
         (`src/bench/settings_bench.rs`) from `{}`: {n} grains, lambda {}, Gamma = {:.2}, \
         {} periods (T = {:.2}), box {} x {} d. Every setting starts from the reference's settled \
         heap and changes one factor of the reference (dt {}, {} substeps, hook {:?}, {:?}, y {:?}). \
         Errors against the reference: W and H as the largest relative deviation of their period \
         means over the run; m and n are the exponents of W - W(t0) over this short run's regimes \
         (t0 = {} T, break at (t - t0)/T = {}), absolute; mu is the plateau (last {} T), relative. \
         The noise floor is the reference itself from a heap with velocities perturbed by 1e-4: \
         errors at or below it are not resolved. Wall times on this 2-core machine, shared with \
         other work unless said; whole sweep {wall:.0} s.\n\n",
        if stem == "settings_sweep" { "bench-settings" } else { "bench-scale --levers" },
        base.name,
        match base.plate {
            crate::scenario::Plate::Smooth => 0.0,
            crate::scenario::Plate::Bumpy { lambda } => lambda,
        },
        der.gamma,
        base.duration_periods,
        der.period,
        base.domain.lx,
        base.domain.ly,
        base.solver.dt,
        base.solver.substeps,
        base.solver.hook_mode,
        base.drive.method,
        base.domain.y_boundary,
        a.t0_periods,
        a.break_periods,
        a.window_periods,
    );
    md.push_str(
        "| setting | dt | substeps | wall s / period | wall s / time unit | us / grain-step | max overlap g/g, g/p (d) | after T: g/g, g/p (d) | W(end) | H(end) | m | n | mu plateau | err W | err H | err m | err n | err mu | error |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.4}, {:.4} | {:.4}, {:.4} | {:.1} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            r.dt,
            r.substeps,
            r.wall_s_per_period,
            r.wall_s_per_time_unit,
            r.us_per_grain_step,
            r.max_overlap_grain,
            r.max_overlap_plate,
            r.steady_overlap_grain,
            r.steady_overlap_plate,
            r.w_end,
            r.h_end,
            f3(r.m),
            f3(r.n),
            f3(r.mu_plateau),
            pct(r.err_w),
            pct(r.err_h),
            f3(r.err_m),
            f3(r.err_n),
            pct(r.err_mu),
            r.error.as_deref().unwrap_or("-")
        );
    }
    md.push('\n');
    for r in rows {
        let _ = writeln!(md, "- **{}**: {}", r.name, r.what);
    }
    let _ = writeln!(md, "\n![error against cost]({stem}.svg)");
    md
}
