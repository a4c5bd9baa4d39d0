//! Scenarios: what a run simulates, authored in RON.
//!
//! Units everywhere are the study's: mean grain diameter d = 1, mass of a d = 1 grain m = 1,
//! gravity g = 1 (time unit sqrt(d/g), velocity unit sqrt(g d)).
//! Every physical parameter of a run lives here, never in code.

mod analysis;
pub(crate) mod derived;
pub mod dt_limit;
mod load;
pub mod overrides;
pub mod preparation;
pub mod settling;
pub mod step_rule;
mod validate;

pub use analysis::Analysis;
pub use derived::Derived;
pub use load::{
    check_for_preparation, check_start_file, load_file, parse_file, parse_str, ScenarioError,
};
pub use preparation::{Preparation, Start};

/// The range checks of a scenario built in code (a file's are run by `parse_str`): Err gives the
/// field and the message naming the value and the allowed range.
pub fn check_ranges(s: &Scenario) -> Result<(), (String, String)> {
    validate::validate(s).map_err(|v| (v.field, v.message))
}

use serde::{Deserialize, Serialize};

/// The embedded default scenario (`scenarios/quick.ron`), run by `grainspread` with no arguments.
pub const QUICK_RON: &str = include_str!("../../scenarios/quick.ron");

/// A complete run description. See `scenarios/quick.ron` for a commented example.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run name; outputs are `<name>.mcap`, `<name>.summary.json`, `<name>.timeseries.csv`.
    pub name: String,
    /// Seed of every random choice (grain sizes, bump sizes, lattice dilution). Same seed, same run.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The grains and the heap they start in.
    #[serde(default)]
    pub grains: Grains,
    /// The simulation box (`box` in the file).
    #[serde(default, rename = "box")]
    pub domain: Domain,
    /// The plate (base) under the heap.
    #[serde(default)]
    pub plate: Plate,
    /// The horizontal drive of the plate, x(t) = a sin(w t).
    #[serde(default)]
    pub drive: Drive,
    /// Contact parameters per pair kind.
    #[serde(default)]
    pub contacts: Contacts,
    /// Time integration.
    #[serde(default)]
    pub solver: Solver,
    /// The quick settling of the initial heap before the drive starts (t < 0).
    #[serde(default)]
    pub settle: Settle,
    /// Length of the driven run, in drive periods T = 2 pi / w.
    pub duration_periods: f64,
    /// What is written, and how often.
    #[serde(default)]
    pub output: Output,
    /// When the study's measurements are taken (the defaults are the study's).
    #[serde(default)]
    pub analysis: Analysis,
    /// Where the grains come from at t = 0 (default: generated and quickly settled).
    #[serde(default)]
    pub start: Start,
    /// The study's preparation protocol (used by `start: Prepared` and `grainspread prepare`).
    #[serde(default)]
    pub preparation: Preparation,
    /// A small perturbation of the start, in sqrt(g d): every grain's velocity components get a
    /// uniform kick in [-v, v] drawn from `seed` at t = 0 (as LAMMPS' `velocity ... create` gives
    /// a second seed of one heap). 0, the default, starts the grains as the start left them.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub velocity_noise: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn default_seed() -> u64 {
    1
}

/// Grains: polydisperse spheres of one density, and the heap they start in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Grains {
    /// Initial heap: a grain count (study proportions) or an explicit trapezoid.
    pub heap: Heap,
    /// Smallest diameter, in d (study: 0.8). Diameters are uniform in [min, max].
    pub diameter_min: f64,
    /// Largest diameter, in d (study: 1.2).
    pub diameter_max: f64,
    /// Density rho, in m / d^3 (study: 6 / pi, so a d = 1 grain has m = 1).
    pub density: f64,
}

impl Default for Grains {
    fn default() -> Self {
        Grains {
            heap: Heap::Count(3000),
            diameter_min: 0.8,
            diameter_max: 1.2,
            density: 6.0 / std::f64::consts::PI,
        }
    }
}

/// The initial heap's shape in the x-z plane (it fills the box in y).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Heap {
    /// About this many grains, in a trapezoid of the study's proportions
    /// (base 220 d, top 74 d, height 29 d, scaled).
    Count(u64),
    /// A trapezoid with two slip faces and a flat top; lengths in d, after settling.
    Trapezoid {
        /// Width at the base, W(0).
        base_width: f64,
        /// Width of the flat top.
        top_width: f64,
        /// Height, H(0).
        height: f64,
    },
}

