//! The `preparation` section: the study's heap protocol, stage by stage, and where a run's heap
//! comes from (`start`).
//!
//! Defaults are the study's full-size values (droplet-study.md, "Preparing the droplet"); where the
//! study gives no number (lattice step, dilution, wall speed, thresholds) the default is this
//! project's choice, documented here and in README.

use serde::{Deserialize, Serialize};

/// Bumped when the preparation protocol's code changes what a heap looks like (it enters the
/// heap cache's key).
pub const PROTOCOL_CODE_VERSION: u32 = 1;

/// Full-size reference: 47,000 grains in a box 10 d deep between walls 150 d apart.
pub const STUDY_GRAINS: f64 = 47_000.0;
pub const STUDY_LY: f64 = 10.0;
pub const STUDY_WALL_GAP: f64 = 150.0;

/// Where a run's grains come from at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub enum Start {
    /// The quick start: grains on an fcc lattice in the target trapezoid, settled under gravity
    /// (the `settle` section). Not the study's protocol.
    #[default]
    Generated,
    /// The study's protocol (`preparation` section). The heap is cached in `<out>/heaps/`
    /// under a hash of everything that shapes it, so repeated runs prepare only once.
    Prepared,
    /// A heap file written by `grainspread prepare` (path relative to the working directory).
    HeapFile(String),
    /// A LAMMPS data file, `atom_style sphere`: type 1 grains, type 2 fixed plate spheres.
    /// box.lx and box.ly are taken from its header.
    LammpsData(String),
}

/// The study's preparation protocol, as stages:
/// 1. `pour`: grains on a randomly diluted simple cubic lattice between two walls perpendicular
///    to x, `wall_gap` apart, fall under gravity (pluviation) and settle (relaxation criterion below);
/// 2. `shake`: the whole box (plate and walls) is shaken horizontally, x = a sin(w t) at
///    Gamma = `shake_gamma` for `shake_periods` periods, to compact;
/// 3. `relax`: the drive stops, the heap relaxes;
/// 4. `open`: both walls move apart at `wall_speed` towards the box ends; they are removed as soon
///    as no grain touches either of them (grains flow out and form the two slip faces);
/// 5. `final`: the heap relaxes on the plate until the kinetic energy per grain stays below
///    `ke_threshold` for `steady_time` (that state is t = 0 of a run).
///
/// Every relaxation (after the pour, after the shake, final) ends when the kinetic energy per
/// grain has stayed below `ke_threshold` for `steady_time`, or after `relax_max_time`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Preparation {
    /// Distance between the two walls, in d. None: the study's 150 d for 47,000 grains in
    /// Ly = 10 d, scaled for other sizes by sqrt((N / Ly) / (47000 / 10)) (same column shape).
    pub wall_gap: Option<f64>,
    /// Step of the simple cubic pouring lattice, in d (study: not given; must exceed
    /// 1.02 diameter_max so that no two grains start in contact).
    pub lattice_step: f64,
    /// Fraction of lattice sites that hold a grain (the random dilution), in (0, 1]
    /// (study: not given).
    pub occupancy: f64,
    /// Reduced acceleration of the compacting shake, Gamma = a w^2 / g (study: 4.38).
    pub shake_gamma: f64,
    /// Amplitude of the compacting shake a, in d (study: d).
    pub shake_amplitude: f64,
    /// Length of the compacting shake, in periods (study: 130).
    pub shake_periods: f64,
    /// Speed of each wall while the box opens, in sqrt(g d) (study: "slowly").
    pub wall_speed: f64,
    /// A grain touches a wall when its surface is closer than this, in d.
    pub touch_gap: f64,
    /// Relaxation threshold on the kinetic energy per grain, in m g d (well below vibrated
    /// values, ~0.1 to 1).
    pub ke_threshold: f64,
    /// The kinetic energy must stay below the threshold this long, in sqrt(d/g) ("steady").
    pub steady_time: f64,
    /// Longest time of one relaxation stage, in sqrt(d/g); the stage ends there, reported as
    /// not converged.
    pub relax_max_time: f64,
    /// The time step of the stages after the pour (shake, relax, open, final), in sqrt(d/g).
    /// None: the pour's step throughout (`settle.dt`, else `solver.dt`). The pour needs the
    /// smallest step (grains fall from the lattice's top); after it no grain moves faster than
    /// the shake drives it, so this step's limit is the drive's rule at the shake's speed
    /// 2 a_s w_s (`dt_limit`). A numerical setting, not a stage of the study's protocol: it
    /// does not enter `protocol_label`, only the heap's cache key (when set).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub after_pour_dt: Option<f64>,
}

