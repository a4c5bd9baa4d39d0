//! Overlaps (penetration depths) of the rigid contacts, measured from the grains' positions.
//!
//! Rigid contacts should not overlap; rapier lets them overlap a little (`solver.allowed_overlap`
//! plus the error of the soft constraints). The overlap of grains i and j is
//! delta = r_i + r_j - |x_i - x_j| (> 0 when they overlap), in d; against the plate it is
//! r_i + R_b - |x_i - x_b| for a bump b, or r_i - (z_i - z_top) for the flat slab under it.
//! Measured with a cell list (cells of at least the largest grain diameter), O(N) per call.

use crate::geometry::Sphere;

/// The deepest overlap found, and where.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, Default)]
pub struct Peak {
    /// Overlap delta, in d (0 when nothing overlaps).
    pub overlap: f64,
    /// The grain (index in the scene's grain list).
    pub grain: usize,
    /// The other grain, for grain/grain overlaps.
    pub other: Option<usize>,
    /// Height of the contact above the plate: the grain's centre (grain/plate), the mean of
    /// the two centres (grain/grain); plate frame, in d.
    #[serde(default)]
    pub z: f64,
}

impl Peak {
    fn take(&mut self, overlap: f64, grain: usize, other: Option<usize>, z: f64) {
        if overlap > self.overlap {
            *self = Peak {
                overlap,
                grain,
                other,
                z,
            };
        }
    }

    /// The deeper of two peaks.
    pub fn max(self, o: Peak) -> Peak {
        if o.overlap > self.overlap {
            o
        } else {
            self
        }
    }
}

/// Overlap thresholds of [`OverlapCounts::above`], in d.
pub const OVERLAP_LEVELS: [f64; 5] = [0.002, 0.005, 0.01, 0.02, 0.05];

/// How many grain/grain pairs overlapped, and how deeply, summed over the measurements (pair
/// instants): the distribution behind the deepest overlap.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, Default)]
pub struct OverlapCounts {
    /// Pairs with delta > 0.
    pub touching: u64,
    /// Pairs with delta above each of [`OVERLAP_LEVELS`].
    pub above: [u64; 5],
}

impl OverlapCounts {
    fn add(&mut self, o: f64) {
        if o > 0.0 {
            self.touching += 1;
            for (n, &l) in self.above.iter_mut().zip(&OVERLAP_LEVELS) {
                *n += (o > l) as u64;
            }
        }
    }

    /// The share of touching pairs deeper than `OVERLAP_LEVELS[k]`, in per cent.
    pub fn percent_above(&self, k: usize) -> f64 {
        100.0 * self.above[k] as f64 / self.touching.max(1) as f64
    }

    fn sum(self, o: OverlapCounts) -> OverlapCounts {
        let mut above = self.above;
        for (a, b) in above.iter_mut().zip(o.above) {
            *a += b;
        }
        OverlapCounts {
            touching: self.touching + o.touching,
            above,
        }
    }
}

/// Deepest grain/grain and grain/plate overlaps at one instant (or over several: see `max`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, Default)]
pub struct Overlaps {
    pub grain_grain: Peak,
    pub grain_plate: Peak,
    /// The grain/grain overlaps' distribution.
    #[serde(default)]
    pub counts: OverlapCounts,
}

impl Overlaps {
    /// Elementwise deepest; the counts add up.
    pub fn max(self, o: Overlaps) -> Overlaps {
        Overlaps {
            grain_grain: self.grain_grain.max(o.grain_grain),
            grain_plate: self.grain_plate.max(o.grain_plate),
            counts: self.counts.sum(o.counts),
        }
    }
}

/// The plate as the overlap meter sees it, in the plate frame.
#[derive(Debug, Clone)]
pub struct PlateShape {
    /// Bumps (plate frame).
    pub bumps: Vec<Sphere>,
    /// Top of the flat slab under the bumps (0 for a smooth plate), in d.
    pub slab_top: f64,
}

