//! `grainspread validate`: runs a tier's scenarios (`validation/<tier>/*.ron`), analyses them and
//! holds the results against the study's findings (`validation/reference/study.ron`): one table
//! (finding, study, grainspread, tolerance, pass/fail), a Markdown report and JSON. A check that
//! cannot be evaluated fails.

use crate::analysis::analyzer::Report;
use crate::analysis::spreading::{interpolate, period_means};
use crate::output::atomic_file::AtomicFile;
use crate::pipeline::run::{run, RunOptions};
use crate::scenario::{self, Scenario};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One row of the study's exponent table.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ExponentRow {
    pub gamma: f64,
    pub m: f64,
    pub n: f64,
}

/// Tolerances of a tier.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tolerances {
    /// |m - m_study| and |n - n_study| bound; None: only `exponent_range` is checked.
    pub exponent_tolerance: Option<f64>,
    pub exponent_range: (f64, f64),
    /// W(end) / W(0) at least this.
    pub min_spreading: f64,
    /// Shape index at 3 T at least this (+1 parabola, -1 triangle).
    pub parabolic_index_at_3t: f64,
}

/// `validation/reference/study.ron`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reference {
    pub exponents_lambda_1: Vec<ExponentRow>,
    pub mu_p: f64,
    pub tiers: BTreeMap<String, Tolerances>,
}

/// One check: a finding of the study against what grainspread gives.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub finding: String,
    pub study: String,
    pub grainspread: String,
    pub tolerance: String,
    pub pass: bool,
}

/// The checks as a Markdown table; `against` heads the column of the values held against.
pub fn checks_table(checks: &[Check], against: &str) -> String {
    let mut table = format!(
        "| finding | {against} | grainspread | tolerance | result |\n|---|---|---|---|---|\n"
    );
    for c in checks {
        let _ = writeln!(
            table,
            "| {} | {} | {} | {} | {} |",
            c.finding,
            c.study,
            c.grainspread,
            c.tolerance,
            if c.pass { "pass" } else { "FAIL" }
        );
    }
    table
}

fn check(
    finding: String,
    study: &str,
    value: Option<f64>,
    tolerance: String,
    ok: impl Fn(f64) -> bool,
) -> Check {
    Check {
        finding,
        study: study.to_string(),
        grainspread: value.map_or("could not be measured".into(), |v| format!("{v:.3}")),
        tolerance,
        pass: value.is_some_and(ok),
    }
}

