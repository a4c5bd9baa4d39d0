//! What `bench-basal` measures, the same way for both codes: phase-resolved means over the
//! measured periods of the bottom layer's slip, the grain/plate contacts' sliding, the plate's
//! force, the kinetic energy, and the granular temperature against height.
//!
//! Phase: phi = (t / T) mod 1, in [`PHASES`] bins centred on k / PHASES. Grain snapshots are
//! taken at the bins' centres; per-step quantities (ours) go to the nearest bin. Only the grains
//! in the central part of the layer, |x| < `x_half` (lab frame), enter the grain quantities; the
//! plate's force is on all grains (momentum balance in both codes).

use serde::Serialize;

/// Phase bins per period.
pub const PHASES: usize = 16;

/// A contact slides when its tangential force is at least this share of its cap (the peer's:
/// mu_p F_n).
pub const SLIDING: f64 = 0.99;

/// A contact's tangential force is above Coulomb's when above this multiple of mu_p F_n (only
/// rigid contacts with a raised friction cap can be).
pub const ABOVE_COULOMB: f64 = 1.01;

/// Height bins of the granular temperature, in d.
pub const DZ: f64 = 1.0;

/// How the phase and the regions are defined for one case.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Measure {
    /// Period T = 2 pi / w, in sqrt(d/g).
    pub period: f64,
    /// Angular frequency w, in sqrt(g/d).
    pub omega: f64,
    /// Plate amplitude a, in d.
    pub amplitude: f64,
    /// Measured from t = transient periods x T on.
    pub transient: f64,
    /// A grain is in the bottom layer when its centre is below this height (plate spheres'
    /// centres at z = 0), in d: the mean bump radius + the scenario's `analysis.friction_cut`.
    pub z_bottom: f64,
    /// The central part of the layer: |x| below this, in d (lab frame).
    pub x_half: f64,
}

impl Measure {
    /// The phase bin nearest to time t, and whether t is measured.
    pub fn bin(&self, t: f64) -> Option<usize> {
        if t < self.transient * self.period - 1e-9 {
            return None;
        }
        let phi = (t / self.period).rem_euclid(1.0);
        Some(((phi * PHASES as f64).round() as usize) % PHASES)
    }

    /// The plate's velocity a w cos(w t), in sqrt(g d).
    pub fn plate_velocity(&self, t: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * t).cos()
    }
}

/// One grain as a snapshot holds it (lab frame).
#[derive(Debug, Clone, Copy)]
pub struct Grain {
    pub x: [f64; 3],
    pub v: [f64; 3],
    pub w: [f64; 3],
    /// Radius, in d.
    pub r: f64,
    /// Mass, in m.
    pub m: f64,
}

/// Sums over the measured periods, per phase bin.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Accum {
    pub slip: [f64; PHASES],
    pub slip_n: [u64; PHASES],
    pub ke_t: [f64; PHASES],
    pub ke_r: [f64; PHASES],
    pub ke_n: [u64; PHASES],
    pub contacts: [u64; PHASES],
    pub sliding: [u64; PHASES],
    /// Sum of |F_t| / (mu_p F_n) over the contacts.
    pub mobilised: [f64; PHASES],
    pub above: [u64; PHASES],
    /// Grain/plate pairs that bore load this step but not the step before (ours only).
    pub new_pairs: [u64; PHASES],
    /// Grain/plate contacts whose friction cap the hook raised above mu_p (ours only).
    pub raised: [u64; PHASES],
    pub fx: [f64; PHASES],
    pub abs_fx: [f64; PHASES],
    pub fz: [f64; PHASES],
    pub f_n: [u64; PHASES],
    /// Sum of |v - <v>_bin|^2 per height bin, and the grains counted.
    pub tg: Vec<f64>,
    pub tg_n: Vec<u64>,
    pub snapshots: u64,
}