/// Box: free in x (grains must stay inside |x| < lx / 2), walls or periodic in y, open top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Box length in x, in d (study: 900).
    pub lx: f64,
    /// Box depth in y, in d (study: 10); the period in y, or the distance between the walls.
    pub ly: f64,
    /// Box height in z, in d (study: 30); only a bound for sanity checks.
    pub lz: f64,
    /// How the box ends in y (see README, "Periodic boundary in y").
    pub y_boundary: YBoundary,
    /// Frictionless walls across x with their faces at x = -x_walls and +x_walls (plate frame),
    /// in d, carried by the plate (they move with it); none if left out (the droplet's box is
    /// free in x). For scenes that must hold their grains in x, as `bench-basal`'s layers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x_walls: Option<f64>,
}

/// The y boundary of the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum YBoundary {
    /// Periodic with period ly, as in the study (split ghosts, `dynamics::periodic`).
    #[default]
    Periodic,
    /// Frictionless walls at y = 0 and y = ly (restitution = grain/grain e_n): the cheap alternative.
    Walls,
}

impl Default for Domain {
    fn default() -> Self {
        Domain {
            lx: 200.0,
            ly: 10.0,
            lz: 30.0,
            y_boundary: YBoundary::default(),
            x_walls: None,
        }
    }
}

/// The plate under the heap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Plate {
    /// lambda = 0: a flat plate at z = 0.
    Smooth,
    /// Spheres of mean diameter d_s = lambda d fixed on a square lattice of step 1.1 d_s
    /// (the y step is adjusted so it divides ly), centres at z = 0,
    /// 1/D uniform in [1/(1.2 d_s), 1/(0.8 d_s)] as in the study's generator.
    Bumpy {
        /// Bumpiness lambda = d_s / d (study: 0.25, 0.5, 1).
        lambda: f64,
    },
}

impl Default for Plate {
    fn default() -> Self {
        Plate::Bumpy { lambda: 1.0 }
    }
}

/// Horizontal drive x(t) = a sin(w t); give exactly one of `gamma` and `omega`
/// (a scenario without a `drive` section gets a = 1, Gamma = 1.10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Amplitude a, in d (study: 1).
    #[serde(default = "one")]
    pub amplitude: f64,
    /// Reduced acceleration Gamma = a w^2 / g.
    #[serde(default)]
    pub gamma: Option<f64>,
    /// Angular frequency w, in sqrt(g/d).
    #[serde(default)]
    pub omega: Option<f64>,
    /// How the drive is applied (see README: both are measured).
    #[serde(default = "body_force")]
    pub method: DriveMethod,
}

fn one() -> f64 {
    1.0
}

fn body_force() -> DriveMethod {
    DriveMethod::BodyForce
}

impl Default for Drive {
    fn default() -> Self {
        Drive {
            amplitude: 1.0,
            gamma: Some(1.10),
            omega: None,
            method: DriveMethod::BodyForce,
        }
    }
}

/// How the plate's motion enters the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DriveMethod {
    /// The plate is fixed; grains feel the inertial force of the plate frame,
    /// g_x = a w^2 sin(w t). Outputs are converted back to the lab frame.
    BodyForce,
    /// The plate is a kinematic body moved to x = a sin(w t) every step (lab frame).
    KinematicPlate,
}

/// Contact parameters per pair kind (the study's Table: e_n, e_t, mu_p).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Contacts {
    /// Grain against grain (study: e_n 0.972, e_t 0.25, mu_p 0.5).
    pub grain_grain: ContactLaw,
    /// Grain against the plate (study: e_n 0.8, e_t 0.35, mu_p 0.5).
    pub grain_plate: ContactLaw,
    /// Rolling resistance (the study's variant; off by default).
    pub rolling: Rolling,
}

/// Rolling resistance: at every contact a torque opposing the relative rolling of the two
/// bodies, at most mu_r R_eff F_n (R_eff = r1 r2 / (r1 + r2), the grain's radius on the flat
/// plate; F_n the contact's normal force), the elastic-plastic spring-dashpot model in its
/// rigid limit (see `src/dynamics/rolling_resistance.rs` and the README, "Rolling resistance").
/// Both 0 (the default): off, nothing is computed.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rolling {
    /// Rolling friction coefficient mu_r of grain/grain contacts (dimensionless), in [0, 1].
    pub grain_grain: f64,
    /// Rolling friction coefficient mu_r of grain/plate contacts (dimensionless), in [0, 1].
    pub grain_plate: f64,
}

impl Rolling {
    /// Whether any pair kind has rolling resistance.
    pub fn is_on(&self) -> bool {
        self.grain_grain > 0.0 || self.grain_plate > 0.0
    }
}

impl Default for Contacts {
    fn default() -> Self {
        Contacts {
            grain_grain: ContactLaw {
                e_n: 0.972,
                e_t: 0.25,
                mu_p: 0.5,
            },
            grain_plate: ContactLaw {
                e_n: 0.8,
                e_t: 0.35,
                mu_p: 0.5,
            },
            rolling: Rolling::default(),
        }
    }
}

