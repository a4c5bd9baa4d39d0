//! The `analysis` section of a scenario: which measurements to take when, in periods T.
//! These are choices of the analysis, not physics; the defaults are the study's.

use serde::{Deserialize, Serialize};

/// When and how the study's measurements are taken (see `src/analysis/`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Analysis {
    /// t0 / T, the start of the spreading fits (study: 5).
    pub t0_periods: f64,
    /// (t - t0) / T at which the first spreading regime ends (study: 16).
    pub break_periods: f64,
    /// Smallest (t - t0) / T used in the spreading fits.
    pub min_periods: f64,
    /// Averaging window of the basal friction mu and of the plateaus, in T (study: 2).
    pub window_periods: f64,
    /// Centres t/T of the velocity-field windows (each `window_periods` long); those past the
    /// run's end are skipped.
    pub velocity_at_periods: Vec<f64>,
    /// Where the vertical velocity profiles are taken, as x / (W/2) from the droplet's centre.
    pub velocity_profiles_at: Vec<f64>,
    /// t/T of the profiles drawn in the profile plots (the nearest frame; the last frame too).
    pub profiles_at_periods: Vec<f64>,
    /// Height of the basal-friction cut plane above the mean bump top (the plate for a smooth
    /// one), in d: mu is measured on the grains above it, so that the bottom layer locked in the
    /// bumps' pockets counts as part of the base (see `analysis::basal_friction`).
    pub friction_cut: f64,
    /// Height over the profile's minimum, in d, of the bins that make the droplet's body: the
    /// diagnostic width W_body (`Profile::body_width`) and its exponents leave out the foot of
    /// loose grains, less than a full layer (a layer's tops stand about 0.8 d over the bump
    /// tops), that the study's floor rule counts in W. Not the study's measurement.
    pub body_height: f64,
    /// Draw the plots (SVG and PNG).
    pub plots: bool,
}

impl Default for Analysis {
    fn default() -> Self {
        Analysis {
            t0_periods: 5.0,
            break_periods: 16.0,
            min_periods: 0.5,
            window_periods: 2.0,
            velocity_at_periods: vec![3.0, 10.0, 30.0],
            velocity_profiles_at: vec![0.25, 0.5, 0.75],
            profiles_at_periods: vec![0.0, 1.0, 3.0, 5.0, 10.0, 20.0, 30.0, 60.0, 120.0],
            friction_cut: 0.8,
            body_height: 1.0,
            plots: true,
        }
    }
}
