//! The study's findings held against (`validation/reference/study.ron`): its exponent table and
//! the tolerances of each tier.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub use crate::analysis::study_exponents::{ExponentRow, PlateRow};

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
    /// Hold the 30 T field against the study's bulk flow (`Reference::bulk_velocity`): a finding
    /// of the full-height droplet's second regime, which reduced heaps do not reach.
    #[serde(default)]
    pub bulk_velocity: bool,
    /// Bar on the collapse across Gamma for t <= 5 T on the lambda 1 plate: the largest relative
    /// spread (max - min) / min of the period means of W and of H must stay below it.
    pub collapse_spread: f64,
}

/// `validation/reference/study.ron`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reference {
    /// Table 3.1: m and n against Gamma on the lambda = 1 plate.
    pub exponents_lambda_1: Vec<ExponentRow>,
    /// Table 3.2: m and n at Gamma 1.10 against the plate's bumpiness: the tiers' exponent
    /// checks for the runs at Gamma 1.10 on plates other than lambda 1.
    #[serde(default)]
    pub exponents_gamma_1_10: Vec<PlateRow>,
    pub mu_p: f64,
    /// The study's bulk velocity of the second regime, set beside the depth-averaged column
    /// velocities of the run's field at the same t/T (absent: not compared).
    #[serde(default)]
    pub bulk_velocity: Option<BulkVelocity>,
    pub tiers: BTreeMap<String, Tolerances>,
}

/// "Bulk flow through the whole depth; v_z ~ -0.02 and v_x ~ 0.1 at t = 30 T", in sqrt(g d).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct BulkVelocity {
    /// t/T of the study's statement.
    pub t_over_period: f64,
    /// The column compared, x / (W/2) from the centre (the study does not say where: mid-flank).
    pub x_over_half_width: f64,
    pub vx: f64,
    pub vz: f64,
    /// The run the values are the study's for (Gamma, lambda): there the magnitudes are held
    /// within `factor` of the study's; at other Gamma and plates only the signs are checked.
    pub gamma: f64,
    pub lambda: f64,
    /// Largest ratio |ours / study's| (or its inverse) that passes.
    pub factor: f64,
}

/// Loads the reference data.
pub fn load_reference(path: &Path) -> Result<Reference, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    ron::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}
