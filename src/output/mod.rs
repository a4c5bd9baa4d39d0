//! Everything a run emits is an observer of the one step loop (lumol's `Output` pattern):
//! `setup` once, `write` at every analysis sample (every T/8), `finish` once. Beside them, what
//! the reports across runs draw from the runs' analyses: `across_figures` and `gallery`.

pub mod across_figures;
pub mod analysis_files;
pub mod analysis_output;
pub mod gallery;
pub mod lammps_dumps;
pub mod mcap_recorder;
pub mod preflight;
pub mod prep_log;
pub mod progress;
pub mod summary;
pub mod timeseries_csv;

use crate::analysis::basal_friction::BasalForce;
use crate::analysis::frame::Frame;
use crate::analysis::profile::Profile;
use crate::geometry::Sphere;
use crate::scenario::{Derived, Scenario};
use std::io;
use std::path::PathBuf;

/// What every observer knows about a run before it starts.
pub struct RunInfo<'a> {
    pub scenario: &'a Scenario,
    pub derived: &'a Derived,
    /// The resolved scenario (defaults filled in), as RON.
    pub resolved_ron: &'a str,
    /// The scenario as the user wrote it.
    pub source_ron: &'a str,
    /// The plate's bumps, plate frame (empty for a smooth plate).
    pub bumps: &'a [Sphere],
    pub n_grains: usize,
}

/// One analysis sample of the run (every T/8).
pub struct Sample<'a> {
    /// Sample number j, at t = j T / 8.
    pub index: u64,
    pub frame: &'a Frame,
    pub profile: &'a Profile,
    /// Kinetic energy per grain, lab frame, in m g d.
    pub ke_per_grain: f64,
    /// Whether this sample is also a logged frame (every k/8 of a period).
    pub is_frame: bool,
    /// Frame number, counting frames only.
    pub frame_index: u64,
    /// Whether this frame's grains are logged (`/grains`, LAMMPS dump): every
    /// `output.grains_every_frames` frames.
    pub grains_logged: bool,
    /// The plate's force on the grains over the interval since the previous sample, in m g.
    pub basal: Option<BasalForce>,
}

/// What an observer is, for the cost breakdown of a step (`bench-scale`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// Writes the run's log (MCAP, time series, dumps).
    Log,
    /// Measures (the live analysis).
    Analysis,
}

/// An observer of the step loop.
pub trait Output {
    /// What it is (default: a log writer).
    fn kind(&self) -> OutputKind {
        OutputKind::Log
    }
    /// Called once, before the first sample.
    fn setup(&mut self, info: &RunInfo) -> io::Result<()>;
    /// Called at every analysis sample.
    fn write(&mut self, sample: &Sample) -> io::Result<()>;
    /// Called once at the end (also after an interruption); returns the files it wrote.
    fn finish(&mut self) -> io::Result<Vec<PathBuf>>;
    /// At a checkpoint: makes what it wrote so far durable and returns what it needs to go on
    /// exactly from here (its share of the checkpoint). Must not change what it writes.
    fn checkpoint(&mut self) -> io::Result<Vec<u8>>;
    /// Instead of `setup` when a run goes on from a checkpoint: takes back `state` (what
    /// `checkpoint` returned) and the files it had written, refusing (an error naming the file)
    /// when they were moved or changed since.
    fn resume(&mut self, info: &RunInfo, state: &[u8]) -> io::Result<()>;
    /// For a run relay (`pipeline::run_relay`): its share `state` made self-contained, with
    /// what it needs of the files it wrote, so that it travels to a folder on another machine.
    /// Default: refused (an observer opts in).
    fn carry(&self, state: &[u8]) -> io::Result<Vec<u8>> {
        let _ = state;
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "this output cannot be carried by a relay",
        ))
    }
    /// The inverse of `carry`, in this observer's folder: writes back the files it carried
    /// (refusing to replace one) and returns the share that `resume` takes.
    fn uncarry(&self, carried: &[u8]) -> io::Result<Vec<u8>> {
        Ok(carried.to_vec())
    }
}

/// The error of an observer's state that does not decode.
pub fn bad_state(what: &str, e: impl std::fmt::Display) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("the checkpoint's state of {what} does not decode: {e}"),
    )
}

/// The error of an output that cannot be resumed (moved or changed since the checkpoint).
pub fn changed_output(path: &std::path::Path, what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!(
            "cannot resume: {} {what} (was it moved or changed since the checkpoint? \
             `--restart` starts the run over)",
            path.display()
        ),
    )
}
