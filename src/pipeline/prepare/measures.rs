//! The prepared heap's shape: the flat top's width, the slip-face angles, the core's packing.

use crate::analysis::profile::Profile;

/// Width of the flat top: the bins within 1 d of the profile's maximum, in d.
pub fn top_width(p: &Profile) -> f64 {
    let max = p.z.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = p.span;
    (lo..=hi).filter(|&i| p.z[i] > max - 1.0).count() as f64 * p.cell
}

/// Slip-face angles (left, right), degrees: least-squares line through the profile bins between
/// 20 % and 80 % of H above the profile's minimum, on each side of the highest bin.
pub fn slopes(p: &Profile) -> (f64, f64) {
    let zmin = p.z.iter().cloned().fold(f64::INFINITY, f64::min);
    let (lo, hi) = p.span;
    if hi <= lo {
        return (f64::NAN, f64::NAN);
    }
    let peak = (lo..=hi).fold(lo, |b, i| if p.z[i] > p.z[b] { i } else { b });
    let fit = |range: Vec<usize>| {
        let pts: Vec<(f64, f64)> = range
            .into_iter()
            .filter(|&i| {
                let h = p.z[i] - zmin;
                h > 0.2 * p.height && h < 0.8 * p.height
            })
            .map(|i| (p.x0 + (i as f64 + 0.5) * p.cell, p.z[i]))
            .collect();
        if pts.len() < 2 {
            return f64::NAN;
        }
        let n = pts.len() as f64;
        let mx = pts.iter().map(|q| q.0).sum::<f64>() / n;
        let mz = pts.iter().map(|q| q.1).sum::<f64>() / n;
        let sxz: f64 = pts.iter().map(|q| (q.0 - mx) * (q.1 - mz)).sum();
        let sxx: f64 = pts.iter().map(|q| (q.0 - mx).powi(2)).sum();
        (sxz / sxx).abs().atan().to_degrees()
    };
    (fit((lo..=peak).collect()), fit((peak..=hi).collect()))
}

/// Packing fraction of the heap's core: the volume of grains whose centres lie in
/// |x - centre| < W/4, plate_top + 1 d < z < (lowest profile top over that x range) - 1 d,
/// 0 < y < ly, over the volume of that box. NaN when the heap is too small for a core.
pub fn core_packing_fraction(
    positions: &[[f32; 3]],
    radii: &[f32],
    p: &Profile,
    plate_top: f64,
    ly: f64,
) -> f64 {
    let half = p.width / 4.0;
    let (x_lo, x_hi) = (p.centre - half, p.centre + half);
    let top = (0..p.z.len())
        .filter(|&i| {
            let x = p.x0 + (i as f64 + 0.5) * p.cell;
            x > x_lo && x < x_hi
        })
        .map(|i| p.z[i])
        .fold(f64::INFINITY, f64::min);
    let (z_lo, z_hi) = (plate_top + 1.0, top - 1.0);
    if !(z_hi > z_lo && x_hi > x_lo) {
        return f64::NAN;
    }
    let vol: f64 = positions
        .iter()
        .zip(radii)
        .filter(|(q, _)| {
            let (x, z) = (q[0] as f64, q[2] as f64);
            x > x_lo && x < x_hi && z > z_lo && z < z_hi
        })
        .map(|(_, &r)| 4.0 / 3.0 * std::f64::consts::PI * (r as f64).powi(3))
        .sum();
    vol / ((x_hi - x_lo) * (z_hi - z_lo) * ly)
}

/// How close a grain's centre must be to its lowest place on the plate to count as resting on
/// it, in d: about the gaps a settled heap's bottom layer shows, far below a grain's size.
pub const ON_PLATE_GAP: f64 = 0.02;

/// The bottom layer's packing: the plate area covered by grains resting on the plate (centre
/// within [`ON_PLATE_GAP`] of its lowest place there, `floor`) with centres in the core
/// |x - centre| < W/4, as the sum of pi r^2 over that area (W/2 x ly). NaN without a core.
pub fn bottom_layer_coverage(
    positions: &[[f32; 3]],
    radii: &[f32],
    p: &Profile,
    floor: &crate::geometry::plate_floor::PlateFloor,
    ly: f64,
) -> f64 {
    let half = p.width / 4.0;
    if !(half > 0.0 && ly > 0.0) {
        return f64::NAN;
    }
    let covered: f64 = positions
        .iter()
        .zip(radii)
        .filter(|(q, &r)| {
            let g = crate::geometry::Sphere {
                centre: [q[0] as f64, q[1] as f64, q[2] as f64],
                radius: r as f64,
            };
            (g.centre[0] - p.centre).abs() < half && floor.gap(&g) < ON_PLATE_GAP
        })
        .map(|(_, &r)| std::f64::consts::PI * (r as f64).powi(2))
        .sum();
    covered / (2.0 * half * ly)
}
