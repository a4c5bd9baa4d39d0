//! Least-squares fits: straight lines with uncertainties, polynomials, power laws, and two power
//! laws joined at a breakpoint (the study's two spreading regimes).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// y = intercept + slope x, with one-sigma standard errors from the residual scatter.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub slope_err: f64,
    pub intercept: f64,
    pub intercept_err: f64,
    /// Coefficient of determination R^2.
    pub r2: f64,
    /// Root-mean-square residual, in units of y.
    pub rms: f64,
    /// Number of points.
    pub n: usize,
}

impl LineFit {
    pub fn at(&self, x: f64) -> f64 {
        self.intercept + self.slope * x
    }
}

/// Ordinary least squares line through (x, y); None with fewer than 3 distinct points.
pub fn line(x: &[f64], y: &[f64]) -> Option<LineFit> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mx = x[..n].iter().sum::<f64>() / nf;
    let my = y[..n].iter().sum::<f64>() / nf;
    let sxx: f64 = x[..n].iter().map(|v| (v - mx).powi(2)).sum();
    let syy: f64 = y[..n].iter().map(|v| (v - my).powi(2)).sum();
    let sxy: f64 = (0..n).map(|i| (x[i] - mx) * (y[i] - my)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = (0..n)
        .map(|i| (y[i] - intercept - slope * x[i]).powi(2))
        .sum();
    let s2 = sse / (nf - 2.0);
    let slope_err = (s2 / sxx).sqrt();
    let intercept_err = (s2 * (1.0 / nf + mx * mx / sxx)).sqrt();
    let r2 = if syy > 0.0 { 1.0 - sse / syy } else { 1.0 };
    Some(LineFit {
        slope,
        slope_err,
        intercept,
        intercept_err,
        r2,
        rms: (sse / nf).sqrt(),
        n,
    })
}

/// Polynomial coefficients c[0] + c[1] x + ... + c[deg] x^deg by least squares (QR through
/// nalgebra's SVD); None if under-determined.
pub fn polynomial(x: &[f64], y: &[f64], deg: usize) -> Option<Vec<f64>> {
    let n = x.len().min(y.len());
    if n <= deg {
        return None;
    }
    let a = DMatrix::from_fn(n, deg + 1, |i, j| x[i].powi(j as i32));
    let b = DVector::from_column_slice(&y[..n]);
    let c = a.svd(true, true).solve(&b, 1e-12).ok()?;
    Some(c.iter().cloned().collect())
}

/// Value of a polynomial with coefficients `c` (lowest order first).
pub fn poly_eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// y = prefactor x^exponent, fitted as a line in log-log; points with x <= 0 or y <= 0 are left out.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct PowerLaw {
    pub exponent: f64,
    /// One-sigma standard error of the exponent.
    pub exponent_err: f64,
    pub prefactor: f64,
    /// R^2 of the log-log line.
    pub r2: f64,
    pub n: usize,
    /// Range of x used.
    pub x_min: f64,
    pub x_max: f64,
}

impl PowerLaw {
    pub fn at(&self, x: f64) -> f64 {
        self.prefactor * x.powf(self.exponent)
    }
}

/// Power-law fit of the points with x in [x_lo, x_hi].
pub fn power_law(x: &[f64], y: &[f64], x_lo: f64, x_hi: f64) -> Option<PowerLaw> {
    let (lx, ly): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(&a, &b)| a > 0.0 && b > 0.0 && a >= x_lo && a <= x_hi)
        .map(|(a, b)| (a.ln(), b.ln()))
        .unzip();
    let f = line(&lx, &ly)?;
    Some(PowerLaw {
        exponent: f.slope,
        exponent_err: f.slope_err,
        prefactor: f.intercept.exp(),
        r2: f.r2,
        n: f.n,
        x_min: lx.iter().cloned().fold(f64::INFINITY, f64::min).exp(),
        x_max: lx.iter().cloned().fold(f64::NEG_INFINITY, f64::max).exp(),
    })
}

/// Two power laws joined at x_break (continuous in log-log), found by scanning the breakpoint
/// over the data and keeping the least total squared log residual.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct BrokenPowerLaw {
    /// Exponent before the break.
    pub first: f64,
    /// Exponent after the break.
    pub second: f64,
    pub x_break: f64,
    /// Root-mean-square residual in ln y.
    pub rms_log: f64,
}

/// Continuous two-segment line in log-log. `min_points` points at least on each side.
pub fn broken_power_law(x: &[f64], y: &[f64], min_points: usize) -> Option<BrokenPowerLaw> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(&a, &b)| a > 0.0 && b > 0.0)
        .map(|(a, b)| (a.ln(), b.ln()))
        .collect();
    let n = pts.len();
    let min_points = min_points.max(3);
    if n < 2 * min_points {
        return None;
    }
    let mut best: Option<(f64, BrokenPowerLaw)> = None;
    // Candidate breaks: every data abscissa between the minimum counts, plus midpoints.
    let mut cands = Vec::new();
    for k in min_points..=n - min_points {
        cands.push(pts[k - 1].0);
        if k < n {
            cands.push(0.5 * (pts[k - 1].0 + pts[k].0));
        }
    }
    for &lb in &cands {
        // Model: ln y = c + s1 min(u, 0) + s2 max(u, 0), u = ln x - lb.
        let a = DMatrix::from_fn(n, 3, |i, j| {
            let u = pts[i].0 - lb;
            match j {
                0 => 1.0,
                1 => u.min(0.0),
                _ => u.max(0.0),
            }
        });
        let b = DVector::from_iterator(n, pts.iter().map(|p| p.1));
        let Ok(c) = a.clone().svd(true, true).solve(&b, 1e-12) else {
            continue;
        };
        let r = &a * &c - &b;
        let sse = r.norm_squared();
        if best.as_ref().is_none_or(|(s, _)| sse < *s) {
            best = Some((
                sse,
                BrokenPowerLaw {
                    first: c[1],
                    second: c[2],
                    x_break: lb.exp(),
                    rms_log: (sse / n as f64).sqrt(),
                },
            ));
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_recovers_slope_and_error_scales() {
        let x: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 0.5 * v).collect();
        let f = line(&x, &y).unwrap();
        assert!((f.slope + 0.5).abs() < 1e-12 && (f.intercept - 2.0).abs() < 1e-10);
        assert!(f.slope_err < 1e-10 && (f.r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn polynomial_exact_parabola() {
        let x: Vec<f64> = (0..20).map(|i| i as f64 / 4.0 - 2.0).collect();
        let y: Vec<f64> = x.iter().map(|v| 3.0 - 0.75 * v * v).collect();
        let c = polynomial(&x, &y, 2).unwrap();
        assert!((c[0] - 3.0).abs() < 1e-9 && c[1].abs() < 1e-9 && (c[2] + 0.75).abs() < 1e-9);
        assert!((poly_eval(&c, 1.0) - 2.25).abs() < 1e-9);
    }
}
