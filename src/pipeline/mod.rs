//! The step loop: settling, preparation, the driven run, checkpoints, and the observers that watch
//! it (watchdog, overlaps, step times), with `analyze` over a run's log. The benchmark programs
//! that drive it live in `bench`, the validation studies in `validation`. The study's preparation
//! protocol is the folder `prepare`.

pub mod analyze;
pub mod checkpoint;
pub mod chunk_flags;
pub mod grain_motion;
pub mod jobs;
pub mod prepare;
pub mod process_stats;
pub mod run;
pub mod run_relay;
pub mod simulation;
pub mod start;
pub mod step_times;
pub mod watchdog;
