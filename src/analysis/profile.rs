//! Surface profile z(x), height H and contact width W (the study's definitions).
//!
//! x and y are cut into cells of 2 r_max (in y: the nearest width that tiles ly); in each (x, y) cell the highest point (top of the
//! highest grain, z + r; the plate's bump tops where no grain is) is taken; the cells are averaged
//! over y. Bins whose height is within 1.2 x the profile's minimum are floor; the droplet spans
//! between the innermost floor bins on each side of the highest bin. W = the span of the non-floor
//! bins between them (count x cell width); H = the highest bin minus the profile's minimum.
//!
//! A diagnostic beside them (not the study's): the body width W_body, the span of the bins
//! around the highest one that stand at least `analysis.body_height` d over the profile's
//! minimum, which leaves out the droplet's foot of loose grains (less than a full layer).

use serde::{Deserialize, Serialize};

/// The floor criterion: bins at most this times the profile's minimum are floor.
pub const FLOOR_FACTOR: f64 = 1.2;

/// A measured profile.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Profile {
    /// Left edge of bin 0, in d.
    pub x0: f64,
    /// Bin width 2 r_max, in d.
    pub cell: f64,
    /// Mean over y of the highest point per cell, per x bin, in d.
    pub z: Vec<f64>,
    /// First and last bin inside the droplet.
    pub span: (usize, usize),
    /// Height H, in d.
    pub height: f64,
    /// Contact width W, in d.
    pub width: f64,
    /// Centre of the droplet's span, in d.
    pub centre: f64,
}

impl Profile {
    /// The body width W_body, in d: the contiguous bins around the highest one whose height
    /// over the profile's minimum is at least `above` d (0 when the highest bin's is not).
    pub fn body_width(&self, above: f64) -> f64 {
        if self.z.is_empty() {
            return 0.0;
        }
        let zmin = self.z.iter().cloned().fold(f64::INFINITY, f64::min);
        let peak = peak_of(&self.z);
        let body = |v: f64| v - zmin >= above;
        if !body(self.z[peak]) {
            return 0.0;
        }
        let (lo, hi) = span_around(&self.z, peak, body);
        (hi - lo + 1) as f64 * self.cell
    }
}

/// The index of the highest bin (the first of equal ones).
fn peak_of(z: &[f64]) -> usize {
    z.iter()
        .enumerate()
        .fold(0, |best, (i, &v)| if v > z[best] { i } else { best })
}

/// The first and last bin of the run of bins around `peak` for which `inside` holds (the peak
/// itself is taken as inside).
fn span_around(z: &[f64], peak: usize, inside: impl Fn(f64) -> bool) -> (usize, usize) {
    let (mut lo, mut hi) = (peak, peak);
    while lo > 0 && inside(z[lo - 1]) {
        lo -= 1;
    }
    while hi + 1 < z.len() && inside(z[hi + 1]) {
        hi += 1;
    }
    (lo, hi)
}

/// What the profile needs to know about the scene.
#[derive(Debug, Clone)]
pub struct ProfileGrid {
    /// Left end of the binned range, in d.
    pub x_min: f64,
    /// Right end, in d.
    pub x_max: f64,
    /// Box depth, in d.
    pub ly: f64,
    /// Largest grain radius, in d (cells are 2 r_max).
    pub r_max: f64,
    /// Height of the empty plate per (x, y) cell, lab frame at the plate's rest position, in d.
    pub floor: Vec<f64>,
}

impl ProfileGrid {
    /// A grid with a flat empty floor at `floor_z`.
    pub fn flat(x_min: f64, x_max: f64, ly: f64, r_max: f64, floor_z: f64) -> ProfileGrid {
        let mut g = ProfileGrid {
            x_min,
            x_max,
            ly,
            r_max,
            floor: Vec::new(),
        };
        g.floor = vec![floor_z; g.nx() * g.ny()];
        g
    }

