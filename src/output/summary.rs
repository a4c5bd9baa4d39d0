//! `<name>.summary.json` and the closing lines printed after a run.

use crate::analysis::overlap::Overlaps;
use serde::{Deserialize, Serialize};
use std::fmt;

/// How the settling went.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SettleReport {
    /// Simulated settling time, in sqrt(d/g).
    pub time: f64,
    pub steps: u64,
    /// Kinetic energy per grain at the end, in m g d.
    pub ke_per_grain: f64,
    /// Whether the threshold was reached (else max_time ended it).
    pub converged: bool,
    /// Deepest overlaps while settling, in d.
    pub max_overlap: Overlaps,
}

/// H and W at one instant.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
pub struct Shape {
    /// t / T.
    pub t_over_period: f64,
    /// Height H, in d.
    pub height: f64,
    /// Contact width W, in d.
    pub width: f64,
}

/// What a run did, as numbers.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct RunSummary {
    pub name: String,
    pub n_grains: usize,
    pub n_plate_spheres: usize,
    pub start: Shape,
    pub end: Shape,
    /// Driven steps done and planned.
    pub steps: u64,
    pub steps_planned: u64,
    pub periods_done: f64,
    pub settle: Option<SettleReport>,
    /// Wall-clock seconds: settling, driven run, total.
    pub settle_wall_s: f64,
    pub run_wall_s: f64,
    pub wall_s: f64,
    /// Driven steps per wall second.
    pub steps_per_s: f64,
    /// Wall microseconds per grain and driven step.
    pub us_per_grain_step: f64,
    pub frames: u64,
    pub samples: u64,
    pub mcap_bytes_per_frame: f64,
    /// Deepest grain/grain and grain/plate overlaps of the driven run (checked every step), in d.
    pub max_overlap: Overlaps,
    /// Deepest overlaps after the first period (the start-up transient left out), in d.
    pub max_overlap_after_first_period: Overlaps,
    /// Whether Ctrl-C ended the run early.
    pub interrupted: bool,
    /// Why the run stopped early to be resumed from its checkpoint (a wall-time limit, a
    /// signal); None when it ran to its end.
    #[serde(default)]
    pub stopped: Option<String>,
    /// The times t (sqrt(d/g)) at which a run relay carried the run to another folder or
    /// machine (`grainspread relay`): its MCAP log begins again at the last one, its live
    /// analysis and time series cover the whole run.
    #[serde(default)]
    pub relays: Vec<f64>,
    /// Why the run stopped early, if the physics failed.
    pub error: Option<String>,
    pub files: Vec<String>,
}

impl fmt::Display for RunSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "grainspread run '{}': {} grains on {} plate spheres",
            self.name, self.n_grains, self.n_plate_spheres
        )?;
        if let Some(s) = &self.settle {
            writeln!(
                f,
                "  settling : {:.1} time units, KE/grain {:.2e} ({}), {:.1} s wall",
                s.time,
                s.ke_per_grain,
                if s.converged {
                    "below threshold"
                } else {
                    "max_time reached"
                },
                self.settle_wall_s
            )?;
        }
        writeln!(
            f,
            "  start    : t/T = {:6.2}  H = {:7.3} d  W = {:8.3} d",
            self.start.t_over_period, self.start.height, self.start.width
        )?;
        writeln!(
            f,
            "  end      : t/T = {:6.2}  H = {:7.3} d  W = {:8.3} d",
            self.end.t_over_period, self.end.height, self.end.width
        )?;
        writeln!(
            f,
            "  speed    : {} steps in {:.1} s wall ({:.1} s total), {:.1} steps/s, {:.2} us per grain-step",
            self.steps, self.run_wall_s, self.wall_s, self.steps_per_s, self.us_per_grain_step
        )?;
        writeln!(
            f,
            "  log      : {} frames, {} samples, {:.0} MCAP bytes per frame",
            self.frames, self.samples, self.mcap_bytes_per_frame
        )?;
        if let Some(last) = self.relays.last() {
            let at: Vec<String> = self.relays.iter().map(|t| format!("{t:.2}")).collect();
            writeln!(
                f,
                "  relayed  : carried by relays at t = {}; the MCAP log here begins at t = {last:.2} \
                 (the analysis and time series cover the whole run)",
                at.join(", ")
            )?;
        }
        let o = &self.max_overlap;
        writeln!(
            f,
            "  overlap  : deepest grain/grain {:.4} d (grains {} and {}), grain/plate {:.4} d (grain {})",
            o.grain_grain.overlap,
            o.grain_grain.grain,
            o.grain_grain.other.unwrap_or(0),
            o.grain_plate.overlap,
            o.grain_plate.grain
        )?;
        if self.interrupted {
            writeln!(
                f,
                "  INTERRUPTED at t/T = {:.3} (step {} of {}); files are complete up to there",
                self.periods_done, self.steps, self.steps_planned
            )?;
        }
        if let Some(why) = &self.stopped {
            writeln!(
                f,
                "  STOPPED TO RESUME at t/T = {:.3} (step {} of {}) by {why}; files are complete up \
                 to there, and the checkpoint goes on from there",
                self.periods_done, self.steps, self.steps_planned
            )?;
        }
        if let Some(e) = &self.error {
            writeln!(f, "  STOPPED: {e}")?;
        }
        writeln!(f, "  outputs  :")?;
        for p in &self.files {
            writeln!(f, "    {p}")?;
        }
        Ok(())
    }
}
