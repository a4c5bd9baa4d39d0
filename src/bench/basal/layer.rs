//! The isolating scene of `bench-basal`: a few layers of the study's grains on the vibrated
//! lambda plate and nothing else, written as one LAMMPS data file that both codes start from.
//!
//! The plate is a square lattice of fixed spheres of diameter lambda d (x step 1.1 lambda d,
//! y step dividing Ly, centres at z = 0), as the peer's `gen_pile.py` lays it. The grains
//! (diameters uniform in [d_min, d_max], density rho) stand on a loose lattice above it, at rest
//! up to a small random velocity (the seed), and fall onto the plate when the drive starts. The
//! layer is `length` wide in x, held by two frictionless walls carried by the plate (in both
//! codes) just beyond its ends; the plate reaches `margin` beyond it on each side. The
//! measurement uses only the central part of the layer, away from the walls.

use crate::geometry::Sphere;
use crate::io::lammps_data::LammpsData;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Grains per d^2 of plate in one layer: a random close packing of discs (area fraction 0.85)
/// of the study's sizes (<d^2> = 1.0133 d^2 for diameters uniform in 0.8..1.2).
pub const GRAINS_PER_AREA: f64 = 0.85 / (std::f64::consts::FRAC_PI_4 * 1.0133);

/// Spacing of the starting lattice, in d (above the largest diameter, 1.2 d).
const LATTICE: f64 = 1.22;

/// Height of the starting lattice's lowest centres above the plate spheres' centres, in d.
const FIRST_ROW: f64 = 1.2;

/// Amplitude of the random initial velocity (each component uniform in +-this), in sqrt(g d).
pub const KICK: f64 = 0.01;

/// One layer scene.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LayerBox {
    /// Nominal layers: the grains cover the plate `layers` times at random close packing.
    pub layers: u32,
    /// Width of the layer in x, in d.
    pub length: f64,
    /// Depth in y (periodic in both codes), in d.
    pub ly: f64,
    /// Plate beyond each end of the layer, in d.
    pub margin: f64,
    /// Bump diameter d_s = lambda d.
    pub lambda: f64,
}

impl LayerBox {
    /// Width of the box (and plate), in d.
    pub fn lx(&self) -> f64 {
        self.length + 2.0 * self.margin
    }

    /// The faces of the frictionless x walls that hold the layer, at +-this (plate frame), in d:
    /// half a diameter beyond the starting lattice.
    pub fn walls(&self) -> f64 {
        self.length / 2.0 + 0.5
    }

    /// Grains in the layer: layers x length x Ly x [`GRAINS_PER_AREA`].
    pub fn grain_count(&self) -> usize {
        (self.layers as f64 * self.length * self.ly * GRAINS_PER_AREA).round() as usize
    }

    fn columns(&self) -> (usize, usize) {
        (
            (self.length / LATTICE).floor() as usize,
            (self.ly / LATTICE).floor() as usize,
        )
    }

    /// Height of the top of the starting lattice, in d (for the box's lz).
    pub fn lattice_top(&self) -> f64 {
        let (nx, ny) = self.columns();
        let rows = self.grain_count().div_ceil((nx * ny).max(1));
        FIRST_ROW + (rows.max(1) - 1) as f64 * LATTICE + 0.6
    }

    /// Why this box cannot hold its layer (the name of the setting at fault), if it cannot:
    /// `lz` is the scenario's box height.
    pub fn check(&self, lz: f64) -> Result<(), String> {
        let (nx, ny) = self.columns();
        if self.layers == 0 {
            return Err("--layers: 0 layers (at least 1)".into());
        }
        if nx < 4 || ny < 2 {
            return Err(format!(
                "--length {} with box.ly {}: the layer needs at least {:.2} d by {:.2} d",
                self.length,
                self.ly,
                4.0 * LATTICE,
                2.0 * LATTICE
            ));
        }
        if !(self.margin >= 4.0) {
            return Err(format!(
                "--margin {}: at least 4 d (the walls and the drive's amplitude)",
                self.margin
            ));
        }
        if self.lattice_top() >= lz {
            return Err(format!(
                "--layers {}: the starting lattice reaches z = {:.1} d, above the scenario's box.lz = {lz}",
                self.layers,
                self.lattice_top()
            ));
        }
        Ok(())
    }

