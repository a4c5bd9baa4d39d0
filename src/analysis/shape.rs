//! Shape of the profile: the study's parabolic fit, and a shape index telling whether the
//! normalised profile z/H against x/W is closer to the parabola 1 - (2x)^2 or the triangle 1 - 2|x|.

use super::fit;
use super::profile::Profile;
use serde::{Deserialize, Serialize};

/// Shape measurements of one profile.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Shape {
    /// Parabola z = c0 + c1 x + c2 x^2 fitted to the profile inside the span (x in d, lab frame).
    pub parabola: [f64; 3],
    /// RMS residual of that fit, in d.
    pub parabola_rms: f64,
    /// RMS distance of the normalised profile from 1 - (2 x/W)^2, in units of H.
    pub rms_vs_parabola: f64,
    /// RMS distance of the normalised profile from 1 - 2 |x/W|, in units of H.
    pub rms_vs_triangle: f64,
    /// (rms_vs_triangle - rms_vs_parabola) / (rms_vs_triangle + rms_vs_parabola): +1 is a perfect
    /// parabola, -1 a perfect triangle, 0 equally far from both.
    pub shape_index: f64,
}

/// The normalised profile (x - centre)/W and (z - z_min)/H of the bins inside the span.
pub fn normalised(p: &Profile) -> Vec<(f64, f64)> {
    let zmin = p.z.iter().cloned().fold(f64::INFINITY, f64::min);
    if p.width <= 0.0 || p.height <= 0.0 {
        return Vec::new();
    }
    (p.span.0..=p.span.1)
        .map(|i| {
            let x = p.x0 + (i as f64 + 0.5) * p.cell;
            ((x - p.centre) / p.width, (p.z[i] - zmin) / p.height)
        })
        .collect()
}

/// Parabolic fit and shape index; None when the profile has fewer than 3 bins in its span.
pub fn shape(p: &Profile) -> Option<Shape> {
    let (lo, hi) = p.span;
    if hi < lo + 2 || p.width <= 0.0 {
        return None;
    }
    let x: Vec<f64> = (lo..=hi)
        .map(|i| p.x0 + (i as f64 + 0.5) * p.cell)
        .collect();
    let z: Vec<f64> = (lo..=hi).map(|i| p.z[i]).collect();
    let c = fit::polynomial(&x, &z, 2)?;
    let parabola_rms = (x
        .iter()
        .zip(&z)
        .map(|(&xi, &zi)| (zi - fit::poly_eval(&c, xi)).powi(2))
        .sum::<f64>()
        / x.len() as f64)
        .sqrt();
    let norm = normalised(p);
    let rms = |f: &dyn Fn(f64) -> f64| {
        (norm.iter().map(|&(u, v)| (v - f(u)).powi(2)).sum::<f64>() / norm.len() as f64).sqrt()
    };
    let rp = rms(&|u| 1.0 - (2.0 * u).powi(2));
    let rt = rms(&|u| 1.0 - 2.0 * u.abs());
    Some(Shape {
        parabola: [c[0], c[1], c[2]],
        parabola_rms,
        rms_vs_parabola: rp,
        rms_vs_triangle: rt,
        shape_index: if rp + rt > 0.0 {
            (rt - rp) / (rt + rp)
        } else {
            0.0
        },
    })
}
