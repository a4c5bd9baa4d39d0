//! One check (a finding against grainspread's value), the checks of one run, their Markdown table,
//! and what a validation produced.

use super::reference::{Reference, Tolerances};
use crate::analysis::analyzer::Report;
use crate::analysis::spreading::ExponentBand;
use crate::io::atomic_file::AtomicFile;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One check: a finding of the study against what grainspread gives.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub finding: String,
    pub study: String,
    pub grainspread: String,
    pub tolerance: String,
    /// `Some(pass)` where the value is held against a number or a stated bar; `None` for a row
    /// that only reports a value: it is listed apart and never counted, as a pass or a failure.
    pub pass: Option<bool>,
}

/// How many checks pass, how many are counted (pass or fail), and how many only report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tally {
    pub passed: usize,
    pub counted: usize,
    pub reported: usize,
}

impl Tally {
    pub fn of(checks: &[Check]) -> Tally {
        Tally {
            passed: checks.iter().filter(|c| c.pass == Some(true)).count(),
            counted: checks.iter().filter(|c| c.pass.is_some()).count(),
            reported: checks.iter().filter(|c| c.pass.is_none()).count(),
        }
    }

    /// Every counted check passes (and at least one is counted).
    pub fn all_pass(&self) -> bool {
        self.counted > 0 && self.passed == self.counted
    }
}

impl std::fmt::Display for Tally {
    /// "P of C checks pass" and, where rows only report, "(R rows reported, not counted)".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} of {} checks pass", self.passed, self.counted)?;
        if self.reported > 0 {
            write!(f, " ({} rows reported, not counted)", self.reported)?;
        }
        Ok(())
    }
}

/// The checks as Markdown: the counted ones in one table, the rows that only report a value in a
/// second one after it; `against` heads the column of the values held against.
pub fn checks_table(checks: &[Check], against: &str) -> String {
    let mut table = format!(
        "| finding | {against} | grainspread | tolerance | result |\n|---|---|---|---|---|\n"
    );
    for c in checks.iter().filter(|c| c.pass.is_some()) {
        let _ = writeln!(
            table,
            "| {} | {} | {} | {} | {} |",
            c.finding,
            c.study,
            c.grainspread,
            c.tolerance,
            if c.pass == Some(true) { "pass" } else { "FAIL" }
        );
    }
    let reported: Vec<&Check> = checks.iter().filter(|c| c.pass.is_none()).collect();
    if !reported.is_empty() {
        let _ = write!(
            table,
            "\nReported, not counted as a pass or a failure:\n\n\
             | finding | {against} | grainspread | note |\n|---|---|---|---|\n"
        );
        for c in reported {
            let _ = writeln!(
                table,
                "| {} | {} | {} | {} |",
                c.finding, c.study, c.grainspread, c.tolerance
            );
        }
    }
    table
}

/// A row that only reports `value` (never counted).
pub(super) fn reported(finding: String, study: &str, value: String, note: &str) -> Check {
    Check {
        finding,
        study: study.to_string(),
        grainspread: value,
        tolerance: note.to_string(),
        pass: None,
    }
}

pub(super) fn check(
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
        pass: Some(value.is_some_and(ok)),
    }
}

