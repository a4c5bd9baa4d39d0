//! The study's findings held against (`validation/reference/study.ron`): its exponent table and
//! the tolerances of each tier.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One row of the study's exponent table.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ExponentRow {
    pub gamma: f64,
    pub m: f64,
    pub n: f64,
}

/// Tolerances of a tier.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tolerances {
    /// |m - m_study| and |n - n_study| bound; None: only `exponent_range` is checked.
    pub exponent_tolerance: Option<f64>,
    pub exponent_range: (f64, f64),
    /// W(end) / W(0) at least this.
    pub min_spreading: f64,
    /// Shape index at 3 T at least this (+1 parabola, -1 triangle).
    pub parabolic_index_at_3t: f64,
}

/// `validation/reference/study.ron`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reference {
    pub exponents_lambda_1: Vec<ExponentRow>,
    pub mu_p: f64,
    pub tiers: BTreeMap<String, Tolerances>,
}

/// Loads the reference data.
pub fn load_reference(path: &Path) -> Result<Reference, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    ron::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}