/// The checks of one run.
pub fn run_checks(r: &Report, reference: &Reference, tol: &Tolerances) -> Vec<Check> {
    let name = format!("{} (Gamma {:.2}, lambda {})", r.name, r.gamma, r.lambda);
    let (lo, hi) = tol.exponent_range;
    let row = reference
        .exponents_lambda_1
        .iter()
        .find(|e| (e.gamma - r.gamma).abs() < 0.015 && (r.lambda - 1.0).abs() < 1e-9);
    let mut out = Vec::new();
    let (w0, w1) = (r.first.map(|f| f.width), r.last.map(|f| f.width));
    out.push(check(
        format!("{name}: the droplet spreads, W(end)/W(0)"),
        "W grows",
        w0.zip(w1).map(|(a, b)| b / a),
        format!(">= {}", tol.min_spreading),
        |v| v >= tol.min_spreading,
    ));
    out.push(check(
        format!("{name}: H falls, H(end)/H(0)"),
        "H falls",
        r.first.zip(r.last).map(|(a, b)| b.height / a.height),
        "< 1".into(),
        |v| v < 1.0,
    ));
    for (label, fit, study) in [
        ("m (first regime)", r.spreading.first, row.map(|e| e.m)),
        ("n (second regime)", r.spreading.second, row.map(|e| e.n)),
    ] {
        let v = fit.map(|f| f.exponent);
        match (tol.exponent_tolerance, study) {
            (Some(t), Some(s)) => out.push(check(
                format!("{name}: exponent {label}"),
                &format!("{s:.2}"),
                v,
                format!("+/- {t}"),
                |v| (v - s).abs() <= t,
            )),
            _ => out.push(check(
                format!("{name}: exponent {label}"),
                &study.map_or("0.61-0.82 / 0.34-0.48".into(), |s| format!("{s:.2}")),
                v,
                format!("in [{lo}, {hi}]"),
                |v| (lo..=hi).contains(&v),
            )),
        }
    }
    out.push(check(
        format!("{name}: two regimes, (m - n) / sigma(m - n)"),
        "m > n (superdiffusive, then subdiffusive)",
        // A single regime gives m - n = 0 within the fits' errors: the difference must be
        // resolved, not just positive.
        r.spreading.first.zip(r.spreading.second).map(|(a, b)| {
            (a.exponent - b.exponent) / (a.exponent_err.powi(2) + b.exponent_err.powi(2)).sqrt()
        }),
        "> 2".into(),
        |v| v > 2.0,
    ));
    out.push(check(
        format!("{name}: W^3 - W(t0)^3 not linear, |p - 1|"),
        "not linear",
        r.spreading.cube_exponent.map(|p| (p.exponent - 1.0).abs()),
        "> 0.1".into(),
        |v| v > 0.1,
    ));
    out.push(check(
        format!("{name}: basal friction below mu_p, max mu above the cut plane for t >= t0 + 2 T"),
        &format!("< {}", reference.mu_p),
        r.mu_max_regimes,
        format!("< {}", reference.mu_p),
        |v| v < reference.mu_p,
    ));
    out.push(check(
        format!(
            "{name}: mu_plate, the plate's force on all grains (bottom layer's inertia included), \
             max for t >= t0 + 2 T (reported)"
        ),
        "not measured",
        r.mu_plate_max_regimes,
        "reported".into(),
        |_| true,
    ));
    // "Does not fall": where mu starts the regimes already at its plateau (large Gamma), the
    // difference is noise, so it may be below 0 by up to twice the plateau's own scatter.
    let scatter = r.mu_plateau.map_or(0.0, |p| 2.0 * p.std);
    out.push(check(
        format!("{name}: mu rises then plateaus, plateau - mu(t0 + 2 T)"),
        "rises, then plateau",
        r.mu_plateau
            .zip(r.first_mu_regimes)
            .map(|(p, f)| p.mean - f),
        format!(">= -2 sd of the plateau (-{scatter:.3})"),
        move |v| v >= -scatter,
    ));
    out.push(check(
        format!("{name}: profile near a parabola at 3 T, shape index"),
        "parabolic",
        r.shape_at_3t.map(|s| s.1.shape_index),
        format!(">= {}", tol.parabolic_index_at_3t),
        |v| v >= tol.parabolic_index_at_3t,
    ));
    out.push(check(
        format!("{name}: triangular later, index(end) - index(3 T)"),
        "more triangular",
        r.shape_last
            .zip(r.shape_at_3t)
            .map(|(a, b)| a.1.shape_index - b.1.shape_index),
        "< 0".into(),
        |v| v < 0.0,
    ));
    out.push(check(
        format!("{name}: phi plateau, std of phi"),
        "nearly constant",
        r.phi_plateau.map(|p| p.std),
        "< 0.02".into(),
        |v| v < 0.02,
    ));
    out
}

/// The T/8 series of one run that the checks across runs use (from its `series.csv`).
#[derive(Debug, Clone, Default)]
pub struct RunSeries {
    pub t_over_period: Vec<f64>,
    pub height: Vec<f64>,
    pub width: Vec<f64>,
    pub phi: Vec<f64>,
}

impl RunSeries {
    /// Reads columns `t_over_T`, `H`, `W`, `phi` (rows without phi keep NaN there).
    pub fn read(path: &Path) -> Result<RunSeries, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |name: &str| {
            head.iter()
                .position(|h| *h == name)
                .ok_or(format!("{}: no column `{name}`", path.display()))
        };
        let (ct, ch, cw, cp) = (col("t_over_T")?, col("H")?, col("W")?, col("phi")?);
        let mut s = RunSeries::default();
        for l in lines {
            let c: Vec<&str> = l.split(',').collect();
            let get = |k: usize| c.get(k).and_then(|v| v.parse::<f64>().ok());
            if let (Some(t), Some(h), Some(w)) = (get(ct), get(ch), get(cw)) {
                s.t_over_period.push(t);
                s.height.push(h);
                s.width.push(w);
                s.phi.push(get(cp).unwrap_or(f64::NAN));
            }
        }
        Ok(s)
    }

    fn means(&self, v: &[f64]) -> (Vec<f64>, Vec<f64>) {
        period_means(&self.t_over_period, v).into_iter().unzip()
    }
}