impl Accum {
    /// One snapshot of all grains at time t.
    pub fn snapshot(&mut self, m: &Measure, t: f64, grains: &[Grain]) {
        let Some(b) = m.bin(t) else { return };
        self.snapshots += 1;
        let vp = m.plate_velocity(t);
        let mut bins: Vec<(f64, [f64; 3], Vec<[f64; 3]>)> = Vec::new();
        for g in grains.iter().filter(|g| g.x[0].abs() < m.x_half) {
            if g.x[2] < m.z_bottom {
                self.slip[b] += g.v[0] - vp;
                self.slip_n[b] += 1;
            }
            let v2: f64 = g.v.iter().map(|c| c * c).sum();
            let w2: f64 = g.w.iter().map(|c| c * c).sum();
            self.ke_t[b] += 0.5 * g.m * v2;
            self.ke_r[b] += 0.5 * 0.4 * g.m * g.r * g.r * w2;
            self.ke_n[b] += 1;
            let k = (g.x[2].max(0.0) / DZ) as usize;
            if bins.len() <= k {
                bins.resize(k + 1, (0.0, [0.0; 3], Vec::new()));
            }
            bins[k].0 += 1.0;
            for c in 0..3 {
                bins[k].1[c] += g.v[c];
            }
            bins[k].2.push(g.v);
        }
        if self.tg.len() < bins.len() {
            self.tg.resize(bins.len(), 0.0);
            self.tg_n.resize(bins.len(), 0);
        }
        for (k, (n, sum, vs)) in bins.iter().enumerate() {
            if *n < 2.0 {
                continue;
            }
            let mean = sum.map(|s| s / n);
            for v in vs {
                self.tg[k] += (0..3).map(|c| (v[c] - mean[c]).powi(2)).sum::<f64>();
            }
            self.tg_n[k] += vs.len() as u64;
        }
    }

    /// One grain/plate contact at time t: |F_t| / (mu_p F_n); whether it slides (its friction
    /// at its cap); whether the pair is new; whether its friction cap was raised above mu_p.
    pub fn contact(
        &mut self,
        m: &Measure,
        t: f64,
        ratio: f64,
        sliding: bool,
        new: bool,
        raised: bool,
    ) {
        let Some(b) = m.bin(t) else { return };
        self.contacts[b] += 1;
        self.mobilised[b] += ratio;
        self.sliding[b] += sliding as u64;
        self.above[b] += (ratio > ABOVE_COULOMB) as u64;
        self.new_pairs[b] += new as u64;
        self.raised[b] += raised as u64;
    }

    /// The plate's mean force on the grains over a short window centred at t, in m g.
    pub fn force(&mut self, m: &Measure, t: f64, fx: f64, fz: f64) {
        let Some(b) = m.bin(t) else { return };
        self.fx[b] += fx;
        self.abs_fx[b] += fx.abs();
        self.fz[b] += fz;
        self.f_n[b] += 1;
    }