/// Measures overlaps; keeps its buffers between calls.
#[derive(Debug, Clone)]
pub struct OverlapMeter {
    plate: PlateShape,
    /// Bumps in 2D (x, y) cells of `bump_cell`.
    bump_cell: f64,
    bump_origin: [f64; 2],
    bump_dims: [usize; 2],
    bump_start: Vec<u32>,
    bump_ids: Vec<u32>,
    r_max: f64,
    // grain cell list buffers
    start: Vec<u32>,
    ids: Vec<u32>,
    keys: Vec<u32>,
    sorted: Vec<[f64; 4]>,
}

/// At most this many cells in the grain cell list (the cell grows beyond: still correct).
const MAX_CELLS: f64 = 4.0e6;

impl OverlapMeter {
    /// A meter for grains of radius at most `r_max` on `plate`.
    pub fn new(plate: PlateShape, r_max: f64) -> OverlapMeter {
        let rb = plate.bumps.iter().map(|b| b.radius).fold(0.0, f64::max);
        let cell = (r_max + rb).max(1e-6);
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for b in &plate.bumps {
            for k in 0..2 {
                lo[k] = lo[k].min(b.centre[k]);
                hi[k] = hi[k].max(b.centre[k]);
            }
        }
        if plate.bumps.is_empty() {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        let dims = [
            ((hi[0] - lo[0]) / cell) as usize + 1,
            ((hi[1] - lo[1]) / cell) as usize + 1,
        ];
        let n = dims[0] * dims[1];
        let cell_of = |c: &[f64; 3]| {
            let i = ((c[0] - lo[0]) / cell) as usize;
            let j = ((c[1] - lo[1]) / cell) as usize;
            i.min(dims[0] - 1) * dims[1] + j.min(dims[1] - 1)
        };
        let mut count = vec![0u32; n + 1];
        for b in &plate.bumps {
            count[cell_of(&b.centre) + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut ids = vec![0u32; plate.bumps.len()];
        for (i, b) in plate.bumps.iter().enumerate() {
            let c = cell_of(&b.centre);
            ids[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        OverlapMeter {
            plate,
            bump_cell: cell,
            bump_origin: lo,
            bump_dims: dims,
            bump_start: count,
            bump_ids: ids,
            r_max,
            start: Vec::new(),
            ids: Vec::new(),
            keys: Vec::new(),
            sorted: Vec::new(),
        }
    }

    /// Deepest overlaps of grains at `centres` (plate frame: subtract the plate's x offset first)
    /// with radii `radii`.
    pub fn measure(&mut self, centres: &[[f64; 3]], radii: &[f64]) -> Overlaps {
        let mut out = Overlaps::default();
        self.grain_plate(centres, radii, &mut out.grain_plate);
        self.grain_grain(centres, radii, &mut out.grain_grain, &mut out.counts);
        out
    }

    fn grain_plate(&self, centres: &[[f64; 3]], radii: &[f64], peak: &mut Peak) {
        let p = &self.plate;
        let (cell, lo, dims) = (self.bump_cell, self.bump_origin, self.bump_dims);
        for (i, (c, &r)) in centres.iter().zip(radii).enumerate() {
            peak.take(r - (c[2] - p.slab_top), i, None, c[2]);
            if p.bumps.is_empty() || c[2] > cell + r {
                continue;
            }
            let fi = ((c[0] - lo[0]) / cell).floor() as i64;
            let fj = ((c[1] - lo[1]) / cell).floor() as i64;
            for ci in (fi - 1).max(0)..=(fi + 1).min(dims[0] as i64 - 1) {
                for cj in (fj - 1).max(0)..=(fj + 1).min(dims[1] as i64 - 1) {
                    let k = ci as usize * dims[1] + cj as usize;
                    for &b in
                        &self.bump_ids[self.bump_start[k] as usize..self.bump_start[k + 1] as usize]
                    {
                        let b = &p.bumps[b as usize];
                        let d = dist(c, &b.centre);
                        peak.take(r + b.radius - d, i, None, c[2]);
                    }
                }
            }
        }
    }

    fn grain_grain(
        &mut self,
        centres: &[[f64; 3]],
        radii: &[f64],
        peak: &mut Peak,
        counts: &mut OverlapCounts,
    ) {
        let n = centres.len();
        if n < 2 {
            return;
        }
        let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
        for c in centres {
            for k in 0..3 {
                if c[k].is_finite() {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
        }
        if lo[0] > hi[0] {
            return;
        }
        let mut cell = (2.0 * self.r_max).max(1e-6);
        let dims = loop {
            let d = [0, 1, 2].map(|k| ((hi[k] - lo[k]) / cell) as usize + 1);
            if (d[0] * d[1] * d[2]) as f64 <= MAX_CELLS {
                break d;
            }
            cell *= 2.0;
        };
        let cell_of = |c: &[f64; 3]| -> [usize; 3] {
            [0, 1, 2].map(|k| {
                let v = (c[k] - lo[k]) / cell;
                if v.is_finite() {
                    (v.max(0.0) as usize).min(dims[k] - 1)
                } else {
                    0
                }
            })
        };
        let flat = |q: [usize; 3]| (q[0] * dims[1] + q[1]) * dims[2] + q[2];
        let ncell = dims[0] * dims[1] * dims[2];
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        self.keys.clear();
        for c in centres {
            let k = flat(cell_of(c)) as u32;
            self.keys.push(k);
            self.start[k as usize + 1] += 1;
        }
        for k in 0..ncell {
            self.start[k + 1] += self.start[k];
        }
        self.ids.clear();
        self.ids.resize(n, 0);
        {
            let mut cursor: Vec<u32> = self.start[..ncell].to_vec();
            for (i, &k) in self.keys.iter().enumerate() {
                self.ids[cursor[k as usize] as usize] = i as u32;
                cursor[k as usize] += 1;
            }
        }
        // Grains sorted by cell, for locality.
        self.sorted.clear();
        self.sorted.extend(self.ids.iter().map(|&i| {
            let c = centres[i as usize];
            [c[0], c[1], c[2], radii[i as usize]]
        }));
        // Each pair once: the grain's own cell (later grains only) and the 13 cells "after" it.
        const HALF: [[i64; 3]; 13] = [
            [0, 0, 1],
            [0, 1, -1],
            [0, 1, 0],
            [0, 1, 1],
            [1, -1, -1],
            [1, -1, 0],
            [1, -1, 1],
            [1, 0, -1],
            [1, 0, 0],
            [1, 0, 1],
            [1, 1, -1],
            [1, 1, 0],
            [1, 1, 1],
        ];
        let mut best = (peak.overlap, usize::MAX, usize::MAX);
        for q0 in 0..dims[0] {
            for q1 in 0..dims[1] {
                for q2 in 0..dims[2] {
                    let k = flat([q0, q1, q2]);
                    let (s, e) = (self.start[k] as usize, self.start[k + 1] as usize);
                    if s == e {
                        continue;
                    }
                    for a in s..e {
                        let ga = self.sorted[a];
                        for b in a + 1..e {
                            let o = overlap4(&ga, &self.sorted[b]);
                            counts.add(o);
                            if o > best.0 {
                                best = (o, a, b);
                            }
                        }
                        for off in HALF {
                            let q = [q0 as i64 + off[0], q1 as i64 + off[1], q2 as i64 + off[2]];
                            if q[0] >= dims[0] as i64
                                || q[1] < 0
                                || q[1] >= dims[1] as i64
                                || q[2] < 0
                                || q[2] >= dims[2] as i64
                            {
                                continue;
                            }
                            let kk = flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                            for b in self.start[kk] as usize..self.start[kk + 1] as usize {
                                let o = overlap4(&ga, &self.sorted[b]);
                                counts.add(o);
                                if o > best.0 {
                                    best = (o, a, b);
                                }
                            }
                        }
                    }
                }
            }
        }
        if best.1 != usize::MAX {
            let (i, j) = (self.ids[best.1] as usize, self.ids[best.2] as usize);
            *peak = Peak {
                overlap: best.0,
                grain: i.min(j),
                other: Some(i.max(j)),
                z: 0.5 * (centres[i][2] + centres[j][2]),
            };
        }
    }
}

fn overlap4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[3] + b[3] - ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(centres: &[[f64; 3]], radii: &[f64]) -> f64 {
        let mut m = 0.0f64;
        for i in 0..centres.len() {
            for j in i + 1..centres.len() {
                m = m.max(radii[i] + radii[j] - dist(&centres[i], &centres[j]));
            }
        }
        m
    }

    /// n grains with centres uniform in x in (-box[0], box[0]), y in (0, box[1]), z in (0, box[2])
    /// and radii in (0.4, 0.6) d.
    fn random_grains(
        rng: &mut rand_pcg::Pcg64,
        n: usize,
        bx: [f64; 3],
    ) -> (Vec<[f64; 3]>, Vec<f64>) {
        use rand::Rng;
        let centres = (0..n)
            .map(|_| {
                [
                    rng.random_range(-bx[0]..bx[0]),
                    rng.random_range(0.0..bx[1]),
                    rng.random_range(0.0..bx[2]),
                ]
            })
            .collect();
        let radii = (0..n).map(|_| rng.random_range(0.4..0.6)).collect();
        (centres, radii)
    }

    #[test]
    fn cell_list_finds_the_same_deepest_overlap_as_all_pairs() {
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for trial in 0..20 {
            let (centres, radii) = random_grains(&mut rng, 300, [10.0, 4.0, 6.0]);
            let plate = PlateShape {
                bumps: vec![],
                slab_top: -100.0,
            };
            let mut m = OverlapMeter::new(plate, 0.6);
            let got = m.measure(&centres, &radii).grain_grain.overlap;
            assert!(
                (got - brute(&centres, &radii).max(0.0)).abs() < 1e-12,
                "trial {trial}"
            );
        }
    }

    #[test]
    fn the_counts_and_the_peak_height_are_those_of_all_pairs() {
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let n = 400;
        let (centres, radii) = random_grains(&mut rng, n, [6.0, 3.0, 4.0]);
        let mut want = OverlapCounts::default();
        let mut deepest = (0.0, 0.0);
        for i in 0..n {
            for j in i + 1..n {
                let o = radii[i] + radii[j] - dist(&centres[i], &centres[j]);
                want.add(o);
                if o > deepest.0 {
                    deepest = (o, 0.5 * (centres[i][2] + centres[j][2]));
                }
            }
        }
        let plate = PlateShape {
            bumps: vec![],
            slab_top: -100.0,
        };
        let mut m = OverlapMeter::new(plate, 0.6);
        let got = m.measure(&centres, &radii);
        assert!(want.touching > 100 && want.above[2] > 0, "{want:?}");
        assert_eq!(got.counts, want);
        assert!((got.grain_grain.z - deepest.1).abs() < 1e-12, "{got:?}");
        // Two measurements add up.
        let twice = got.max(m.measure(&centres, &radii));
        assert_eq!(twice.counts.touching, 2 * want.touching);
        assert_eq!(twice.counts.above[2], 2 * want.above[2]);
    }

    #[test]
    fn plate_overlap_against_slab_and_bump() {
        let plate = PlateShape {
            bumps: vec![Sphere {
                centre: [0.0, 0.5, 0.0],
                radius: 0.5,
            }],
            slab_top: -0.4,
        };
        let mut m = OverlapMeter::new(plate, 0.6);
        // Resting on the bump, 0.05 d into it.
        let o = m.measure(&[[0.0, 0.5, 0.95]], &[0.5]);
        assert!((o.grain_plate.overlap - 0.05).abs() < 1e-12, "{o:?}");
        // Between bumps, sitting 0.1 d into the slab.
        let o = m.measure(&[[5.0, 0.5, 0.0]], &[0.5]);
        assert!((o.grain_plate.overlap - 0.1).abs() < 1e-12, "{o:?}");
    }
}
