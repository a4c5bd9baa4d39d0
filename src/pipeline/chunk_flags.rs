//! The checkpoint and chunk-limit flags (`--max-wall`, `--max-steps`,
//! `--checkpoint-every-minutes`, `--restart`, `--allow-other-build`), one clap struct flattened
//! into `run`, `resume`, `prepare` and `sweep`.

/// Checkpoints and limits of a run (docs/long-runs.md).
#[derive(clap::Args, Clone, Debug)]
pub struct Chunks {
    /// Stop at the next step after this wall time (e.g. 2h30m, 45m, 90s), write a checkpoint
    /// and exit with code 75; running the same command again goes on. A sweep stops every
    /// point so; with --slurm, every chunk of every task (the task requeues itself).
    #[arg(long, value_name = "DURATION")]
    pub max_wall: Option<String>,
    /// Stop after this many steps of this process (like LAMMPS' `run N`), write a checkpoint
    /// and exit with code 75: chunk ends that do not depend on the machine's speed (a sweep:
    /// every point; with --slurm, every chunk of every task).
    #[arg(long, value_name = "STEPS")]
    pub max_steps: Option<u64>,
    /// Write a checkpoint every this many minutes of wall time (0: only at stops and at the
    /// scenario's `output.checkpoint_every_periods`).
    #[arg(long, default_value_t = 10.0, value_name = "MINUTES")]
    pub checkpoint_every_minutes: f64,
    /// Start over even if --out holds a checkpoint of this run (replaces its outputs; a sweep:
    /// every point, finished ones too).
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
