//! A sweep file, and its expansion into one scenario per point.
//!
//! ```ron
//! // Gamma on two plates: 2 x 2 = 4 points.
//! (
//!     base: "quick.ron",                  // the base scenario, relative to this file's folder
//!     combine: Product,                   // Product: every combination; Zip: the k-th values together
//!     set: { "duration_periods": 8.0 },   // optional: fixed changes for every point
//!     axes: {
//!         "drive.gamma": [0.62, 1.10],
//!         "plate": [Bumpy(lambda: 1.0), Smooth],
//!     },
//! )
//! ```
//!
//! An axis names any scenario field by its dotted path (as `--set` does: `drive.gamma`,
//! `box.ly`, `contacts.rolling`, `plate`); each value is written as in a scenario file. Every
//! value is checked against the base scenario with the scenario's own checks
//! (`scenario::overrides::apply`), so a wrong field, type or range is refused naming the sweep
//! file, its line and column, the field and the value.
//!
//! Each point is named `<sweep name>-<hash>`: `hash` is 12 hex digits of FNV-1a 64 over the
//! point's scenario fields that differ from the scenario defaults (its name left out), so a
//! point's name depends on what it simulates, not on the order of the axes or on how the sweep
//! file is written, and does not change when grainspread adds a field with a default.
//!
//! Files: `types` (the sweep file, its points and the manifest), `parse` (reading a sweep file,
//! over `scanner`, a small RON scanner that keeps each value as written), `expand` (the points,
//! checked, and their content hashes).

mod expand;
mod parse;
mod scanner;
mod types;

pub use expand::{content_hash, expand};
pub use parse::{count, parse, read};
pub use types::{
    Axis, Combine, Manifest, ManifestPoint, Plan, Point, SweepError, SweepFile, Written,
};
