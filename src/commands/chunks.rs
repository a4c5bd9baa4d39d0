//! The checkpoint and chunk-limit flags of `run`, `resume` and `prepare` (`--max-wall`,
//! `--max-steps`, ...), and the checkpointing they give.

use crate::pipeline::checkpoint::{self, Checkpointing};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Checkpoints and limits of a run (docs/long-runs.md).
#[derive(clap::Args, Clone)]
pub struct Chunks {
    /// Stop at the next step after this wall time (e.g. 2h30m, 45m, 90s), write a checkpoint
    /// and exit with code 75; running the same command again goes on.
    #[arg(long, value_name = "DURATION")]
    pub max_wall: Option<String>,
    /// Stop after this many steps of this process (like LAMMPS' `run N`), write a checkpoint
    /// and exit with code 75: chunk ends that do not depend on the machine's speed.
    #[arg(long, value_name = "STEPS")]
    pub max_steps: Option<u64>,
    /// Write a checkpoint every this many minutes of wall time (0: only at stops and at the
    /// scenario's `output.checkpoint_every_periods`).
    #[arg(long, default_value_t = 10.0, value_name = "MINUTES")]
    pub checkpoint_every_minutes: f64,
    /// Start over even if --out holds a checkpoint of this run (replaces its outputs).
    #[arg(long)]
    pub restart: bool,
    /// Resume a checkpoint written by another build of grainspread (the resumed run is then
    /// not promised to equal the uninterrupted one).
    #[arg(long)]
    pub allow_other_build: bool,
}

impl Default for Chunks {
    fn default() -> Chunks {
        Chunks {
            max_wall: None,
            max_steps: None,
            checkpoint_every_minutes: 10.0,
            restart: false,
            allow_other_build: false,
        }
    }
}

/// The checkpointing of a run from the command line's flags; the error is bad input.
pub fn checkpointing(
    chunks: &Chunks,
    path: PathBuf,
    output: PathBuf,
    stop: Arc<AtomicBool>,
    started: std::time::Instant,
) -> Result<Checkpointing, String> {
    let (max_wall, every_wall) = checkpoint::chunk_limits(
        chunks.max_wall.as_deref(),
        chunks.max_steps,
        chunks.checkpoint_every_minutes,
    )?;
    // The same command line resumes (a requeued job runs it again), without --restart.
    let resume_command = std::env::args()
        .filter(|a| a != "--restart")
        .map(|a| shell_quote(&a))
        .collect::<Vec<_>>()
        .join(" ");
    Ok(Checkpointing {
        path,
        output,
        every_wall,
        max_wall,
        max_steps: chunks.max_steps,
        started,
        stop,
        resume_command,
    })
}

pub fn shell_quote(a: &str) -> String {
    if !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}
