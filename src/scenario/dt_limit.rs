//! The largest stable time step of a scenario.
//!
//! rapier detects contacts once per step (the substeps only iterate the solver), so two grains
//! closing at speed v overlap by up to about v dt before their contact acts. The limit keeps the
//! distance a grain covers in one step at the scenario's reference speed below a fixed fraction
//! of the smallest grain diameter:
//!
//!   dt_limit = DT_SAFETY d_min / v_ref * sqrt(min(substeps, 4) / 4),   at most 0.05,
//!
//! with v_ref = max(2 a w, sqrt(2 g h_drop)): the largest relative speed of a grain and the
//! plate under the drive, and the speed of a grain falling from the top of the generated
//! lattice (h_drop = its height above the plate, in d). Fewer than 4 substeps overlap more at
//! the same dt (measured), hence the square-root factor. DT_SAFETY is calibrated by
//! `grainspread stability` (validation/stability.md): at dt_limit the deepest overlap of a
//! settling and driven heap stays below 0.05 d.

use super::{Derived, Scenario};
use serde::Serialize;

/// Fraction of d_min a grain may travel per step at the reference speed.
pub const DT_SAFETY: f64 = 0.13;
/// Above this no scenario is accepted (range check of solver.dt).
pub const DT_MAX: f64 = 0.05;

/// The stable time step of a scenario and what it follows from.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct DtLimit {
    /// Largest accepted solver.dt, in sqrt(d/g).
    pub dt: f64,
    /// Reference speed v_ref, in sqrt(g d).
    pub v_ref: f64,
    /// 2 a w, in sqrt(g d).
    pub v_drive: f64,
    /// sqrt(2 g h_drop), in sqrt(g d).
    pub v_fall: f64,
    /// Smallest grain diameter, in d.
    pub d_min: f64,
}

impl DtLimit {
    pub fn of(s: &Scenario) -> DtLimit {
        let der = Derived::of(s);
        Self::from_derived(s, &der)
    }

    pub(crate) fn from_derived(s: &Scenario, der: &Derived) -> DtLimit {
        let v_drive = 2.0 * s.drive.amplitude * der.omega;
        let h_drop = der.heap_lattice_height + der.plate_top + s.grains.diameter_max;
        let v_fall = (2.0 * h_drop.max(0.0)).sqrt();
        let v_ref = v_drive.max(v_fall).max(1e-9);
        let d_min = s.grains.diameter_min;
        let sub = (s.solver.substeps.clamp(1, 4) as f64 / 4.0).sqrt();
        let dt = (DT_SAFETY * d_min / v_ref * sub).min(DT_MAX);
        DtLimit {
            dt,
            v_ref,
            v_drive,
            v_fall,
            d_min,
        }
    }

    /// The refusal of `s`'s time step, if it is beyond the limit.
    pub fn refusal(&self, s: &Scenario) -> Option<String> {
        let dt = s.solver.dt;
        (dt > self.dt * (1.0 + 1e-9)).then(|| {
            format!(
                "value {dt} is beyond the stable time step of this scenario; allowed: (0, {:.4}] \
                 (dt_limit = {DT_SAFETY} d_min / v_ref x sqrt(min(substeps, 4) / 4) with d_min = {}, \
                 v_ref = max(2 a w = {:.3}, sqrt(2 g h_drop) = {:.3}), substeps = {}; see README, Stability)",
                self.dt, self.d_min, self.v_drive, self.v_fall, s.solver.substeps
            )
        })
    }

    /// A warning when dt is within 10 % of the limit.
    pub fn warning(&self, s: &Scenario) -> Option<String> {
        let dt = s.solver.dt;
        (dt > 0.9 * self.dt && dt <= self.dt * (1.0 + 1e-9)).then(|| {
            format!(
                "solver.dt = {dt} is within 10 % of the stable limit {:.4} of this scenario",
                self.dt
            )
        })
    }
}
