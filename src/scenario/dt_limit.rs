//! The largest stable time steps of a scenario: of the driven run, of the quick settle, and of
//! the preparation's stages after its pour.
//!
//! rapier detects contacts once per step (the substeps only iterate the solver), so two grains
//! closing at speed v overlap by up to about v dt before their contact acts. The limit keeps the
//! distance a grain covers in one step at the reference speed below a fixed fraction of the
//! smallest grain diameter:
//!
//!   dt_limit = DT_SAFETY d_min / v_ref * sqrt(min(substeps, 4) / 4),   at most 0.05,
//!
//! with two reference speeds, one per phase of a run:
//! - the driven run (`solver.dt`): v_drive = 2 a w, the largest relative speed of a grain at rest
//!   in the lab and the plate;
//! - settling a generated lattice and the study's preparation (`settle.dt`, default
//!   `solver.dt`): v_fall = sqrt(2 g h_drop), the speed of a grain falling from the top of the
//!   generated lattice (h_drop = its height above the plate, in d). A run that starts from a
//!   settled heap (heap file, LAMMPS data file) does not settle, so only v_drive applies.
//!
//! - the preparation's stages after its pour (`preparation.after_pour_dt`): v_shake = 2 a_s w_s,
//!   the compacting shake's largest speed (no grain moves faster once the pour has settled).
//!
//! The study's preparation (`start: Prepared`) steps at the settling step too (the pour, and the
//! later stages unless `preparation.after_pour_dt`). When settling uses
//! `solver.dt` (no `settle.dt`, no time-step rule: `settling`), `solver.dt` must meet both limits. Fewer
//! than 4 substeps overlap more at the same dt (measured), hence the square-root factor.
//! DT_SAFETY is calibrated by `grainspread stability` (validation/stability/stability.md): at dt_limit the
//! deepest overlap of a settling and driven heap stays below 0.05 d.

use super::{settling, Derived, Scenario, Start};
use serde::Serialize;

/// Fraction of d_min a grain may travel per step at the reference speed.
pub const DT_SAFETY: f64 = 0.13;
/// Above this no scenario is accepted (range check of solver.dt).
pub const DT_MAX: f64 = 0.05;

/// The stable time steps of a scenario and what they follow from.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct DtLimit {
    /// Largest accepted solver.dt, in sqrt(d/g) (the driven run's limit, and the settling
    /// limit too when settling uses solver.dt).
    pub dt: f64,
    /// Largest accepted settling step (`settle.dt`), in sqrt(d/g); None when the run does not
    /// settle (it starts from a heap file or a LAMMPS data file).
    pub settle_dt: Option<f64>,
    /// Reference speed of solver.dt's limit, in sqrt(g d).
    pub v_ref: f64,
    /// 2 a w, in sqrt(g d).
    pub v_drive: f64,
    /// sqrt(2 g h_drop), in sqrt(g d).
    pub v_fall: f64,
    /// Smallest grain diameter, in d.
    pub d_min: f64,
    /// Largest accepted `preparation.after_pour_dt` (the stages after the pour), in sqrt(d/g):
    /// the rule at the preparation's shake speed `v_shake`.
    pub after_pour_dt: f64,
    /// The preparation's shake speed 2 a_s w_s = 2 sqrt(Gamma_s a_s g), in sqrt(g d).
    pub v_shake: f64,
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
        let d_min = s.grains.diameter_min;
        let limit_at = |v: f64, substeps: u32| {
            let sub = (substeps.clamp(1, 4) as f64 / 4.0).sqrt();
            (DT_SAFETY * d_min / v.max(1e-9) * sub).min(DT_MAX)
        };
        let limit = |v: f64| limit_at(v, s.solver.substeps);
        // The quick settle and the study's preparation step with the settling solver (settle.dt,
        // else solver.dt; the default's step where the run's is the time-step rule's).
        let settles = matches!(s.start, Start::Generated | Start::Prepared);
        let settling = settling::solver(s);
        let shared = settles && settling::shares_solver_dt(s);
        let v_ref = if shared { v_drive.max(v_fall) } else { v_drive };
        let p = &s.preparation;
        let v_shake = 2.0 * (p.shake_gamma * p.shake_amplitude).max(0.0).sqrt();
        DtLimit {
            dt: limit(v_ref),
            settle_dt: settles.then(|| limit_at(v_fall, settling.substeps)),
            v_ref,
            v_drive,
            v_fall,
            d_min,
            after_pour_dt: limit(v_shake),
            v_shake,
        }
    }

    /// The refused field and why, if a time step of `s` is beyond its limit.
    pub fn refusal(&self, s: &Scenario) -> Option<(&'static str, String)> {
        let dt = s.solver.dt;
        if dt > self.dt * (1.0 + 1e-9) {
            let what = if self.v_ref > self.v_drive {
                "; settling uses solver.dt: a smaller settle.dt lets the driven run take up to the drive's limit"
            } else {
                ""
            };
            return Some((
                "solver.dt",
                format!(
                    "value {dt} is beyond the stable time step of this scenario; allowed: (0, {:.4}] \
                     (dt_limit = {DT_SAFETY} d_min / v_ref x sqrt(min(substeps, 4) / 4) with d_min = {}, \
                     v_ref = {:.3} (2 a w = {:.3}, sqrt(2 g h_drop) = {:.3}), substeps = {}{what}; see docs/speed.md)",
                    self.dt, self.d_min, self.v_ref, self.v_drive, self.v_fall, s.solver.substeps
                ),
            ));
        }
        if let Some(adt) = s.preparation.after_pour_dt {
            if adt > self.after_pour_dt * (1.0 + 1e-9) {
                return Some((
                    "preparation.after_pour_dt",
                    format!(
                        "value {adt} is beyond the stable step of the preparation after its pour; \
                         allowed: (0, {:.4}] (DT_SAFETY d_min / v_shake x sqrt(min(substeps, 4) / 4) \
                         with d_min = {}, v_shake = 2 sqrt(shake_gamma shake_amplitude) = {:.3}, \
                         substeps = {})",
                        self.after_pour_dt, self.d_min, self.v_shake, s.solver.substeps
                    ),
                ));
            }
        }
        let Some(lim) = self.settle_dt else {
            return None;
        };
        let sdt = settling::dt(s);
        let unset = if s.settle.dt.is_none() {
            " (unset: the default's step, as solver.dt is the time-step rule's)"
        } else {
            ""
        };
        (sdt > lim * (1.0 + 1e-9)).then(|| {
            (
                "settle.dt",
                format!(
                    "value {sdt}{unset} is beyond the stable settling step of this scenario; allowed: (0, {lim:.4}] \
                     (DT_SAFETY d_min / sqrt(2 g h_drop) x sqrt(min(substeps, 4) / 4) with d_min = {}, \
                     sqrt(2 g h_drop) = {:.3}: the fall from the generated lattice's top)",
                    self.d_min, self.v_fall
                ),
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
