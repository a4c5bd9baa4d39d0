//! The step loop: settling, the driven run, and the observers that watch it.

pub mod analysis_bench;
pub mod analyze;
pub mod bench;
pub mod frame;
pub mod periodic_bench;
pub mod prepare;
pub mod run;
pub mod simulation;
pub mod start;
pub mod validate;