/// The checks of one run; `band` is the run's exponent band with its other seeds folded in
/// (`spreading::fold_seeds`) and `seeds` how many runs of its scene that band spans (1: the run
/// alone, its own `Report::exponent_band`).
pub fn run_checks(
    r: &Report,
    band: Option<ExponentBand>,
    seeds: usize,
    reference: &Reference,
    tol: &Tolerances,
) -> Vec<Check> {
    let name = format!("{} (Gamma {:.2}, lambda {})", r.name, r.gamma, r.lambda);
    let (lo, hi) = tol.exponent_range;
    // The study's m and n for this run: Table 3.1 on the lambda 1 plate, Table 3.2 at Gamma 1.10
    // on the other plates (m, n and the table's name).
    let row = crate::analysis::study_exponents::at_in(
        &reference.exponents_lambda_1,
        &reference.exponents_gamma_1_10,
        r.gamma,
        r.lambda,
    );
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
    let over = match seeds {
        0 | 1 => String::new(),
        k => format!(" over {k} seeds"),
    };
    for (label, fit, study, band) in [
        (
            "m (first regime)",
            r.spreading.first,
            row.map(|e| e.0),
            band.and_then(|b| b.m),
        ),
        (
            "n (second regime)",
            r.spreading.second,
            row.map(|e| e.1),
            band.and_then(|b| b.n),
        ),
    ] {
        let v = fit.map(|f| f.exponent);
        match (tol.exponent_tolerance, study) {
            // The study's value must lie within max(tolerance, the run's band) of ours.
            (Some(t), Some(s)) => {
                let bar = t.max(band.unwrap_or(0.0));
                out.push(check(
                    format!("{name}: exponent {label}"),
                    &format!("{s:.2} ({})", row.map_or("", |e| e.2)),
                    v,
                    format!(
                        "+/- {bar:.3}: max({t}, band {}{over})",
                        band.map_or("-".into(), |b| format!("{b:.3}"))
                    ),
                    |v| (v - s).abs() <= bar,
                ))
            }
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
    out.push(reported(
        format!(
            "{name}: mu_plate, the plate's force on all grains (bottom layer's inertia included), \
             max for t >= t0 + 2 T"
        ),
        "not measured",
        r.mu_plate_max_regimes
            .map_or("could not be measured".into(), |v| format!("{v:.3}")),
        "the study gives no number",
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
    if let Some(b) = reference.bulk_velocity.filter(|_| tol.bulk_velocity) {
        // Only where the run reached the study's time: a field at that t/T.
        let col = r.velocity_columns.iter().find(|c| {
            (c.t_over_period - b.t_over_period).abs() < 1e-9
                && (c.x_over_half_width - b.x_over_half_width).abs() < 1e-9
        });
        if col.is_some() || r.last.is_some_and(|l| l.t_over_period >= b.t_over_period) {
            let at = format!(
                "at {} T, depth mean at x = {} W/2",
                b.t_over_period, b.x_over_half_width
            );
            // At the study's Gamma and plate: the sign and the magnitude within `factor`;
            // elsewhere the sign only.
            let at_study = (r.gamma - b.gamma).abs() < 0.015 && (r.lambda - b.lambda).abs() < 1e-9;
            let within =
                move |v: f64, s: f64| v * s > 0.0 && (!at_study || (v / s).max(s / v) <= b.factor);
            let bar = |s: f64, sign: &str| {
                if at_study {
                    format!("{sign}, within a factor {} of {s}", b.factor)
                } else {
                    format!(
                        "{sign} (magnitude held only at Gamma {:.2}, lambda {})",
                        b.gamma, b.lambda
                    )
                }
            };
            // Outward relative to the droplet's own drift (its centre-of-mass v_x), which the
            // lab-frame field carries in every node; the lab value is reported beside it.
            out.push(check(
                format!(
                    "{name}: bulk flow outward, v_x - drift {at}{}",
                    col.map_or(String::new(), |c| format!(
                        " (lab v_x {:.3}, drift {:.3})",
                        c.vx, c.drift_vx
                    ))
                ),
                &format!("~{} (outward)", b.vx),
                col.map(|c| c.vx - c.drift_vx),
                bar(b.vx, "> 0"),
                |v| within(v, b.vx),
            ));
            out.push(check(
                format!("{name}: bulk flow sinking, v_z {at}"),
                &format!("~{} (downward)", b.vz),
                col.map(|c| c.vz),
                bar(b.vz, "< 0"),
                |v| within(v, b.vz),
            ));
        }
    }
    out.push(check(
        format!("{name}: phi plateau, std of phi"),
        "nearly constant",
        r.phi_plateau.map(|p| p.std),
        "< 0.02".into(),
        |v| v < 0.02,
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

/// Writes `text` as the validation's file `name` in `out`; the error names the file.
pub fn write_report(out: &Path, name: &str, text: &str) -> Result<PathBuf, String> {
    AtomicFile::write_all(&out.join(name), text.as_bytes())
        .map_err(|e| format!("{}: {e}", out.join(name).display()))
}

impl Validation {
    /// What a validation produced: its JSON `json` written as `validation.json` in `out`, after
    /// the files it wrote before (`files`).
    pub fn with_json(
        out: &Path,
        json: &serde_json::Value,
        checks: Vec<Check>,
        table: String,
        mut files: Vec<PathBuf>,
        wall_s: f64,
    ) -> Result<Validation, String> {
        let text = serde_json::to_string_pretty(json).map_err(|e| e.to_string())?;
        files.push(write_report(out, "validation.json", &text)?);
        Ok(Validation {
            checks,
            table,
            files,
            wall_s,
        })
    }
}