type Run = (Report, RunSeries);

/// Largest relative spread (max - min) / min across runs of the period means of `v` for the
/// periods ending at t/T = 1 ..= 5.
fn collapse(runs: &[&Run], v: impl Fn(&RunSeries) -> &Vec<f64>) -> Option<f64> {
    let mut spread: Option<f64> = None;
    for k in 1..=5 {
        let at = k as f64 - 0.5;
        let vals: Vec<f64> = runs
            .iter()
            .filter_map(|r| {
                let (t, m) = r.1.means(v(&r.1));
                (t.last().copied().unwrap_or(0.0) >= at - 1e-9)
                    .then(|| interpolate(&t, &m, at))
                    .flatten()
            })
            .collect();
        if vals.len() < runs.len() {
            return None;
        }
        let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        spread = Some(spread.unwrap_or(0.0).max((hi - lo) / lo));
    }
    spread
}

/// W gain W(t0 + 16 T) - W(t0) on the period means (None if the run is shorter).
fn gain(r: &Run) -> Option<f64> {
    let (t, w) = r.1.means(&r.1.width);
    let reg = r.0.spreading.regimes;
    let end = reg.t0_periods + reg.break_periods;
    (t.last().copied().unwrap_or(0.0) >= end - 0.5)
        .then(|| interpolate(&t, &w, end).map(|v| v - r.0.spreading.w0))
        .flatten()
}

/// Least successive difference of `f` over `runs` (in their order); None if any is missing.
fn least_step(runs: &[&Run], f: impl Fn(&Run) -> Option<f64>) -> Option<f64> {
    let v: Option<Vec<f64>> = runs.iter().map(|r| f(r)).collect();
    let v = v?;
    (v.len() >= 2).then(|| {
        v.windows(2)
            .map(|p| p[1] - p[0])
            .fold(f64::INFINITY, f64::min)
    })
}

/// Decompaction during the transient: phi(0) - phi over the period ending at 5 T.
fn decompaction(r: &Run) -> Option<f64> {
    let (t, p) = r.1.means(&r.1.phi);
    let phi0 = r.1.phi.first().copied().filter(|v| v.is_finite())?;
    let k = t.iter().position(|&x| (x - 4.5).abs() < 1e-6)?;
    p[k].is_finite().then(|| phi0 - p[k])
}