    /// A grid whose empty floor is the top of the given plate spheres (centre, radius), at x offset 0.
    pub fn with_bumps(
        x_min: f64,
        x_max: f64,
        ly: f64,
        r_max: f64,
        bumps: &[([f64; 3], f64)],
    ) -> ProfileGrid {
        let mut g = ProfileGrid::flat(x_min, x_max, ly, r_max, 0.0);
        for (c, r) in bumps {
            if let Some(k) = g.cell_index(c[0], c[1]) {
                g.floor[k] = g.floor[k].max(c[2] + r);
            }
        }
        g
    }

    /// The grid of a scenario's plate: from the first to the last bump centre in x (the whole box
    /// for a smooth plate), so that every bin holds bumps; the bumps' tops are the empty floor.
    pub fn for_plate(
        s: &crate::scenario::Scenario,
        r_max: f64,
        bumps: &[crate::geometry::Sphere],
    ) -> ProfileGrid {
        let reach = bumps.iter().map(|b| b.centre[0].abs()).fold(0.0, f64::max);
        let half = if bumps.is_empty() {
            s.domain.lx / 2.0
        } else {
            reach
        };
        let b: Vec<([f64; 3], f64)> = bumps.iter().map(|b| (b.centre, b.radius)).collect();
        ProfileGrid::with_bumps(-half, half, s.domain.ly, r_max, &b)
    }

    pub fn cell(&self) -> f64 {
        2.0 * self.r_max
    }

    pub fn nx(&self) -> usize {
        ((self.x_max - self.x_min) / self.cell()).ceil().max(1.0) as usize
    }

    /// Cells in y: ly / (2 r_max) rounded, of equal width ly / ny, so that they tile the depth.
    pub fn ny(&self) -> usize {
        (self.ly / self.cell()).round().max(1.0) as usize
    }

    fn cell_index(&self, x: f64, y: f64) -> Option<usize> {
        let i = ((x - self.x_min) / self.cell()).floor();
        // y is periodic (walls keep every centre inside [0, ly) anyway).
        let j = (y.rem_euclid(self.ly) / (self.ly / self.ny() as f64))
            .floor()
            .clamp(0.0, (self.ny() - 1) as f64);
        (i >= 0.0 && (i as usize) < self.nx()).then(|| i as usize * self.ny() + j as usize)
    }

    /// The profile of grains at `positions` with `radii` (lab frame); `floor_shift` moves the
    /// plate's floor in x (the plate's displacement), in whole cells, nearest.
    pub fn measure(&self, positions: &[[f32; 3]], radii: &[f32], floor_shift: f64) -> Profile {
        let (nx, ny) = (self.nx(), self.ny());
        let shift = (floor_shift / self.cell()).round() as isize;
        let mut top = vec![f64::NEG_INFINITY; nx * ny];
        for (i, t) in top.iter_mut().enumerate() {
            let src = (i / ny) as isize - shift;
            if src >= 0 && (src as usize) < nx {
                *t = self.floor[src as usize * ny + i % ny];
            } else {
                *t = self.floor[i];
            }
        }
        for (p, r) in positions.iter().zip(radii) {
            if let Some(k) = self.cell_index(p[0] as f64, p[1] as f64) {
                top[k] = top[k].max(p[2] as f64 + *r as f64);
            }
        }
        let z: Vec<f64> = (0..nx)
            .map(|i| top[i * ny..(i + 1) * ny].iter().sum::<f64>() / ny as f64)
            .collect();
        profile_of(self.x_min, self.cell(), z)
    }
}

/// H, W and span of a binned profile z (bins of width `cell` from `x0`).
pub fn profile_of(x0: f64, cell: f64, z: Vec<f64>) -> Profile {
    let zmin = z.iter().cloned().fold(f64::INFINITY, f64::min);
    let peak = peak_of(&z);
    let is_floor = |v: f64| v <= FLOOR_FACTOR * zmin;
    let (lo, hi) = span_around(&z, peak, |v| !is_floor(v));
    let empty = is_floor(z[peak]);
    let width = if empty {
        0.0
    } else {
        (hi - lo + 1) as f64 * cell
    };
    Profile {
        x0,
        cell,
        span: (lo, hi),
        height: z[peak] - zmin,
        width,
        centre: x0 + (lo + hi + 1) as f64 * cell / 2.0,
        z,
    }
}
