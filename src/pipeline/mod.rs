//! The step loop: settling, the driven run, and the observers that watch it.

pub mod analysis_bench;
pub mod analyze;
pub mod bench;
pub mod checkpoint;
pub mod contact_bench;
pub mod contact_fidelity;
pub mod frame;
pub mod jobs;
pub mod overlap;
pub mod peer_bench;
pub mod periodic_bench;
pub mod prepare;
pub mod process_stats;
pub mod run;
pub mod scale_bench;
pub mod settings_bench;
pub mod simulation;
pub mod stability;
pub mod start;
pub mod step_times;
pub mod validate;
pub mod watchdog;
