//! The plate's force on the grains, and the effective basal friction mu = tau / P.
//!
//! The force comes from momentum balance, exactly at the solver's velocity level: over a step,
//! F_plate = dP/dt + M g z_hat, P the grains' total lab-frame momentum and M their mass (the y
//! walls are frictionless, so they add nothing in x and z). It is accumulated per analysis interval
//! (T/8): the mean of F_x, of |F_x| and of F_z, per-step values.
//!
//! **Where the base is.** On a bumpy plate the lowest grains sit in the pockets between the bumps
//! and move with the plate; their inertia, (their mass) x (the plate's acceleration a w^2), is
//! part of the plate's force but not of any sliding. In the study's 29 d heap they are ~4 % of the
//! mass; in a 5 d reduced heap ~30 %, enough to lift <|F_x|>/<F_z> above mu_p at Gamma >= 1.5.
//! So the meter also measures the force on the grains whose centres lie above a cut plane
//! z_cut = (mean bump radius) + `friction_cut` d (scenario `analysis.friction_cut`, default
//! 0.8: above the pocket layer, below the next), taken afresh each interval: the shear the droplet
//! above the bottom layer receives from the bottom layer and the plate. `mu` uses it; `mu_plate`
//! is the same ratio from the plate's force on all grains.
//!
//! **Definition of mu.** The shear oscillates with the plate and its mean over whole periods is
//! about zero (the droplet's momentum stays bounded), so a signed ratio says nothing. The study
//! sees the droplet as a solid mass sliding on the plate; we take the magnitude of the shear it
//! transmits: mu = <|F_x|> / <F_z>, both averaged over the two periods ending at t (per-step
//! |F_x|, so no cancellation inside an interval). For a rigid block sliding under Coulomb
//! friction mu_p this is mu_p exactly while it slides, and less while it sticks to the plate.

use serde::{Deserialize, Serialize};

/// Mean plate force on the grains over one analysis interval, in m g.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct BasalForce {
    /// Mean F_x.
    pub fx: f64,
    /// Mean |F_x| (per step).
    pub abs_fx: f64,
    /// Mean F_z (normal load).
    pub fz: f64,
    /// Length of the interval, in sqrt(d/g).
    pub duration: f64,
    /// The same force on the grains above the cut plane (see the module doc), when measured.
    #[serde(default)]
    pub above: Option<AboveCut>,
}

/// Mean force on the grains above the cut plane over one interval, in m g.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct AboveCut {
    /// Mean F_x.
    pub fx: f64,
    /// Mean |F_x| (per step).
    pub abs_fx: f64,
    /// Mean F_z: the weight of the grains above the cut, on average.
    pub fz: f64,
}

impl From<BasalForce> for AboveCut {
    /// The forces of a meter run on the grains above the cut (its duration is the plate's).
    fn from(b: BasalForce) -> AboveCut {
        AboveCut {
            fx: b.fx,
            abs_fx: b.abs_fx,
            fz: b.fz,
        }
    }
}

/// Accumulates the per-step plate force from the grains' total momentum.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct BasalForceMeter {
    last: Option<[f64; 3]>,
    sum_fx: f64,
    sum_abs_fx: f64,
    sum_fz: f64,
    duration: f64,
}

impl BasalForceMeter {
    pub fn new() -> BasalForceMeter {
        BasalForceMeter::default()
    }

    /// Restarts from the momentum `p` (lab frame) without counting a step.
    pub fn reset(&mut self, p: [f64; 3]) {
        self.last = Some(p);
    }

    /// After a step of `dt`: total lab momentum `p`, total mass `mass` (g = 1 downwards).
    pub fn step(&mut self, p: [f64; 3], mass: f64, dt: f64) {
        if let Some(q) = self.last {
            let fx = (p[0] - q[0]) / dt;
            let fz = (p[2] - q[2]) / dt + mass;
            self.sum_fx += fx * dt;
            self.sum_abs_fx += fx.abs() * dt;
            self.sum_fz += fz * dt;
            self.duration += dt;
        }
        self.last = Some(p);
    }

    /// The interval's means since the last call; starts a new interval.
    pub fn take(&mut self) -> Option<BasalForce> {
        if self.duration <= 0.0 {
            return None;
        }
        let d = self.duration;
        let out = BasalForce {
            fx: self.sum_fx / d,
            abs_fx: self.sum_abs_fx / d,
            fz: self.sum_fz / d,
            duration: d,
            above: None,
        };
        self.sum_fx = 0.0;
        self.sum_abs_fx = 0.0;
        self.sum_fz = 0.0;
        self.duration = 0.0;
        Some(out)
    }
}

/// mu = sum |F_x| dt / sum F_z dt over the given intervals, from the force above the cut plane
/// where every interval has it, else from the plate's force; None without load.
pub fn mu_of(intervals: &[BasalForce]) -> Option<f64> {
    if intervals.iter().all(|b| b.above.is_some()) {
        let a = |b: &BasalForce| b.above.unwrap_or_default();
        let shear: f64 = intervals.iter().map(|b| a(b).abs_fx * b.duration).sum();
        let load: f64 = intervals.iter().map(|b| a(b).fz * b.duration).sum();
        return (load > 0.0).then(|| shear / load);
    }
    mu_plate_of(intervals)
}

/// mu from the plate's force on all grains (bottom layer's inertia included).
pub fn mu_plate_of(intervals: &[BasalForce]) -> Option<f64> {
    let shear: f64 = intervals.iter().map(|b| b.abs_fx * b.duration).sum();
    let load: f64 = intervals.iter().map(|b| b.fz * b.duration).sum();
    (load > 0.0).then(|| shear / load)
}

impl BasalForce {
    /// The means over two consecutive intervals together.
    pub fn merge(a: Option<BasalForce>, b: Option<BasalForce>) -> Option<BasalForce> {
        match (a, b) {
            (Some(a), Some(b)) => {
                let d = a.duration + b.duration;
                let w = |x: f64, y: f64| (x * a.duration + y * b.duration) / d;
                let above = match (a.above, b.above) {
                    (Some(p), Some(q)) => Some(AboveCut {
                        fx: w(p.fx, q.fx),
                        abs_fx: w(p.abs_fx, q.abs_fx),
                        fz: w(p.fz, q.fz),
                    }),
                    _ => None,
                };
                Some(BasalForce {
                    fx: w(a.fx, b.fx),
                    abs_fx: w(a.abs_fx, b.abs_fx),
                    fz: w(a.fz, b.fz),
                    duration: d,
                    above,
                })
            }
            (x, None) | (None, x) => x,
        }
    }
}
