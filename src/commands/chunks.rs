//! The checkpoint and chunk-limit flags of `run`, `resume` and `prepare` (`--max-wall`,
//! `--max-steps`, ...), and the checkpointing they give.

use crate::pipeline::checkpoint::{self, Checkpointing};
pub use crate::pipeline::chunk_flags::Chunks;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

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
