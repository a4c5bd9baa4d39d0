//! The bumpy plate: spheres of mean diameter d_s = lambda d on a square lattice.

use super::Sphere;
use crate::scenario::{Derived, Plate, Scenario};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Top of the plate's backing slab, in d: z = 0 for the smooth plate; below the bumps' equator
/// (-0.4 lambda) for a bumpy one, where grains never reach it unless they tunnel.
pub fn backing_top(plate: &Plate) -> f64 {
    match plate {
        Plate::Smooth => 0.0,
        Plate::Bumpy { lambda } => -0.4 * lambda,
    }
}

/// Bumps of the plate, centres at z = 0, in the plate frame. Empty for a smooth plate.
///
/// x step 1.1 d_s, from -(lx/2 - a - 2) to +(lx/2 - a - 2); y step adjusted to divide ly,
/// centres at (j + 1/2) step_y. Diameters: 1/D uniform in [1/(1.2 d_s), 1/(0.8 d_s)].
pub fn bumps(s: &Scenario) -> Vec<Sphere> {
    let Plate::Bumpy { lambda } = s.plate else {
        return Vec::new();
    };
    let der = Derived::of(s);
    let mut rng = Pcg64::seed_from_u64(s.seed ^ 0x9e37_79b9_7f4a_7c15);
    let (sx, sy) = (der.plate_step_x, der.plate_step_y);
    let ny = (s.domain.ly / sy).round() as i64;
    let half = s.domain.lx / 2.0 - s.drive.amplitude - 2.0;
    let nx = (half / sx).floor() as i64;
    let (inv_lo, inv_hi) = (1.0 / (1.2 * lambda), 1.0 / (0.8 * lambda));
    let mut out = Vec::with_capacity(((2 * nx + 1) * ny) as usize);
    for i in -nx..=nx {
        for j in 0..ny {
            let inv: f64 = rng.random_range(inv_lo..=inv_hi);
            out.push(Sphere {
                centre: [i as f64 * sx, (j as f64 + 0.5) * sy, 0.0],
                radius: 0.5 / inv,
            });
        }
    }
    out
}
