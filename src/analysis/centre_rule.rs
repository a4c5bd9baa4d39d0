//! H and W by the peer's grain-centre rule (`validation/peer/quarter/README.md`), as the
//! peer's own files show it: the rule reproduces its `gamma1.10-HW.csv` from its
//! `gamma1.10-profiles.csv` to the last printed digit, and that file's t = 0 profile from its
//! settled data file (`tests/centre_rule.rs`).
//!
//! - Profile: bins of `cell` = 2 r_max in x from the leftmost grain centre (bin k holds
//!   x_min + k cell <= x < x_min + (k + 1) cell; its x is the bin centre); z of a bin = the
//!   highest grain **centre** in it over the whole depth, measured from `z0` (the plate spheres'
//!   centres). Bins without a grain are left out. (The README says the highest centres are
//!   averaged over y cells; its profiles are the per-bin maximum over all y, which its dumps,
//!   holding no y, also imply.)
//! - Floor: bins with z <= 1.2 min z.
//! - Centroid x_c of the profile weighted by z - min z; the droplet spans from the innermost
//!   floor bin left of x_c to the innermost one right of it (the first or last bin where a side
//!   has none).
//! - W = x(right end) - x(left end); H = max z - min z over the span's bins (ends included).
//!
//! Our own rule (`profile`: grain tops, the plate's bump tops as floor, averaged over y, the span
//! around the highest bin) counts the one-grain-thick edge and solitary grains as droplet; this
//! one lets a single grain's centre count only if it stands above 1.2 x the lowest centre.

use super::profile::FLOOR_FACTOR;

/// One bin of a centre profile: bin centre x and highest centre z (above z0), in d.
pub type Bin = (f64, f64);

/// The centre profile of grains at `positions` (lab frame, d), `z0` the plate spheres' centre
/// height, bins of `cell` d.
pub fn profile(positions: &[[f32; 3]], z0: f64, cell: f64) -> Vec<Bin> {
    let Some(x_min) = positions
        .iter()
        .map(|p| p[0] as f64)
        .min_by(|a, b| a.total_cmp(b))
    else {
        return Vec::new();
    };
    let x_max = positions
        .iter()
        .map(|p| p[0] as f64)
        .fold(f64::NEG_INFINITY, f64::max);
    let n = ((x_max - x_min) / cell).floor() as usize + 1;
    let mut top = vec![f64::NEG_INFINITY; n];
    for p in positions {
        let k = (((p[0] as f64 - x_min) / cell).floor() as usize).min(n - 1);
        top[k] = top[k].max(p[2] as f64 - z0);
    }
    top.iter()
        .enumerate()
        .filter(|(_, z)| z.is_finite())
        .map(|(k, &z)| (x_min + (k as f64 + 0.5) * cell, z))
        .collect()
}

/// H and W of a centre profile (bins in ascending x), in d; None for an empty profile.
pub fn height_width(bins: &[Bin]) -> Option<(f64, f64)> {
    let z_min = bins.iter().map(|b| b.1).min_by(|a, b| a.total_cmp(b))?;
    let weight: f64 = bins.iter().map(|b| b.1 - z_min).sum();
    let x_c = if weight > 0.0 {
        bins.iter().map(|b| b.0 * (b.1 - z_min)).sum::<f64>() / weight
    } else {
        bins.iter().map(|b| b.0).sum::<f64>() / bins.len() as f64
    };
    let floor = |b: &Bin| b.1 <= FLOOR_FACTOR * z_min;
    let lo = bins
        .iter()
        .rposition(|b| b.0 < x_c && floor(b))
        .unwrap_or(0);
    let hi = bins
        .iter()
        .position(|b| b.0 > x_c && floor(b))
        .unwrap_or(bins.len() - 1);
    let span = &bins[lo..=hi];
    let z_max = span.iter().map(|b| b.1).fold(f64::NEG_INFINITY, f64::max);
    let z_lo = span.iter().map(|b| b.1).fold(f64::INFINITY, f64::min);
    Some((z_max - z_lo, bins[hi].0 - bins[lo].0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bump_between_floor_bins_spans_from_floor_bin_to_floor_bin() {
        // Floor (z 1) at both ends and in the middle of the right flank's foot.
        let z = [1.0, 1.1, 3.0, 5.0, 3.0, 1.5, 1.0, 2.0, 1.0];
        let bins: Vec<Bin> = z
            .iter()
            .enumerate()
            .map(|(k, &z)| (k as f64 * 1.2, z))
            .collect();
        let (h, w) = height_width(&bins).unwrap();
        // Left end: bin 1 (1.1 <= 1.2 is floor); right end: bin 6.
        assert!((w - 5.0 * 1.2).abs() < 1e-12, "{w}");
        assert!((h - 4.0).abs() < 1e-12, "{h}");
    }

    #[test]
    fn bins_start_at_the_leftmost_centre_and_empty_bins_are_left_out() {
        let p = [
            [-1.0, 0.0, 2.0],
            [-0.5, 3.0, 4.0],
            [3.0, 1.0, 1.5],
            [3.1, 9.0, 1.0],
        ];
        let b = profile(&p, 0.5, 1.2);
        assert_eq!(b.len(), 2);
        assert!((b[0].0 - (-0.4)).abs() < 1e-9 && (b[0].1 - 3.5).abs() < 1e-6);
        assert!((b[1].0 - 3.2).abs() < 1e-9 && (b[1].1 - 1.0).abs() < 1e-6);
    }
}