/// Checks across runs: on the lambda = 1 plate the collapse of W and H for t <= 5 T, faster
/// spreading at larger Gamma (below 4), decompaction growing with Gamma; across plates at one
/// Gamma, less bumpy plates spreading faster; per plate with 3 Gamma or more, mu(I) and phi(I)
/// fitted (phi decreasing). A check whose runs are missing fails as "could not be measured".
pub fn across_checks(runs: &[Run]) -> Vec<Check> {
    let mut out = Vec::new();
    let mut by_gamma: Vec<&Run> = runs
        .iter()
        .filter(|r| (r.0.lambda - 1.0).abs() < 1e-9)
        .collect();
    by_gamma.sort_by(|a, b| a.0.gamma.total_cmp(&b.0.gamma));
    if by_gamma.len() >= 2 {
        for (what, v) in [
            ("W(t)", collapse(&by_gamma, |s| &s.width)),
            ("H(t)", collapse(&by_gamma, |s| &s.height)),
        ] {
            out.push(check(
                format!("lambda 1: {what} collapses across Gamma for t <= 5 T, max relative spread of period means"),
                "one curve",
                v,
                "< 0.15".into(),
                |v| v < 0.15,
            ));
        }
        let below: Vec<&Run> = by_gamma
            .iter()
            .copied()
            .filter(|r| r.0.gamma < 4.0)
            .collect();
        out.push(check(
            "lambda 1: faster spreading at larger Gamma (< 4), least gain difference at t0 + 16 T (d)"
                .into(),
            "W gain grows with Gamma",
            least_step(&below, gain),
            "> 0".into(),
            |v| v > 0.0,
        ));
        out.push(check(
            "lambda 1: decompaction in the transient grows with Gamma, least difference of phi(0) - phi(5 T)"
                .into(),
            "decompaction growing with Gamma",
            least_step(&by_gamma, decompaction),
            "> 0".into(),
            |v| v > 0.0,
        ));
    }
    // Less bumpy plates spread faster: runs at one Gamma on several plates, by lambda.
    let mut gammas: Vec<f64> = runs.iter().map(|r| r.0.gamma).collect();
    gammas.sort_by(f64::total_cmp);
    gammas.dedup_by(|a, b| (*a - *b).abs() < 0.015);
    for g in gammas {
        let mut plates: Vec<&Run> = runs
            .iter()
            .filter(|r| (r.0.gamma - g).abs() < 0.015)
            .collect();
        if plates.len() < 2 {
            continue;
        }
        plates.sort_by(|a, b| b.0.lambda.total_cmp(&a.0.lambda));
        out.push(check(
            format!("Gamma {g:.2}: less bumpy plates spread faster, least gain difference at t0 + 16 T (d), lambda descending"),
            "faster on less bumpy plates",
            least_step(&plates, gain),
            "> 0".into(),
            |v| v > 0.0,
        ));
    }
    // mu(I) and phi(I) per plate (second-regime plateaus).
    let mut lambdas: Vec<f64> = runs.iter().map(|r| r.0.lambda).collect();
    lambdas.sort_by(f64::total_cmp);
    lambdas.dedup();
    for l in lambdas {
        let on: Vec<&Run> = runs.iter().filter(|r| r.0.lambda == l).collect();
        if on.len() < 3 {
            continue;
        }
        let fit = |v: fn(&Report) -> Option<f64>| {
            let (x, y): (Vec<f64>, Vec<f64>) = on
                .iter()
                .filter_map(|r| v(&r.0).map(|y| (r.0.inertial_number, y)))
                .unzip();
            (x.len() == on.len())
                .then(|| crate::analysis::fit::line(&x, &y))
                .flatten()
        };
        let mu = fit(|r| r.mu_plateau.map(|p| p.mean));
        let phi = fit(|r| r.phi_plateau.map(|p| p.mean));
        out.push(Check {
            finding: format!("lambda {l}: mu(I) = mu_0 + a I in the second regime (reported)"),
            study: "linear, coefficients depend on the plate".into(),
            grainspread: mu.map_or("could not be measured".into(), |f| {
                format!(
                    "mu_0 = {:.3} +/- {:.3}, a = {:.3} +/- {:.3}, R^2 = {:.2}",
                    f.intercept, f.intercept_err, f.slope, f.slope_err, f.r2
                )
            }),
            tolerance: "fitted".into(),
            pass: mu.is_some(),
        });
        out.push(check(
            format!("lambda {l}: phi(I) = phi_0 - b I decreasing, b"),
            "b > 0",
            phi.map(|f| -f.slope),
            "> 0".into(),
            |v| v > 0.0,
        ));
        if let Some(f) = phi {
            out.push(Check {
                finding: format!("lambda {l}: phi(I) fit (reported)"),
                study: "linear, coefficients depend on the plate".into(),
                grainspread: format!(
                    "phi_0 = {:.3} +/- {:.3}, b = {:.3} +/- {:.3}, R^2 = {:.2}",
                    f.intercept, f.intercept_err, -f.slope, f.slope_err, f.r2
                ),
                tolerance: "fitted".into(),
                pass: true,
            });
        }
    }
    out
}

/// What `validate` produced.
pub struct Validation {
    pub checks: Vec<Check>,
    pub table: String,
    pub files: Vec<PathBuf>,
    pub wall_s: f64,
}

