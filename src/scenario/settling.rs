//! The settling step: the solver that the quick settle and the study's preparation step with
//! (t < 0), apart from the driven run's.
//!
//! The time-step rule (`solver.dt_rule`, `step_rule`) sets the driven run's step only: it was
//! measured on a driven heap, not on a pour. Where the scenario's step is the rule's, the study's
//! preparation steps with the default's dt, substeps, soft CCD and contact damping, as the same
//! scenario without the rule does, so that a prepared heap (and its cache key) does not depend on
//! the drive's Gamma; the quick settle of a generated lattice takes the default's dt (its scene's
//! substeps, soft CCD and damping are the run's). `settle.dt`, where set, is the settling step
//! in either case.

use super::{step_rule, Scenario, Solver};

/// The solver of the time before t = 0: the scenario's, with the rule's step (where it is the
/// rule's) back at the default's and `dt_rule` off, at `settle.dt` where that is set.
pub fn solver(s: &Scenario) -> Solver {
    let mut solver = s.solver.clone();
    if step_rule::took_rule(s) {
        // The default's step (the row's Gamma is not read).
        step_rule::StepRow::default_at(0.0).set_on(&mut solver);
    }
    solver.dt_rule = false;
    if let Some(dt) = s.settle.dt {
        solver.dt = dt;
    }
    solver
}

/// The settling step, in sqrt(d/g): `settle.dt`, else the driven run's `solver.dt` (the
/// default's dt where that step is the rule's).
pub fn dt(s: &Scenario) -> f64 {
    solver(s).dt
}

/// Whether the settling step is the driven run's `solver.dt` itself (no `settle.dt`, and the
/// step is not the rule's), so that `solver.dt` must meet the settling limit too.
pub fn shares_solver_dt(s: &Scenario) -> bool {
    s.settle.dt.is_none() && !step_rule::took_rule(s)
}
