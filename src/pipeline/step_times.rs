//! Where a step's wall time goes: rapier's stages (from `PhysicsPipeline::counters`, the
//! `profiler` feature) and grainspread's own passes around them. Accumulated over a run; read
//! by `grainspread bench-scale`.

use rapier3d::counters::Counters;
use std::time::{Duration, Instant};

/// Accumulated wall time per stage, in seconds, and the number of steps they cover.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct StepTimes {
    pub steps: u64,
    /// The whole `PhysicsPipeline::step` (rapier's own step timer).
    pub rapier_step: f64,
    /// rapier: broad phase (BVH update and pair finding).
    pub broad_phase: f64,
    /// rapier: narrow phase (contact queries, manifolds and our contact hook calls).
    pub narrow_phase: f64,
    /// rapier: islands (construction and activation).
    pub islands: f64,
    /// rapier: persistent solver structures (contact graph reconciliation).
    pub constraints: f64,
    /// rapier: constraint solver and position update.
    pub solver: f64,
    /// rapier: CCD.
    pub ccd: f64,
    /// rapier: everything else in its step (user changes, body updates).
    pub rapier_other: f64,
    /// Ours, inside the narrow phase: the contact hook (`modify_solver_contacts`), summed over
    /// the threads that ran it (so it can exceed the narrow phase's wall time on 2 threads).
    pub hooks: f64,
    /// Ours: periodic images (ghost bookkeeping before the step, merge after it).
    pub periodic: f64,
    /// Ours: rolling resistance.
    pub rolling: f64,
    /// Ours: the watchdog's checks after every step.
    pub watchdog: f64,
    /// Ours: the basal force (lab momenta of all grains and of those above the cut, every step).
    pub basal: f64,
    /// Ours: building the frame and profile of an analysis sample (every T/8).
    pub sampling: f64,
    /// Ours: the MCAP log and the time series (every T/8).
    pub logging: f64,
    /// Ours: the live analysis (every T/8).
    pub analysis: f64,
}

/// Seconds since `t0`.
pub fn since(t0: Instant) -> f64 {
    t0.elapsed().as_secs_f64()
}

fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

impl StepTimes {
    /// Adds the stage timers of rapier's last step (rapier resets them every step).
    pub fn add_rapier(&mut self, c: &Counters) {
        let st = &c.stages;
        let step = secs(c.step_time());
        let bp = secs(c.cd.broad_phase_time.time()) + secs(c.cd.final_broad_phase_time.time());
        let np = secs(c.cd.narrow_phase_time.time());
        let islands = secs(st.island_construction_time.time());
        let constraints = secs(st.island_constraints_collection_time.time());
        let solver = secs(st.solver_time.time());
        let ccd = secs(st.ccd_time.time());
        self.rapier_step += step;
        self.broad_phase += bp;
        self.narrow_phase += np;
        self.islands += islands;
        self.constraints += constraints;
        self.solver += solver;
        self.ccd += ccd;
        self.rapier_other += (step - bp - np - islands - constraints - solver - ccd).max(0.0);
    }

    /// The stages as (name, seconds), rapier's first, in a fixed order.
    pub fn stages(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("rapier: broad phase", self.broad_phase),
            ("rapier: narrow phase (incl. hooks)", self.narrow_phase),
            ("rapier: islands", self.islands),
            ("rapier: solver graph", self.constraints),
            ("rapier: solver", self.solver),
            ("rapier: CCD", self.ccd),
            ("rapier: other", self.rapier_other),
            ("ours: hooks (thread time, inside narrow phase)", self.hooks),
            ("ours: periodic images", self.periodic),
            ("ours: rolling resistance", self.rolling),
            ("ours: watchdog", self.watchdog),
            ("ours: basal force", self.basal),
            ("ours: frame and profile", self.sampling),
            ("ours: logging (MCAP, CSV)", self.logging),
            ("ours: analysis", self.analysis),
        ]
    }
}