/// The runs of a tier that settle the same generated heap (same grains, box, plate, contacts,
/// solver and settling: the runs at other Gamma) settle it once: the first writes it to
/// `<out>/heaps/settled-<key>.heap.json` and every run starts from that file (`start:
/// HeapFile`, so each log names the heap it started from). Other starts are left as they are.
fn shared_start(
    s: &Scenario,
    out: &Path,
    heaps: &mut BTreeMap<String, PathBuf>,
    log: &mut impl FnMut(&str),
) -> Result<(Scenario, Vec<PathBuf>), String> {
    if s.start != scenario::Start::Generated {
        return Ok((s.clone(), vec![]));
    }
    let key = crate::io::heap_file::settled_heap_key(s);
    let mut files = Vec::new();
    let path = match heaps.get(&key) {
        Some(p) => p.clone(),
        None => {
            let p = out.join("heaps").join(format!("settled-{key}.heap.json"));
            log(&format!(
                "validate: settling the heap once for the runs that share it -> {}",
                p.display()
            ));
            let heap = crate::bench::settings_bench::settled_heap(s)?;
            std::fs::create_dir_all(out.join("heaps"))
                .map_err(|e| format!("{}: {e}", p.display()))?;
            files.push(
                AtomicFile::write_all(&p, heap.to_json().as_bytes())
                    .map_err(|e| format!("{}: {e}", p.display()))?,
            );
            heaps.insert(key, p.clone());
            p
        }
    };
    let mut s = s.clone();
    s.start = scenario::Start::HeapFile(path.display().to_string());
    Ok((s, files))
}

/// Loads the reference data.
pub fn load_reference(path: &Path) -> Result<Reference, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    ron::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// How one scenario of a tier is had: its existing log analysed again (`--reuse`), a run from
/// this start (with the files its start wrote), or a failure before it could run.
enum Task {
    Reuse(PathBuf),
    Run(Box<Scenario>, Vec<PathBuf>),
    Failed(String),
}

