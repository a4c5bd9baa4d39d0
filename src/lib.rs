//! grainspread: a granular droplet spreading on a horizontally vibrated bumpy plate, simulated
//! with rapier3d rigid contacts and contact hooks.
//!
//! Layers, after rapier's own: `scenario` (what to simulate) -> `geometry` (where things are) ->
//! `dynamics` (rapier bodies, drive, hooks) -> `pipeline` (the step loop) -> `output` (observers)
//! with `analysis` (measurements) used by both. On top of the step loop: `bench` (the benchmark
//! programs) and `validation` (the validation tiers and studies), both driving `pipeline`;
//! `commands` are the CLI's commands over all of it (`src/main.rs` parses and dispatches).

pub mod analysis;
pub mod bench;
pub mod commands;
pub mod contact_reference;
pub mod dynamics;
pub mod geometry;
pub mod io;
pub mod output;
pub mod pipeline;
pub mod plot;
pub mod scenario;
pub mod sweep;
pub mod validation;