    /// The means.
    pub fn summary(&self) -> Summary {
        let per = |s: &[f64; PHASES], n: &[u64; PHASES]| -> Vec<f64> {
            (0..PHASES)
                .map(|b| {
                    if n[b] > 0 {
                        s[b] / n[b] as f64
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        };
        let share = |s: &[u64; PHASES], n: &[u64; PHASES]| -> Vec<f64> {
            (0..PHASES)
                .map(|b| {
                    if n[b] > 0 {
                        s[b] as f64 / n[b] as f64
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        };
        let total = |s: &[u64; PHASES]| s.iter().sum::<u64>() as f64;
        let sumf = |s: &[f64; PHASES]| s.iter().sum::<f64>();
        let slip = per(&self.slip, &self.slip_n);
        let fx = per(&self.fx, &self.f_n);
        let fz = per(&self.fz, &self.f_n);
        let mu_phase = fx.iter().zip(&fz).map(|(a, b)| a / b).collect();
        let slip_rms = (slip
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| v * v)
            .sum::<f64>()
            / slip.iter().filter(|v| v.is_finite()).count().max(1) as f64)
            .sqrt();
        let tg_profile: Vec<(f64, f64, u64)> = self
            .tg
            .iter()
            .zip(&self.tg_n)
            .enumerate()
            .filter(|(_, (_, n))| **n > 0)
            .map(|(k, (s, n))| ((k as f64 + 0.5) * DZ, s / (3.0 * *n as f64), *n))
            .collect();
        let tg_n: u64 = self.tg_n.iter().sum();
        Summary {
            slip_rms,
            sliding: total(&self.sliding) / total(&self.contacts),
            mobilised: sumf(&self.mobilised) / total(&self.contacts),
            above_coulomb: total(&self.above) / total(&self.contacts),
            new_pairs: total(&self.new_pairs) / total(&self.contacts),
            raised_cap: total(&self.raised) / total(&self.contacts),
            contacts_per_snapshot: total(&self.contacts),
            mu_plate: sumf(&self.abs_fx) / sumf(&self.fz),
            ke_t: sumf(&self.ke_t) / total(&self.ke_n),
            ke_r: sumf(&self.ke_r) / total(&self.ke_n),
            tg: self.tg.iter().sum::<f64>() / (3.0 * tg_n.max(1) as f64),
            slip,
            sliding_phase: share(&self.sliding, &self.contacts),
            mu_phase,
            fz_phase: fz,
            ke_t_phase: per(&self.ke_t, &self.ke_n),
            tg_profile,
        }
    }
}

/// One run's means (all in the units of the study: d, m, g).
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct Summary {
    /// RMS over the phase of the bottom layer's mean v_x - v_plate, in sqrt(g d).
    pub slip_rms: f64,
    /// Share of grain/plate contacts at the Coulomb cap (|F_t| >= 0.99 mu_p F_n).
    pub sliding: f64,
    /// Mean friction mobilised at the grain/plate contacts, <|F_t| / (mu_p F_n)>.
    #[serde(default)]
    pub mobilised: f64,
    /// Share of grain/plate contacts above Coulomb's cap (|F_t| > 1.01 mu_p F_n).
    pub above_coulomb: f64,
    /// Share of grain/plate contacts new this step (ours; 0 for the peer).
    pub new_pairs: f64,
    /// Share of grain/plate contacts with a friction cap raised above mu_p (ours; 0 for the peer).
    #[serde(default)]
    pub raised_cap: f64,
    /// Grain/plate contacts counted (pair-steps for ours, pair-snapshots for the peer).
    pub contacts_per_snapshot: f64,
    /// <|F_x|> / <F_z> of the plate's force on all grains.
    pub mu_plate: f64,
    /// Translational and rotational kinetic energy per grain (central part), in m g d.
    pub ke_t: f64,
    pub ke_r: f64,
    /// Granular temperature <|v - <v>_z|^2> / 3 over the central column, in g d.
    pub tg: f64,
    /// Per phase bin: the bottom layer's mean v_x - v_plate, in sqrt(g d).
    pub slip: Vec<f64>,
    pub sliding_phase: Vec<f64>,
    /// Per phase bin: <F_x> / <F_z>.
    pub mu_phase: Vec<f64>,
    pub fz_phase: Vec<f64>,
    pub ke_t_phase: Vec<f64>,
    /// (height of the bin's middle in d, T_g in g d, grains counted).
    pub tg_profile: Vec<(f64, f64, u64)>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m() -> Measure {
        Measure {
            period: 2.0,
            omega: std::f64::consts::PI,
            amplitude: 1.0,
            transient: 1.0,
            z_bottom: 1.3,
            x_half: 10.0,
        }
    }

    #[test]
    fn phases_and_transient() {
        let m = m();
        assert_eq!(m.bin(1.9), None);
        assert_eq!(m.bin(2.0), Some(0));
        assert_eq!(m.bin(2.0 + 2.0 / 16.0), Some(1));
        assert_eq!(m.bin(3.99), Some(0));
    }

    #[test]
    fn a_grain_moving_with_the_plate_does_not_slip() {
        let m = m();
        let mut a = Accum::default();
        for k in 0..16 {
            let t = 2.0 + k as f64 * 2.0 / 16.0;
            let g = |vx: f64, z: f64| Grain {
                x: [0.0, 0.0, z],
                v: [vx, 0.0, 0.0],
                w: [0.0; 3],
                r: 0.5,
                m: 1.0,
            };
            let vp = m.plate_velocity(t);
            // One bottom grain riding the plate, one above at rest in the lab, one out of the centre.
            a.snapshot(
                &m,
                t,
                &[
                    g(vp, 0.8),
                    g(0.0, 1.8),
                    Grain {
                        x: [20.0, 0.0, 0.8],
                        ..g(5.0, 0.8)
                    },
                ],
            );
            a.force(&m, t, if k < 8 { 0.3 } else { -0.3 }, 1.0);
            a.contact(
                &m,
                t,
                if k % 2 == 0 { 1.0 } else { 0.5 },
                k % 2 == 0,
                k == 0,
                false,
            );
        }
        let s = a.summary();
        assert!(s.slip_rms < 1e-12, "{}", s.slip_rms);
        assert!((s.sliding - 0.5).abs() < 1e-12);
        assert!((s.mu_plate - 0.3).abs() < 1e-12);
        assert!((s.new_pairs - 1.0 / 16.0).abs() < 1e-12);
        // Two grains per snapshot in the centre, in different height bins: T_g 0.
        assert!(s.tg.abs() < 1e-12);
        assert!(s.ke_t > 0.0);
    }
}
