//! The checks across a tier's runs: collapse of the period means, the W gain, the decompaction.

use super::checks::{check, reported, Check};
use super::reference::Tolerances;
use crate::analysis::analyzer::Report;
use crate::analysis::spreading::interpolate;
use crate::io::series_csv::RunSeries;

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
pub fn across_checks(runs: &[Run], tol: &Tolerances) -> Vec<Check> {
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
                format!("< {}", tol.collapse_spread),
                |v| v < tol.collapse_spread,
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
        out.push(reported(
            format!("lambda {l}: mu(I) = mu_0 + a I in the second regime"),
            "linear, coefficients depend on the plate",
            mu.map_or("could not be measured".into(), |f| {
                format!(
                    "mu_0 = {:.3} +/- {:.3}, a = {:.3} +/- {:.3}, R^2 = {:.2}",
                    f.intercept, f.intercept_err, f.slope, f.slope_err, f.r2
                )
            }),
            "fitted; the study gives no coefficients",
        ));
        // Decreasing means resolved from zero, not just below it: a fit through scatter gives
        // either sign.
        out.push(check(
            format!("lambda {l}: phi(I) = phi_0 - b I decreasing, b / sigma(b)"),
            "b > 0",
            phi.map(|f| -f.slope / f.slope_err),
            "> 2".into(),
            |v| v > 2.0,
        ));
        if let Some(f) = phi {
            out.push(reported(
                format!("lambda {l}: phi(I) = phi_0 - b I in the second regime"),
                "linear, coefficients depend on the plate",
                format!(
                    "phi_0 = {:.3} +/- {:.3}, b = {:.3} +/- {:.3}, R^2 = {:.2}",
                    f.intercept, f.intercept_err, -f.slope, f.slope_err, f.r2
                ),
                "fitted; the study gives no coefficients",
            ));
        }
    }
    out
}
