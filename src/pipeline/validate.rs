//! `grainspread validate`: runs a tier's scenarios (`validation/<tier>/*.ron`), analyses them and
//! holds the results against the study's findings (`validation/reference/study.ron`): one table
//! (finding, study, grainspread, tolerance, pass/fail), a Markdown report and JSON. A check that
//! cannot be evaluated fails.

use super::run::{run, RunOptions};
use crate::analysis::analyzer::Report;
use crate::analysis::spreading::interpolate;
use crate::output::atomic_file::AtomicFile;
use crate::scenario::{self, Scenario};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
        format!("{name}: two regimes, m - n"),
        "m > n (superdiffusive, then subdiffusive)",
        r.spreading
            .first
            .zip(r.spreading.second)
            .map(|(a, b)| a.exponent - b.exponent),
        "> 0".into(),
        |v| v > 0.0,
    ));
    out.push(check(
        format!("{name}: W^3 - W(t0)^3 not linear, |p - 1|"),
        "not linear",
        r.spreading.cube_exponent.map(|p| (p.exponent - 1.0).abs()),
        "> 0.1".into(),
        |v| v > 0.1,
    ));
    out.push(check(
        format!("{name}: basal friction below mu_p, max mu"),
        &format!("< {}", reference.mu_p),
        r.mu_max,
        format!("< {}", reference.mu_p),
        |v| v < reference.mu_p,
    ));
    out.push(check(
        format!("{name}: mu rises then plateaus, plateau - first mu"),
        "rises, then plateau",
        r.mu_plateau.zip(r.first_mu).map(|(p, f)| p.mean - f),
        ">= 0".into(),
        |v| v >= 0.0,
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

/// Checks across the runs of one plate: collapse for t <= 5 T, faster at larger Gamma.
pub fn across_checks(runs: &[(Report, Vec<(f64, f64)>)]) -> Vec<Check> {
    let mut out = Vec::new();
    let mut by_gamma: Vec<&(Report, Vec<(f64, f64)>)> = runs
        .iter()
        .filter(|r| (r.0.lambda - 1.0).abs() < 1e-9)
        .collect();
    by_gamma.sort_by(|a, b| a.0.gamma.total_cmp(&b.0.gamma));
    if by_gamma.len() < 2 {
        return out;
    }
    // Collapse: largest relative spread of W(t/T) across Gamma for t <= 5 T.
    let mut spread: f64 = 0.0;
    for k in 1..=40 {
        let t = k as f64 / 8.0;
        let w: Vec<f64> = by_gamma
            .iter()
            .filter_map(|r| {
                let (x, y): (Vec<f64>, Vec<f64>) = r.1.iter().cloned().unzip();
                interpolate(&x, &y, t)
            })
            .collect();
        let (a, b) = (
            w.iter().cloned().fold(f64::INFINITY, f64::min),
            w.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
        spread = spread.max((b - a) / a);
    }
    out.push(check(
        "lambda 1: W(t) collapses across Gamma for t <= 5 T, max relative spread".into(),
        "one curve",
        Some(spread),
        "< 0.15".into(),
        |v| v < 0.15,
    ));
    // Faster at larger Gamma (below the saturation at 4.39 and 6.32): W gain at t0 + 16 T.
    let gain = |r: &(Report, Vec<(f64, f64)>)| {
        let (x, y): (Vec<f64>, Vec<f64>) = r.1.iter().cloned().unzip();
        let t0 = r.0.spreading.regimes.t0_periods;
        let end = t0 + r.0.spreading.regimes.break_periods;
        let last = x.last().copied().unwrap_or(0.0);
        (last >= end).then(|| interpolate(&x, &y, end).unwrap_or(0.0) - r.0.spreading.w0)
    };
    let below: Vec<_> = by_gamma.iter().filter(|r| r.0.gamma < 4.0).collect();
    let ordered = below
        .windows(2)
        .map(|p| gain(p[0]).zip(gain(p[1])).map(|(a, b)| b - a))
        .collect::<Option<Vec<f64>>>()
        .map(|d| d.into_iter().fold(f64::INFINITY, f64::min));
    out.push(check(
        "lambda 1: faster spreading at larger Gamma (< 4), least gain difference at t0 + 16 T (d)"
            .into(),
        "W gain grows with Gamma",
        ordered,
        "> 0".into(),
        |v| v > 0.0,
    ));
    out
}

/// What `validate` produced.
pub struct Validation {
    pub checks: Vec<Check>,
    pub table: String,
    pub files: Vec<PathBuf>,
    pub wall_s: f64,
}

/// Loads the reference data.
pub fn load_reference(path: &Path) -> Result<Reference, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    ron::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Runs the tier `tier` from `root` (the `validation/` folder) into `out`.
pub fn validate(
    root: &Path,
    tier: &str,
    out: &Path,
    progress: bool,
    mut log: impl FnMut(&str),
) -> Result<Validation, String> {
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
    for (k, (s, text)) in scenarios.iter().enumerate() {
        log(&format!(
            "validate {tier}: run {}/{}: {}",
            k + 1,
            scenarios.len(),
            s.name
        ));
        let opts = RunOptions {
            out_dir: out.to_path_buf(),
            progress,
            interrupt: Default::default(),
        };
        match run(s, text, &opts) {
            Ok(summary) => {
                written.extend(summary.files.iter().map(PathBuf::from));
                let json = out.join(format!("{}.analysis/analysis.json", s.name));
                let series = out.join(format!("{}.analysis/series.csv", s.name));
                let report: Result<Report, String> = std::fs::read_to_string(&json)
                    .map_err(|e| e.to_string())
                    .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()));
                let w: Vec<(f64, f64)> = std::fs::read_to_string(&series)
                    .unwrap_or_default()
                    .lines()
                    .skip(1)
                    .filter_map(|l| {
                        let c: Vec<&str> = l.split(',').collect();
                        Some((c.get(1)?.parse().ok()?, c.get(3)?.parse().ok()?))
                    })
                    .collect();
                match report {
                    Ok(r) => {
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
    let mut table = String::from(
        "| finding | study | grainspread | tolerance | result |\n|---|---|---|---|---|\n",
    );
    for c in &checks {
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
    let passed = checks.iter().filter(|c| c.pass).count();
    let mut md = format!(
        "# grainspread validation, tier `{tier}`\n\n{passed} of {} checks pass; wall time {wall_s:.0} s \
         on this machine. Scenarios: `validation/{tier}/`; reference: `validation/reference/study.ron`.\n\n{table}\n",
        checks.len()
    );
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
        "tier": tier, "wall_s": wall_s, "checks": checks, "passed": passed,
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