/// One pair kind's contact parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactLaw {
    /// Normal restitution e_n, in [0, 1].
    pub e_n: f64,
    /// Tangential restitution e_t, in [0, 1] (applied on new contacts with `hook_mode: Full`).
    pub e_t: f64,
    /// Coulomb friction coefficient mu_p, >= 0.
    pub mu_p: f64,
}

/// Time integration (rapier's solver).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Solver {
    /// Time step dt, in sqrt(d/g).
    pub dt: f64,
    /// Solver substeps per step (rapier's `num_solver_iterations`).
    pub substeps: u32,
    /// rapier's unbiased (stabilization) passes per substep (`num_internal_stabilization_iterations`,
    /// default 1): they remove the velocity the overlap correction gave. 0 skips them (cheaper;
    /// the correction's velocity stays in the grains: see docs/speed.md).
    pub stabilization_iterations: u32,
    /// rapier's biased Gauss-Seidel passes per substep (`num_internal_pgs_iterations`, default 1):
    /// more passes carry an impulse further through a chain of touching grains within one
    /// substep, cheaper than a substep (no position update, no constraint rebuild).
    pub pgs_iterations: u32,
    /// Contact natural frequency, as a multiple of rapier's default (stiffer = less overlap).
    pub contact_stiffness: f64,
    /// Damping ratio zeta of rapier's soft contact (its `contact_softness.damping_ratio`, default
    /// 10, rapier's). The overlap correction acts at the rate omega / (h omega + 2 zeta) per unit
    /// overlap (h the substep): a lower zeta corrects the overlap that a deep heap's load leaves
    /// each substep faster (see docs/speed.md).
    pub contact_damping: f64,
    /// Allowed penetration before position correction, in d (rapier's
    /// `normalized_allowed_linear_error`).
    pub allowed_overlap: f64,
    /// Distance below which rapier makes speculative contacts (its
    /// `normalized_prediction_distance`), in d (default 0.02, rapier's). A pair closing at
    /// speed v reaches an overlap of up to about v dt - prediction before its contact acts, so a
    /// larger dt needs a larger prediction distance (see docs/speed.md).
    pub prediction_distance: f64,
    /// rapier's soft CCD on every grain (`RigidBody::set_soft_ccd_prediction`), in d (default 0:
    /// off): a pair's speculative-contact distance becomes max(prediction_distance,
    /// dt |v_rel|), |v_rel| capped at soft_ccd / dt, so only moving pairs get the larger
    /// distance (see docs/speed.md).
    pub soft_ccd: f64,
    /// Set e_n and mu_p per pair kind in a contact hook (true), or leave rapier's defaults (false:
    /// e_n = 0, mu = 0.5; only for measuring what the hook costs).
    pub hooks: bool,
    /// Continuous collision detection on every grain (rapier's `ccd_enabled`): no grain passes
    /// through another or the plate within a step, however fast. Off by default (see README:
    /// not needed below the dt limit; its measured cost is in validation/stability/stability.md).
    pub ccd: bool,
    /// What the hook sets when `hooks` is true (hook mode "none" is `hooks: false`).
    pub hook_mode: HookMode,
    /// Which pairs the hook runs on (default `All`). rapier recycles no contact of a hooked
    /// pair, so fewer hooked pairs cost less.
    pub hook_pairs: HookPairs,
    /// With `hook_mode: Full`, the least approach speed v_n, in sqrt(g d), at which a new contact
    /// counts as an impact and gets the rigid-impact tangential outcome (e_t, the raised friction
    /// cap). A slower new contact (a resting contact that bore no load for a step, as under a
    /// drive) keeps Coulomb's mu_p. Default 0: every new contact is an impact.
    pub impact_speed: f64,
    /// The same least approach speed for grain/plate contacts only, in sqrt(g d) (the larger of
    /// the two applies to them; default 0). Under a drive the basal grains' contacts with the
    /// bumps lose and regain load from step to step; below this speed such a contact keeps
    /// mu_p and gets no rigid-impact outcome (measured by `bench-basal`, docs/contact-model.md).
    pub plate_impact_speed: f64,
    /// Take a new contact's restitution from its approach speed at the moment it closes within
    /// the step, not at the step's start (default false). rapier's end-of-step restitution drives
    /// the normal velocity to e_n times the approach speed at the start of the impact step, so
    /// what the step's gravity and drive force add before the contact closes bounces with e = 0:
    /// a drop onto the plate at 0.05 sqrt(g d) leaves with e = 0.615 for e_n 0.8 at dt 0.01. With
    /// this set, the hook raises the pair's restitution by (v_n + a_n tau) / v_n, a_n the pair's
    /// relative acceleration along the normal from the step's body force and tau the time at
    /// which the contact's gap closes (docs/contact-model.md).
    pub restitution_at_impact: bool,
    /// Take dt, substeps, soft_ccd and contact_damping from the measured time-step rule at the
    /// drive's Gamma (`scenarios/rules/dt_rule.ron`, docs/speed.md) instead of this section (default
    /// false). Only where all four are left at their defaults: a scenario that sets any of them
    /// keeps its own step (`scenario::step_rule`).
    #[serde(skip_serializing_if = "is_false")]
    pub dt_rule: bool,
}