    /// The plate's spheres (diameter lambda d, centres at z = 0), x from -lx/2 + 2 to lx/2 - 2.
    pub fn plate(&self) -> Vec<Sphere> {
        let sx = 1.1 * self.lambda;
        let ny = (self.ly / sx).round().max(1.0) as usize;
        let sy = self.ly / ny as f64;
        let nx = ((self.lx() / 2.0 - 2.0) / sx).floor() as i64;
        let mut out = Vec::new();
        for i in -nx..=nx {
            for j in 0..ny {
                out.push(Sphere {
                    centre: [i as f64 * sx, (j as f64 + 0.5) * sy, 0.0],
                    radius: 0.5 * self.lambda,
                });
            }
        }
        out
    }

    /// The data file: grain diameters from `geometry_seed` (the same for every seed of a case),
    /// the initial velocities from `seed`.
    pub fn data(
        &self,
        density: f64,
        diameters: (f64, f64),
        geometry_seed: u64,
        seed: u64,
    ) -> LammpsData {
        let (nx, ny) = self.columns();
        let n = self.grain_count();
        let mut sizes = Pcg64::seed_from_u64(geometry_seed ^ 0x6c61_7965_7273);
        let mut kicks =
            Pcg64::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x6b69_636b);
        let x0 = -(nx as f64 - 1.0) * LATTICE / 2.0;
        let sy = self.ly / ny as f64;
        let mut grains = Vec::with_capacity(n);
        for k in 0..n {
            let (layer, rest) = (k / (nx * ny), k % (nx * ny));
            let (i, j) = (rest % nx, rest / nx);
            // Every other lattice layer shifted by half a step, so that the rows do not stand on
            // top of each other.
            let shift = if layer % 2 == 1 { 0.5 } else { 0.0 };
            let d: f64 = sizes.random_range(diameters.0..=diameters.1);
            let centre = [
                x0 + (i as f64 + shift) * LATTICE,
                ((j as f64 + 0.5 + shift) * sy).rem_euclid(self.ly),
                FIRST_ROW + layer as f64 * LATTICE,
            ];
            let v = [0, 1, 2].map(|_| kicks.random_range(-KICK..=KICK));
            grains.push((
                Sphere {
                    centre,
                    radius: d / 2.0,
                },
                v,
                [0.0; 3],
            ));
        }
        LammpsData::from_spheres(
            &format!(
                "grainspread bench-basal: {} layers ({n} grains) on a lambda {} plate, seed {seed}",
                self.layers, self.lambda
            ),
            &grains,
            &self.plate(),
            density,
            self.lx(),
            self.ly,
            self.lattice_top() + 2.0,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_layer_fits_and_does_not_overlap() {
        let b = LayerBox {
            layers: 3,
            length: 32.0,
            ly: 10.0,
            margin: 4.0,
            lambda: 1.0,
        };
        b.check(40.0).unwrap();
        let d = b.data(6.0 / std::f64::consts::PI, (0.8, 1.2), 1, 2);
        let grains: Vec<_> = d.atoms.iter().filter(|a| a.kind == 1).collect();
        assert_eq!(grains.len(), b.grain_count());
        assert_eq!(b.grain_count(), 1025);
        for (k, a) in grains.iter().enumerate() {
            assert!(a.position[0].abs() < b.length / 2.0 + 1.0);
            for o in &grains[k + 1..] {
                let dx = [0, 1, 2].map(|c| a.position[c] - o.position[c]);
                let mut dy = dx[1].abs();
                dy = dy.min(b.ly - dy);
                let r2 = dx[0] * dx[0] + dy * dy + dx[2] * dx[2];
                assert!(
                    r2.sqrt() >= (a.diameter + o.diameter) / 2.0,
                    "{} {}",
                    a.id,
                    o.id
                );
            }
        }
        assert!(b.check(5.0).unwrap_err().contains("box.lz"));
        assert!(LayerBox { layers: 0, ..b }.check(40.0).is_err());
    }
}
