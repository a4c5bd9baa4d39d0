//! How to prepare, why a preparation stopped, and what it reports (stages, KE log, final heap).

use crate::output::prep_log::KeSample;
use crate::pipeline::simulation::SimError;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The protocol's stages, in order.
pub const STAGES: [&str; 5] = ["pour", "shake", "relax", "open", "final"];

/// A stage's name read back from a checkpoint, as its `STAGES` entry.
fn stage_of<E: serde::de::Error>(name: &str) -> Result<&'static str, E> {
    STAGES
        .iter()
        .find(|s| **s == name)
        .copied()
        .ok_or_else(|| E::custom(format!("unknown preparation stage `{name}`")))
}

/// How to prepare.
#[derive(Default)]
pub struct PrepOptions {
    pub progress: bool,
    /// Set (by Ctrl-C) to stop; without checkpoints nothing is written then.
    pub interrupt: Arc<AtomicBool>,
    /// When to write checkpoints and stop to be resumed (None: never).
    pub checkpoints: Option<crate::pipeline::checkpoint::Checkpointing>,
}

/// Why a preparation did not produce a heap.
#[derive(Debug, thiserror::Error)]
pub enum PrepError {
    #[error("preparation stage `{stage}`: {error}")]
    Sim {
        stage: &'static str,
        error: SimError,
    },
    /// Ctrl-C or SIGTERM: where it stopped. `t` is the preparation's time, `stage_t` the time
    /// into the stage, both in sqrt(d/g); `periods` the shaking periods done (shake stage only).
    #[error("preparation interrupted in stage `{stage}` at t = {t:.2} ({stage_t:.2} into the stage{}); no heap written, nothing replaced",
        periods.map(|p| format!(", period {p:.2} of the shake")).unwrap_or_default())]
    Interrupted {
        stage: &'static str,
        t: f64,
        stage_t: f64,
        periods: Option<f64>,
    },
    /// Stopped on a limit or a signal with a checkpoint written (exit code 75), or Ctrl-C
    /// with a checkpoint (`interrupted`, exit code 130).
    #[error("preparation stopped by {reason} in stage `{stage}` at t = {t:.2}; checkpoint {}; no heap written yet", checkpoint.display())]
    Stopped {
        stage: &'static str,
        t: f64,
        reason: String,
        checkpoint: std::path::PathBuf,
        interrupted: bool,
    },
    /// A checkpoint that cannot be written or read back.
    #[error("{0}")]
    Checkpoint(String),
}

/// One stage, as numbers.
#[derive(Debug, Clone, Serialize)]
pub struct StageReport {
    pub name: &'static str,
    /// Simulated time of the stage, in sqrt(d/g).
    pub time: f64,
    pub steps: u64,
    /// Kinetic energy per grain at the end, in m g d.
    pub ke_end: f64,
    /// Relaxations: the criterion was met (false: relax_max_time ended it). Open: the walls
    /// came free before reaching the box ends.
    pub converged: bool,
    /// Wall seconds of the stage, all its chunks together (a stage stopped by `--max-wall` and
    /// gone on with from its checkpoint or relay counts each chunk's share).
    pub wall_s: f64,
}

// Read back from checkpoints: the stage names as text, then as their `STAGES` entry.
impl<'de> Deserialize<'de> for StageReport {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Raw {
            name: String,
            time: f64,
            steps: u64,
            ke_end: f64,
            converged: bool,
            wall_s: f64,
        }
        let r = Raw::deserialize(d)?;
        Ok(StageReport {
            name: stage_of(&r.name)?,
            time: r.time,
            steps: r.steps,
            ke_end: r.ke_end,
            converged: r.converged,
            wall_s: r.wall_s,
        })
    }
}

impl<'de> Deserialize<'de> for KeSample {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Raw {
            t: f64,
            stage: String,
            ke_per_grain: f64,
            wall_x: f64,
        }
        let r = Raw::deserialize(d)?;
        Ok(KeSample {
            t: r.t,
            stage: stage_of(&r.stage)?,
            ke_per_grain: r.ke_per_grain,
            wall_x: r.wall_x,
        })
    }
}

/// What the preparation measured on the final heap.
#[derive(Debug, Clone, Serialize)]
pub struct PrepReport {
    pub protocol: String,
    pub n_grains: usize,
    pub n_plate_spheres: usize,
    /// Initial wall gap, in d.
    pub wall_gap: f64,
    /// Height of the pouring lattice's top layer, in d.
    pub lattice_top: f64,
    /// Where the walls were removed (face position, |x|), in d.
    pub walls_removed_at: f64,
    pub stages: Vec<StageReport>,
    /// Contact width W and height H of the final heap (the study's profile definitions), in d.
    pub width: f64,
    pub height: f64,
    /// Width of the flat top: bins within 1 d of the maximum, in d.
    pub top_width: f64,
    /// Packing fraction of the core: grain volume with centres in |x| < W/4,
    /// plate_top + 1 d < z < profile top - 1 d, over that box's volume.
    pub packing_fraction: f64,
    /// The bottom layer's packing: plate area covered by the grains resting on the plate with
    /// centres in |x| < W/4, over that area (`measures::bottom_layer_coverage`).
    pub bottom_layer_coverage: f64,
    /// Angles of the two slip faces, degrees: straight-line fit of the profile where it is
    /// between 20 % and 80 % of H.
    pub slope_left_deg: f64,
    pub slope_right_deg: f64,
    pub wall_s: f64,
    /// Peak resident memory of the process, in MiB (Linux VmHWM; 0 elsewhere).
    pub peak_memory_mib: f64,
    /// Where the grains came from, for a reseated heap (`reseat`); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reseated: Option<Reseated>,
}

/// Where a reseated heap's grains came from (kept in the preparation's checkpoint, so that a
/// stopped reseat goes on as one).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Reseated {
    /// The prepared heap file, as given.
    pub from: String,
    /// Its protocol (`"study"` or the modified one's label).
    pub from_protocol: String,
    /// The plate it settled on, as written in a scenario.
    pub from_plate: String,
    /// The shift of every grain in z, in d (negative: down).
    pub shift: f64,
}

impl Reseated {
    /// The new heap's `protocol`.
    pub fn label(&self) -> String {
        format!(
            "reseated onto this plate from {} ({}, protocol: {}), shifted {:+.3} d, then the final relaxation",
            self.from, self.from_plate, self.from_protocol, self.shift
        )
    }
}