fn is_false(v: &bool) -> bool {
    !*v
}

/// Which contact pairs run the contact hook.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum HookPairs {
    /// Every pair (grain/grain, grain/plate, grain/wall).
    #[default]
    All,
    /// Only pairs with the plate or a wall, and pairs of a grain split across the periodic seam.
    /// Other grain/grain pairs take e_n and mu_p from the grains' collider coefficients (rapier
    /// applies the restitution to new contacts, as the hook does) and get no e_t and no
    /// sliding-friction fix: rapier's plain friction instead (see docs/speed.md).
    Plate,
}

/// What the contact hook sets (see `src/dynamics/contact_hooks.rs` and the README's
/// "Contact fidelity" section for the measured error and cost of each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum HookMode {
    /// e_n and mu_p per pair kind only.
    Restitution,
    /// Also, on new contacts, e_t (tangential restitution) and the sliding-friction fix
    /// mu_p (1 + e_n).
    Full,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            dt: 0.01,
            substeps: 4,
            stabilization_iterations: 1,
            pgs_iterations: 1,
            contact_stiffness: 2.0,
            contact_damping: 10.0,
            allowed_overlap: 0.001,
            prediction_distance: 0.02,
            soft_ccd: 0.0,
            hooks: true,
            ccd: false,
            hook_mode: HookMode::Full,
            hook_pairs: HookPairs::All,
            impact_speed: 0.0,
            plate_impact_speed: 0.0,
            restitution_at_impact: false,
            dt_rule: false,
        }
    }
}

/// Quick settling of the generated heap, before the drive starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settle {
    /// Settling ends when the kinetic energy per grain is below this, in m g d ...
    pub ke_threshold: f64,
    /// ... or after this long, in sqrt(d/g), whichever comes first.
    pub max_time: f64,
    /// Packing fraction assumed for the settled heap when sizing the initial lattice.
    pub packing_fraction: f64,
    /// Normal restitution of every contact while settling (low: the lattice collapses in place
    /// instead of splashing outwards). The scenario's own e_n apply from t = 0.
    pub restitution: f64,
    /// Time step before t = 0, in sqrt(d/g): the quick settle and the study's preparation
    /// (default: `solver.dt`, or the default's dt where the run's step is the time-step rule's:
    /// `settling`). Settling a generated lattice needs a smaller step than the driven
    /// run (grains fall from its top: see `dt_limit`), so the driven run's `solver.dt` may then
    /// be larger.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
}

impl Default for Settle {
    fn default() -> Self {
        Settle {
            ke_threshold: 1e-4,
            max_time: 60.0,
            packing_fraction: 0.6,
            restitution: 0.0,
            dt: None,
        }
    }
}

/// Output cadence. Profiles and metrics are computed every T/8.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// A grain frame (`/grains` point cloud) every k eighths of a period.
    pub frame_every_eighths: u32,
    /// A 3D scene (`/scene`, spheres with true radii) every this many frames.
    pub scene_every_frames: u32,
    /// The grains themselves (`/grains` point cloud, and the LAMMPS dump) every this many frames;
    /// the live analysis, the time series and `/metrics` still take every frame. A 47,000-grain
    /// cloud is ~2 MB: with frames every T/8, 8 logs the grains once a period. Default 1.
    pub grains_every_frames: u32,
    /// Also write every frame as a LAMMPS text dump, `<name>.dumps/<name>.<frame>.dump`.
    pub lammps_dump: bool,
    /// Close the current MCAP chunk and flush the file every this many samples (T/8 each), so
    /// that a killed run's log is readable up to there (default 8: once a period).
    pub flush_every_samples: u32,
    /// Write a checkpoint every this many periods of simulated time (P; `run`'s
    /// `--checkpoint-every-minutes` adds checkpoints by wall time). None: by wall time only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every_periods: Option<f64>,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            frame_every_eighths: 1,
            scene_every_frames: 10,
            grains_every_frames: 1,
            lammps_dump: false,
            flush_every_samples: 8,
            checkpoint_every_periods: None,
        }
    }
}

impl Scenario {
    /// The scenario written back as RON, defaults filled in.
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new().depth_limit(4);
        ron::ser::to_string_pretty(self, cfg).expect("a scenario always serialises")
    }
}
