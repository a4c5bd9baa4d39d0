//! The initial heap: grains on an fcc lattice inside a vertically stretched trapezoid.
//!
//! This is the quick preparation (not the study's protocol): the lattice is stretched in z
//! by (target packing fraction / lattice packing fraction), so that after the grains settle
//! under gravity the heap has about the target height, base and top widths.

use super::Sphere;
use crate::scenario::derived::lattice_sites;
use crate::scenario::{Derived, Heap, Scenario};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Generates the grains of a scenario (no overlaps: centres >= 1.02 d_max apart, clear of walls
/// and plate). Positions in d; for `Heap::Count(n)` exactly n grains.
pub fn grains(s: &Scenario) -> Vec<Sphere> {
    let der = Derived::of(s);
    let mut rng = Pcg64::seed_from_u64(s.seed);
    let mut sites = match s.grains.heap {
        Heap::Count(n) => {
            // Grow the trapezoid until it holds n sites, then drop the surplus at random.
            let mut scale = 1.0;
            loop {
                let sites = lattice_sites(s, &der, scale);
                if sites.len() as u64 >= n {
                    let mut sites = sites;
                    sites.shuffle(&mut rng);
                    sites.truncate(n as usize);
                    sites.sort_by(|a, b| a.partial_cmp(b).unwrap());
                    break sites;
                }
                scale *= 1.01;
            }
        }
        Heap::Trapezoid { .. } => lattice_sites(s, &der, 1.0),
    };
    let (dmin, dmax) = (s.grains.diameter_min, s.grains.diameter_max);
    sites
        .drain(..)
        .map(|c| {
            let d = if dmax > dmin {
                rng.random_range(dmin..dmax)
            } else {
                dmin
            };
            Sphere {
                centre: c,
                radius: d / 2.0,
            }
        })
        .collect()
}
