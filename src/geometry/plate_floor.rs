//! How low a grain can sit on a plate: the lowest centre height a sphere of radius r at (x, y)
//! can have without overlapping the plate's bumps or its backing slab. Used to put a prepared
//! heap onto another plate (`prepare --reseat-from`) and to count the heap's bottom layer.

use super::Sphere;
use crate::scenario::Scenario;
use std::collections::HashMap;

/// The plate as the grains meet it: its bumps (fixed spheres, plate frame at rest) binned in x
/// and y, and the top of its backing slab (z = 0 for the smooth plate, below the bumps'
/// equator for a bumpy one).
pub struct PlateFloor {
    bumps: Vec<Sphere>,
    /// Bin side, in d: at least the widest reach of a grain onto a bump (r_max + largest bump radius).
    cell: f64,
    bins: HashMap<(i64, i64), Vec<usize>>,
    /// Top of the backing slab, in d.
    backing_top: f64,
}

impl PlateFloor {
    /// The floor of `bumps` over a slab whose top is at `backing_top`, for grains up to `r_max`.
    pub fn new(bumps: &[Sphere], backing_top: f64, r_max: f64) -> PlateFloor {
        let widest = bumps.iter().map(|b| b.radius).fold(0.0, f64::max);
        let cell = (r_max + widest).max(1e-6);
        let mut bins: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (i, b) in bumps.iter().enumerate() {
            bins.entry(bin(b.centre[0], b.centre[1], cell))
                .or_default()
                .push(i);
        }
        PlateFloor {
            bumps: bumps.to_vec(),
            cell,
            bins,
            backing_top,
        }
    }

    /// The floor of the plate of `s` with the given `bumps` (the scene's, or `plate::bumps(s)`)
    /// for the grains of `s` (r_max = diameter_max / 2).
    pub fn of(s: &Scenario, bumps: &[Sphere]) -> PlateFloor {
        PlateFloor::new(
            bumps,
            super::plate::backing_top(&s.plate),
            s.grains.diameter_max / 2.0,
        )
    }

    /// The lowest centre height, in d, of a sphere of radius `r` at (`x`, `y`) that overlaps
    /// neither a bump nor the slab: max(backing_top + r, over the bumps within reach of
    /// z_b + sqrt((r + r_b)^2 - horizontal distance^2)).
    pub fn lowest_centre(&self, x: f64, y: f64, r: f64) -> f64 {
        let (i, j) = bin(x, y, self.cell);
        let mut z = self.backing_top + r;
        for di in -1..=1 {
            for dj in -1..=1 {
                let Some(list) = self.bins.get(&(i + di, j + dj)) else {
                    continue;
                };
                for &k in list {
                    let b = &self.bumps[k];
                    let reach = r + b.radius;
                    let h2 = (x - b.centre[0]).powi(2) + (y - b.centre[1]).powi(2);
                    if h2 < reach * reach {
                        z = z.max(b.centre[2] + (reach * reach - h2).sqrt());
                    }
                }
            }
        }
        z
    }

    /// How far above the plate a grain is: its centre height less [`Self::lowest_centre`] (0
    /// where it rests on the plate, negative where it overlaps it), in d.
    pub fn gap(&self, g: &Sphere) -> f64 {
        g.centre[2] - self.lowest_centre(g.centre[0], g.centre[1], g.radius)
    }
}

fn bin(x: f64, y: f64, cell: f64) -> (i64, i64) {
    ((x / cell).floor() as i64, (y / cell).floor() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grain_rests_on_the_slab_or_on_the_bumps_it_reaches() {
        let flat = PlateFloor::new(&[], 0.0, 0.6);
        assert_eq!(flat.lowest_centre(3.0, 1.0, 0.5), 0.5);
        let bump = Sphere {
            centre: [0.0, 0.0, 0.0],
            radius: 0.5,
        };
        let f = PlateFloor::new(&[bump], -0.4, 0.6);
        // Straight above the bump: on its top.
        assert!((f.lowest_centre(0.0, 0.0, 0.5) - 1.0).abs() < 1e-12);
        // 0.6 d off its axis: touching at distance 1 d, z = sqrt(1 - 0.36) = 0.8.
        assert!((f.lowest_centre(0.6, 0.0, 0.5) - 0.8).abs() < 1e-12);
        // Out of reach: on the slab.
        assert!((f.lowest_centre(1.5, 0.0, 0.5) - 0.1).abs() < 1e-12);
        // Across a bin edge (bins of 1.1 d): the bump at x = 0 still counts for x = -0.6.
        assert!((f.lowest_centre(-0.6, -0.1, 0.5) - (1.0f64 - 0.37).sqrt()).abs() < 1e-12);
        let g = Sphere {
            centre: [0.6, 0.0, 0.75],
            radius: 0.5,
        };
        assert!((f.gap(&g) + 0.05).abs() < 1e-12, "overlapping by 0.05 d");
    }
}