impl Default for Preparation {
    fn default() -> Self {
        Preparation {
            wall_gap: None,
            lattice_step: 1.25,
            occupancy: 0.7,
            shake_gamma: 4.38,
            shake_amplitude: 1.0,
            shake_periods: 130.0,
            wall_speed: 0.1,
            touch_gap: 0.5,
            ke_threshold: 1e-4,
            steady_time: 5.0,
            relax_max_time: 300.0,
            after_pour_dt: None,
        }
    }
}

impl Preparation {
    /// The wall gap for `n` grains in a box `ly` deep, in d.
    pub fn gap(&self, n: usize, ly: f64) -> f64 {
        self.wall_gap.unwrap_or_else(|| {
            STUDY_WALL_GAP * ((n as f64 / ly) / (STUDY_GRAINS / STUDY_LY)).sqrt()
        })
    }

    /// "study" when every stage parameter is the study's default, else the list of changes: a
    /// faster preset is always named as such in heap files and reports.
    pub fn protocol_label(&self) -> String {
        let d = Preparation::default();
        let mut diffs = Vec::new();
        let mut cmp = |name: &str, a: f64, b: f64| {
            if a != b {
                diffs.push(format!("{name} {a} (study default {b})"));
            }
        };
        cmp("shake_gamma", self.shake_gamma, d.shake_gamma);
        cmp("shake_amplitude", self.shake_amplitude, d.shake_amplitude);
        cmp("shake_periods", self.shake_periods, d.shake_periods);
        cmp("lattice_step", self.lattice_step, d.lattice_step);
        cmp("occupancy", self.occupancy, d.occupancy);
        cmp("wall_speed", self.wall_speed, d.wall_speed);
        cmp("touch_gap", self.touch_gap, d.touch_gap);
        cmp("ke_threshold", self.ke_threshold, d.ke_threshold);
        cmp("steady_time", self.steady_time, d.steady_time);
        cmp("relax_max_time", self.relax_max_time, d.relax_max_time);
        if let Some(g) = self.wall_gap {
            diffs.push(format!("wall_gap {g} (study default: scaled 150 d)"));
        }
        if diffs.is_empty() {
            "study".to_string()
        } else {
            format!(
                "modified (NOT the study's full protocol): {}",
                diffs.join(", ")
            )
        }
    }
}

/// Range checks of the preparation section: (field, message) of the first refused value.
pub(crate) fn validate(p: &Preparation, diameter_max: f64) -> Result<(), (String, String)> {
    let check = |name: &str, v: f64, lo: f64, lo_open: bool, hi: f64| {
        let ok = v.is_finite() && if lo_open { v > lo } else { v >= lo } && v <= hi;
        if ok {
            Ok(())
        } else {
            let l = if lo_open { "(" } else { "[" };
            Err((
                format!("preparation.{name}"),
                format!("value {v} is out of range; allowed: {l}{lo}, {hi}]"),
            ))
        }
    };
    if let Some(g) = p.wall_gap {
        check("wall_gap", g, 2.0 * diameter_max, false, 1e5)?;
    }
    check(
        "lattice_step",
        p.lattice_step,
        1.02 * diameter_max,
        false,
        10.0 * diameter_max,
    )?;
    check("occupancy", p.occupancy, 0.0, true, 1.0)?;
    check("shake_gamma", p.shake_gamma, 0.0, false, 100.0)?;
    check("shake_amplitude", p.shake_amplitude, 0.0, false, 100.0)?;
    check("shake_periods", p.shake_periods, 0.0, false, 1e5)?;
    check("wall_speed", p.wall_speed, 0.0, true, 10.0)?;
    check("touch_gap", p.touch_gap, 0.0, false, 1.0)?;
    check("ke_threshold", p.ke_threshold, 0.0, true, 1e3)?;
    check("steady_time", p.steady_time, 0.0, false, 1e5)?;
    check("relax_max_time", p.relax_max_time, 0.0, true, 1e6)?;
    if let Some(dt) = p.after_pour_dt {
        check("after_pour_dt", dt, 0.0, true, super::dt_limit::DT_MAX)?;
    }
    Ok(())
}

/// About where the top layer of the preparation's pouring lattice lies (z, in d), for `n`
/// grains: `pipeline::prepare::pour_lattice` fills layers of `lattice_step` between walls
/// `gap` apart, each site with probability `occupancy`; 5 % more layers than expected.
pub fn pour_top_estimate(s: &super::Scenario, n: usize) -> f64 {
    let p = &s.preparation;
    let dmax = s.grains.diameter_max;
    let margin = dmax / 2.0 + 0.01 * dmax;
    let step = p.lattice_step;
    let gap = p.gap(n, s.domain.ly);
    let nx = (((gap - 2.0 * margin) / step).floor() + 1.0).max(1.0);
    let ny = (((s.domain.ly - 2.0 * margin) / step).floor() + 1.0).max(1.0);
    let layers = (n as f64 / (nx * ny * p.occupancy.max(1e-9))).ceil() * 1.05;
    super::Derived::of(s).plate_top + margin + layers * step
}
