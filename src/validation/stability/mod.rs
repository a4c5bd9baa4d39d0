//! Hard cases for the integrator: shaking hard, tiny bumps, deep piles, fast impacts, large time
//! steps. Each case is a function returning numbers; `tests/stability.rs` runs small versions
//! with bounds, and `grainspread stability` runs the documented sizes and writes
//! `validation/stability/stability.md`.
//!
//! Files: `scenarios` (the cases' scenarios and the bounds they are held to), `cases` (shaking,
//! tiny bumps, deep piles, the watchdog's cost), `impact` (fast impacts), `report` (every
//! documented case as `validation/stability/stability.md`).

mod cases;
mod impact;
mod report;
mod scenarios;

pub use cases::*;
pub use impact::*;
pub use report::*;
pub use scenarios::*;
