//! The initial heap: grains on an fcc lattice inside a vertically stretched trapezoid.
//!
//! This is the quick preparation (not the study's protocol): the lattice is stretched in z
//! by (target packing fraction / lattice packing fraction), so that after the grains settle
//! under gravity the heap has about the target height, base and top widths.

use super::Sphere;
use crate::scenario::derived::{lattice_stretch, lattice_y_planes, LATTICE_GAP};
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

/// fcc sites (nearest neighbours LATTICE_GAP d_max apart) inside the stretched trapezoid,
/// its widths and height multiplied by `scale`.
fn lattice_sites(s: &Scenario, der: &Derived, scale: f64) -> Vec<[f64; 3]> {
    let dmax = s.grains.diameter_max;
    let r = dmax / 2.0;
    let half_cell = LATTICE_GAP * dmax / 2f64.sqrt(); // a/2 of the conventional fcc cube
    let stretch = lattice_stretch(s);
    let (base, top, height) = (
        der.heap_base_width * scale,
        der.heap_top_width * scale,
        der.heap_height * scale,
    );
    let z0 = der.plate_top + r + 0.05 * dmax;
    let (y0, step_y, ny) = lattice_y_planes(s);
    let nz = (height * stretch / half_cell).floor() as i64 + 1;
    let nx = (base / 2.0 / half_cell).ceil() as i64;
    let mut out = Vec::new();
    for k in 0..nz {
        let h = k as f64 * half_cell / stretch; // height this layer will have once settled
        if h > height {
            continue;
        }
        let half_width = base / 2.0 - (base - top) / 2.0 * h / height;
        for j in 0..ny {
            for i in -nx..=nx {
                if (i + j + k).rem_euclid(2) != 0 {
                    continue;
                }
                let x = i as f64 * half_cell;
                if x.abs() > half_width {
                    continue;
                }
                out.push([x, y0 + j as f64 * step_y, z0 + h * stretch]);
            }
        }
    }
    out
}