/// Runs the tier `tier` from `root` (the `validation/` folder) into `out`, `jobs` runs at a
/// time (each then on one thread; see `jobs.rs`).
pub fn validate(
    root: &Path,
    tier: &str,
    out: &Path,
    progress: bool,
    reuse: bool,
    jobs: usize,
    mut log: impl FnMut(&str) + Send,
) -> Result<Validation, String> {
    if tier == "peer" {
        return crate::validation::peer::validate(root, out, progress, reuse, log);
    }
    let t0 = std::time::Instant::now();
    let reference = load_reference(&root.join("reference/study.ron"))?;
    let tol = reference
        .tiers
        .get(tier)
        .ok_or(format!(
            "no tier `{tier}` in the reference (known: {:?})",
            reference.tiers.keys()
        ))?
        .clone();
    let dir = root.join(tier);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: no scenarios (*.ron)", dir.display()));
    }
    let scenarios: Vec<(Scenario, String)> = files
        .iter()
        .map(|p| scenario::load_file(p).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let mut checks = Vec::new();
    let mut runs = Vec::new();
    let mut written = Vec::new();
    let mut reused: Vec<String> = Vec::new();
    let mut heaps: BTreeMap<String, PathBuf> = BTreeMap::new();
    // What each scenario needs, decided in order (the shared heap is settled here, once; with
    // jobs > 1 on one thread too, so that the runs start from the one-thread heap).
    let mut decide = || {
        let mut tasks = Vec::new();
        for (s, _) in &scenarios {
            let mcap = out.join(format!("{}.mcap", s.name));
            tasks.push(if reuse && mcap.exists() {
                reused.push(s.name.clone());
                Task::Reuse(mcap)
            } else {
                match shared_start(s, out, &mut heaps, &mut log) {
                    Ok((s, files)) => Task::Run(Box::new(s), files),
                    Err(e) => Task::Failed(e),
                }
            });
        }
        tasks
    };
    let tasks: Vec<Task> = if jobs > 1 {
        crate::pipeline::jobs::on_one_thread(decide)
    } else {
        decide()
    };
    let n = scenarios.len();
    let log = Mutex::new(log);
    let say = |m: &str| {
        if let Ok(mut log) = log.lock() {
            (*log)(m)
        }
    };
    // Side by side, each run's progress bar would overwrite the others': one line per run instead.
    let progress = progress && jobs <= 1;
    let results = crate::pipeline::jobs::run_each(n, jobs, |k| {
        let (s, text) = (&scenarios[k].0, &scenarios[k].1);
        let t_run = std::time::Instant::now();
        let result = match &tasks[k] {
            Task::Reuse(mcap) => {
                say(&format!(
                    "validate {tier}: run {}/{n}: {}: analysing the existing {}",
                    k + 1,
                    s.name,
                    mcap.display()
                ));
                crate::pipeline::analyze::analyze_log(
                    mcap,
                    &out.join(format!("{}.analysis", s.name)),
                    |_| {},
                )
                .map(|(_, files)| files)
                .map_err(|e| e.to_string())
            }
            Task::Failed(e) => Err(e.clone()),
            Task::Run(started, files) => {
                say(&format!("validate {tier}: run {}/{n}: {}", k + 1, s.name));
                let opts = RunOptions {
                    out_dir: out.to_path_buf(),
                    progress,
                    interrupt: Default::default(),
                    checkpoints: None,
                };
                run(started, text, &opts)
                    .map(|summary| {
                        files
                            .iter()
                            .cloned()
                            .chain(summary.files.iter().map(PathBuf::from))
                            .collect()
                    })
                    .map_err(|e| e.to_string())
            }
        };
        if jobs > 1 {
            say(&format!(
                "validate {tier}: run {}/{n}: {} ended after {:.0} s",
                k + 1,
                s.name,
                t_run.elapsed().as_secs_f64()
            ));
        }
        result
    });
    for ((s, _), result) in scenarios.iter().zip(results) {
        match result {
            Ok(files) => {
                written.extend(files);
                let json = out.join(format!("{}.analysis/analysis.json", s.name));
                let series = out.join(format!("{}.analysis/series.csv", s.name));
                let report: Result<Report, String> = std::fs::read_to_string(&json)
                    .map_err(|e| e.to_string())
                    .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()));
                let w = RunSeries::read(&series);
                match report.and_then(|r| w.map(|w| (r, w))) {
                    Ok((r, w)) => {
                        checks.extend(run_checks(&r, &reference, &tol));
                        runs.push((r, w));
                    }
                    Err(e) => checks.push(Check {
                        finding: format!("{}: analysis", s.name),
                        study: "-".into(),
                        grainspread: format!("no analysis: {e}"),
                        tolerance: "-".into(),
                        pass: false,
                    }),
                }
            }
            Err(e) => checks.push(Check {
                finding: format!("{}: run", s.name),
                study: "-".into(),
                grainspread: format!("run failed: {e}"),
                tolerance: "-".into(),
                pass: false,
            }),
        }
    }
    checks.extend(across_checks(&runs));
    let wall_s = t0.elapsed().as_secs_f64();
    let table = checks_table(&checks, "study");
    let passed = checks.iter().filter(|c| c.pass).count();
    let mut md = format!(
        "# grainspread validation, tier `{tier}`\n\n{passed} of {} checks pass; wall time {wall_s:.0} s \
         on this machine. Scenarios: `validation/{tier}/`; reference: `validation/reference/study.ron`.\n\n{table}\n",
        checks.len()
    );
    if !reused.is_empty() {
        let _ = writeln!(
            md,
            "Analysed from existing logs in the output folder (`--reuse`, not run now): {}.\n",
            reused.join(", ")
        );
    }
    for (r, _) in &runs {
        let _ = writeln!(
            md,
            "## {} (Gamma {:.2}, lambda {})\n",
            r.name, r.gamma, r.lambda
        );
        for fig in [
            "height_width",
            "spreading_loglog",
            "normalised_profiles",
            "basal_friction",
            "packing_fraction",
        ] {
            let _ = writeln!(md, "![{fig}]({}.analysis/{fig}.svg)", r.name);
        }
        md.push('\n');
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let put = |name: &str, text: &str| {
        AtomicFile::write_all(&out.join(name), text.as_bytes())
            .map_err(|e| format!("{}: {e}", out.join(name).display()))
    };
    written.push(put("validation.md", &md)?);
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "tier": tier, "wall_s": wall_s, "checks": checks, "passed": passed, "reused": reused,
    }))
    .map_err(|e| e.to_string())?;
    written.push(put("validation.json", &json)?);
    Ok(Validation {
        checks,
        table,
        files: written,
        wall_s,
    })
}
