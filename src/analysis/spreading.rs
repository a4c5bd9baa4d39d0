//! Spreading laws of W(t): the experiment's W^3 law and the study's two power-law regimes.
//!
//! With t0 = 5 T (scenario `analysis.t0_periods`) and tau = (t - t0) / T:
//! - W^3(t) - W^3(t0) against t - t0: a straight line would be the experiment's law; we report
//!   the line's R^2 and the log-log exponent p of W^3 - W^3(t0) (p = 1 if the law holds);
//! - W(t) - W(t0) ~ (t - t0)^m for tau_min <= tau <= tau_break (16) and ~ (t - t0)^n after,
//!   fitted in log-log with one-sigma uncertainties, beside a breakpoint found automatically
//!   (a continuous two-segment fit).

use super::fit::{self, BrokenPowerLaw, LineFit, PowerLaw};
use serde::{Deserialize, Serialize};

/// The fixed regime boundaries, in periods.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Regimes {
    /// t0 / T (study: 5).
    pub t0_periods: f64,
    /// (t - t0) / T where the first regime ends (study: 16).
    pub break_periods: f64,
    /// Smallest (t - t0) / T used in the fits (W - W0 is noise-dominated just after t0).
    pub min_periods: f64,
}

/// Everything fitted to one W(t).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Spreading {
    pub regimes: Regimes,
    /// W(t0), in d.
    pub w0: f64,
    /// Exponent m of the first regime (against (t - t0)/T).
    pub first: Option<PowerLaw>,
    /// Exponent n of the second regime.
    pub second: Option<PowerLaw>,
    /// The automatic breakpoint fit (x in (t - t0)/T).
    pub automatic: Option<BrokenPowerLaw>,
    /// W^3 - W0^3 against t - t0 (in T): straight-line fit.
    pub cube_line: Option<LineFit>,
    /// W^3 - W0^3 against t - t0: log-log exponent (1 if the W^3 law held).
    pub cube_exponent: Option<PowerLaw>,
}

/// Linear interpolation of y(x) at x (x ascending); clamps at the ends.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let k = x.partition_point(|&v| v < at);
    if k == 0 {
        return Some(y[0]);
    }
    if k >= x.len() {
        return Some(y[x.len() - 1]);
    }
    let (x0, x1) = (x[k - 1], x[k]);
    let f = if x1 > x0 { (at - x0) / (x1 - x0) } else { 0.0 };
    Some(y[k - 1] + f * (y[k] - y[k - 1]))
}

/// Period means of a series sampled at times t/T (ascending): the samples with t/T in
/// (k - 1, k], k = 1, 2, ..., as (k - 1/2, mean). The profile of a small droplet sloshes with the
/// drive and W moves by whole profile cells (2 r_max) from one T/8 sample to the next, so single
/// samples (W(t0) above all, which every W - W(t0) depends on) carry noise of several d.
pub fn period_means(t_over_period: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    let last = t_over_period.last().copied().unwrap_or(0.0);
    let eps = 1e-9;
    let mut out = Vec::new();
    let mut k = 1.0;
    while k <= last + eps {
        let s: Vec<f64> = t_over_period
            .iter()
            .zip(v)
            .filter(|(&t, _)| t > k - 1.0 + eps && t <= k + eps)
            .map(|(_, &x)| x)
            .collect();
        if !s.is_empty() {
            out.push((k - 0.5, s.iter().sum::<f64>() / s.len() as f64));
        }
        k += 1.0;
    }
    out
}

/// The spreading fits of a run's W(t), on its period means (see [`period_means`]) when the run
/// spans at least three periods, else on the samples themselves.
pub fn spreading_of_run(t_over_period: &[f64], width: &[f64], r: Regimes) -> Spreading {
    let means = period_means(t_over_period, width);
    if means.len() >= 3 {
        let (t, w): (Vec<f64>, Vec<f64>) = means.into_iter().unzip();
        spreading(&t, &w, r)
    } else {
        spreading(t_over_period, width, r)
    }
}

/// Fits of W at times t/T (ascending).
pub fn spreading(t_over_period: &[f64], width: &[f64], r: Regimes) -> Spreading {
    let w0 = interpolate(t_over_period, width, r.t0_periods).unwrap_or(f64::NAN);
    let mut tau = Vec::new();
    let (mut dw, mut dw3) = (Vec::new(), Vec::new());
    for (&t, &w) in t_over_period.iter().zip(width) {
        let s = t - r.t0_periods;
        if s >= r.min_periods {
            tau.push(s);
            dw.push(w - w0);
            dw3.push(w.powi(3) - w0.powi(3));
        }
    }
    Spreading {
        regimes: r,
        w0,
        first: fit::power_law(&tau, &dw, r.min_periods, r.break_periods),
        second: fit::power_law(&tau, &dw, r.break_periods + 1e-9, f64::INFINITY),
        automatic: fit::broken_power_law(&tau, &dw, 8),
        cube_line: fit::line(&tau, &dw3),
        cube_exponent: fit::power_law(&tau, &dw3, r.min_periods, f64::INFINITY),
    }
}
