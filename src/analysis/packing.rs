//! Packing fraction phi by the study's planar-cut method.
//!
//! The droplet is cut by vertical planes y = const, spaced 0.5 r_max (the nearest spacing that
//! tiles ly, planes at the middle of each slice). On each plane the areas of the disks where it
//! cuts the spheres whose centres lie inside the droplet's span are added, counting only the part
//! of each disk above the floor (the profile's minimum, the empty plate's top); phi is the mean
//! cut area over the planes divided by the area under the profile, sum over the span's bins of
//! (z - z_min) times the bin width.

use super::profile::Profile;

/// Plane spacing as a fraction of r_max (study: 0.5).
pub const PLANE_SPACING: f64 = 0.5;

/// Area of the part of a disk of radius `rho` centred at height `zc` that lies above `zf`.
pub fn disk_area_above(rho: f64, zc: f64, zf: f64) -> f64 {
    if rho <= 0.0 {
        return 0.0;
    }
    let u = ((zf - zc) / rho).clamp(-1.0, 1.0);
    rho * rho * (u.acos() - u * (1.0 - u * u).sqrt())
}

/// phi of the grains (lab frame) under `profile`; `ly` the box depth, `periodic` whether a grain
/// near one y end also cuts planes near the other. None for an empty profile.
pub fn packing_fraction(
    profile: &Profile,
    positions: &[[f32; 3]],
    radii: &[f32],
    r_max: f64,
    ly: f64,
    periodic: bool,
) -> Option<f64> {
    let (lo, hi) = profile.span;
    let zmin = profile.z.iter().cloned().fold(f64::INFINITY, f64::min);
    let area: f64 = (lo..=hi)
        .map(|i| (profile.z[i] - zmin).max(0.0))
        .sum::<f64>()
        * profile.cell;
    if profile.width <= 0.0 || area <= 0.0 {
        return None;
    }
    let (x_lo, x_hi) = (
        profile.x0 + lo as f64 * profile.cell,
        profile.x0 + (hi + 1) as f64 * profile.cell,
    );
    let n_planes = (ly / (PLANE_SPACING * r_max)).round().max(1.0) as usize;
    let spacing = ly / n_planes as f64;
    let mut cut = vec![0.0f64; n_planes];
    for (p, &r) in positions.iter().zip(radii) {
        let (x, y, z, r) = (p[0] as f64, p[1] as f64, p[2] as f64, r as f64);
        if x < x_lo || x >= x_hi {
            continue;
        }
        // Planes within r of y (and of its periodic images).
        let k_lo = ((y - r) / spacing - 0.5).ceil() as i64;
        let k_hi = ((y + r) / spacing - 0.5).floor() as i64;
        for k in k_lo..=k_hi {
            let kk = if periodic {
                k.rem_euclid(n_planes as i64)
            } else if k < 0 || k >= n_planes as i64 {
                continue;
            } else {
                k
            };
            let yk = (k as f64 + 0.5) * spacing;
            let rho2 = r * r - (yk - y).powi(2);
            if rho2 > 0.0 {
                cut[kk as usize] += disk_area_above(rho2.sqrt(), z, zmin);
            }
        }
    }
    let mean = cut.iter().sum::<f64>() / n_planes as f64;
    Some(mean / area)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_segments() {
        let pi = std::f64::consts::PI;
        assert!((disk_area_above(1.0, 0.0, -2.0) - pi).abs() < 1e-12);
        assert!(disk_area_above(1.0, 0.0, 2.0).abs() < 1e-12);
        assert!((disk_area_above(1.0, 0.0, 0.0) - pi / 2.0).abs() < 1e-12);
    }
}
