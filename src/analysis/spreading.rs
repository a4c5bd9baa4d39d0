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
    let (t, w) = fitted_points(t_over_period, width);
    spreading(&t, &w, r)
}

/// The points a run's fits use: its period means when it spans at least three periods, else its
/// samples themselves.
fn fitted_points(t_over_period: &[f64], width: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let means = period_means(t_over_period, width);
    if means.len() >= 3 {
        means.into_iter().unzip()
    } else {
        (t_over_period.to_vec(), width.to_vec())
    }
}

/// How far m and n move under the choices their fits make: the largest |m' - m| and |n' - n|
/// over the variants (`exponent_band`). A fit error says how well a line fits the points; this
/// says how much the points chosen move the answer.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct ExponentBand {
    /// Largest |m' - m| (None where m is not fitted).
    pub m: Option<f64>,
    /// Largest |n' - n|.
    pub n: Option<f64>,
}

/// The break between the regimes in the band's variants, as fractions of its place: the study's
/// 16 T and its neighbours 12 T and 20 T.
pub const BREAK_VARIANTS: [f64; 2] = [0.75, 1.25];

/// The band of m and n about `central`, the run's own fits ([`spreading_of_run`] of the same
/// W(t)): the fits again on the same points with W(t0) moved by +/- `bin` (one profile cell,
/// 2 r_max: W moves by whole cells) and with the break moved to each of [`BREAK_VARIANTS`]
/// (m's window ends there, n's starts there).
pub fn exponent_band(
    t_over_period: &[f64],
    width: &[f64],
    central: &Spreading,
    bin: f64,
) -> ExponentBand {
    let (t, w) = fitted_points(t_over_period, width);
    let (r, w0) = (central.regimes, central.w0);
    let (m, n) = (central.first, central.second);
    let mut variants = vec![
        regime_fits(&t, &w, r, w0 - bin),
        regime_fits(&t, &w, r, w0 + bin),
    ];
    for f in BREAK_VARIANTS {
        let moved = Regimes {
            break_periods: r.break_periods * f,
            ..r
        };
        variants.push(regime_fits(&t, &w, moved, w0));
    }
    let widest =
        |central: Option<PowerLaw>,
         pick: fn(&(Option<PowerLaw>, Option<PowerLaw>)) -> Option<PowerLaw>| {
            central.map(|c| {
                variants
                    .iter()
                    .filter_map(|v| pick(v).map(|f| (f.exponent - c.exponent).abs()))
                    .fold(0.0, f64::max)
            })
        };
    ExponentBand {
        m: widest(m, |v| v.0),
        n: widest(n, |v| v.1),
    }
}

/// The band with the seeds folded in: where `others` are runs of the same scene (Gamma and
/// plate) from other seeds, each exponent's band is at least its largest |e - e_other|, the
/// seed-to-seed difference (a band of one run cannot see it: two 20-period runs of the peer's heap
/// at Gamma 2.47 gave m 0.892 and 0.789). An exponent this run does not fit keeps None.
pub fn fold_seeds(
    band: Option<ExponentBand>,
    ours: &Spreading,
    others: &[&Spreading],
) -> Option<ExponentBand> {
    if others.is_empty() {
        return band;
    }
    let widest =
        |ours: Option<PowerLaw>, own: Option<f64>, pick: fn(&Spreading) -> Option<PowerLaw>| {
            ours.map(|e| {
                others
                    .iter()
                    .filter_map(|o| pick(o).map(|f| (f.exponent - e.exponent).abs()))
                    .fold(own.unwrap_or(0.0), f64::max)
            })
        };
    Some(ExponentBand {
        m: widest(ours.first, band.and_then(|b| b.m), |s| s.first),
        n: widest(ours.second, band.and_then(|b| b.n), |s| s.second),
    })
}

/// m and n of W at times t/T against W(t0) = `w0`.
fn regime_fits(t: &[f64], w: &[f64], r: Regimes, w0: f64) -> (Option<PowerLaw>, Option<PowerLaw>) {
    let (tau, dw): (Vec<f64>, Vec<f64>) = t
        .iter()
        .zip(w)
        .filter(|(&t, _)| t - r.t0_periods >= r.min_periods)
        .map(|(&t, &w)| (t - r.t0_periods, w - w0))
        .unzip();
    regime_laws(&tau, &dw, r)
}

/// m over [min, break] and n after the break of W - W(t0) (`dw`) against tau = (t - t0)/T.
fn regime_laws(tau: &[f64], dw: &[f64], r: Regimes) -> (Option<PowerLaw>, Option<PowerLaw>) {
    (
        fit::power_law(tau, dw, r.min_periods, r.break_periods),
        fit::power_law(tau, dw, r.break_periods + 1e-9, f64::INFINITY),
    )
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
    let (first, second) = regime_laws(&tau, &dw, r);
    Spreading {
        regimes: r,
        w0,
        first,
        second,
        automatic: fit::broken_power_law(&tau, &dw, 8),
        cube_line: fit::line(&tau, &dw3),
        cube_exponent: fit::power_law(&tau, &dw3, r.min_periods, f64::INFINITY),
    }
}
