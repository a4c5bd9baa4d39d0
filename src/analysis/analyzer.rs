//! The analyzer: every measurement of the study, frame by frame, then fitted and written.
//!
//! It is fed frames (lab frame) and the plate force of the interval before each frame, in time
//! order. The live run feeds it from the simulation (`output::analysis_output`), `grainspread
//! analyze` from an MCAP log (`io::mcap_reader`): one code path for both.

use super::basal_friction::{mu_of, mu_plate_of, BasalForce};
use super::centre_rule;
use super::packing::packing_fraction;
use super::profile::{Profile, ProfileGrid};
use super::shape::{self, Shape};
use super::spreading::{exponent_band, spreading_of_run, ExponentBand, Regimes, Spreading};
use super::velocity_field::{centre_of_mass_vx, NodeMeans, VelocityField};
use crate::analysis::frame::Frame;
use crate::geometry::Sphere;
use crate::scenario::{Analysis, Derived, Plate, Scenario};
use serde::{Deserialize, Serialize};

/// One analysed frame.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// Time since the drive started, in sqrt(d/g).
    pub t: f64,
    pub t_over_period: f64,
    /// H and W, in d.
    pub height: f64,
    pub width: f64,
    /// Centre of the droplet's span, in d.
    pub centre: f64,
    /// H and W by the peer's grain-centre rule (`centre_rule`), in d.
    #[serde(default)]
    pub height_centre: f64,
    #[serde(default)]
    pub width_centre: f64,
    /// Packing fraction phi (planar cuts).
    pub phi: Option<f64>,
    /// +1 parabolic, -1 triangular (see `shape`).
    pub shape_index: Option<f64>,
    /// RMS residual of the parabolic fit, in d.
    pub parabola_rms: Option<f64>,
    /// Kinetic energy per grain, translational and rotational, in m g d.
    pub ke_trans: f64,
    pub ke_rot: f64,
    /// Mean of the total over the period ending at t (None during the first period).
    pub ke_period_mean: Option<f64>,
    /// Plate force on the grains over the interval before this frame, in m g.
    pub basal: Option<BasalForce>,
    /// mu = <|F_x|>/<F_z> over the `window_periods` ending at t (None before a full window).
    pub mu: Option<f64>,
    /// The same ratio from the plate's force on all grains (bottom layer's inertia included).
    pub mu_plate: Option<f64>,
    /// The body width W_body (`Profile::body_width` at `analysis.body_height`), in d; 0 in
    /// analyses written before it was a row's.
    #[serde(default)]
    pub width_body: f64,
}

/// A mean over the second regime (or the run's last window when the run is shorter).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Plateau {
    pub mean: f64,
    /// Standard deviation of the values averaged.
    pub std: f64,
    pub n: usize,
    /// From which t/T the values were taken.
    pub from_t_over_period: f64,
    /// Whether the values lie in the second regime (t - t0 > break), not just the last window.
    pub second_regime: bool,
}

/// The spreading fits to the body width W_body (a diagnostic; `Profile::body_width`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BodySpreading {
    /// `analysis.body_height`: the body's bins stand at least this over the profile's minimum, d.
    pub body_height: f64,
    /// W_body at the last frame, in d.
    pub last_width: f64,
    pub spreading: Spreading,
}

/// The study's scalar results of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    pub name: String,
    pub n_grains: usize,
    /// lambda (0 for the smooth plate).
    pub lambda: f64,
    pub gamma: f64,
    pub omega: f64,
    /// I = a w / sqrt(g d).
    pub inertial_number: f64,
    pub period: f64,
    pub frames: usize,
    pub first: Option<Row>,
    pub last: Option<Row>,
    pub spreading: Spreading,
    /// The same fits to W by the peer's grain-centre rule (`centre_rule`).
    #[serde(default)]
    pub spreading_centre: Option<Spreading>,
    /// The same fits to the body width W_body (`Profile::body_width`): a diagnostic that
    /// leaves out the droplet's foot of loose grains, not the study's W.
    #[serde(default)]
    pub spreading_body: Option<BodySpreading>,
    /// How far m and n of `spreading` move with W(t0) moved by one profile cell and the break
    /// moved to 12 T and 20 T (`spreading::exponent_band`); None before the first profile.
    #[serde(default)]
    pub exponent_band: Option<ExponentBand>,
    /// Shape at the frame nearest 3 T and at the last frame.
    pub shape_at_3t: Option<(f64, Shape)>,
    pub shape_last: Option<(f64, Shape)>,
    pub mu_plateau: Option<Plateau>,
    pub mu_max: Option<f64>,
    /// The first mu (the first full window, t = window_periods T).
    pub first_mu: Option<f64>,
    /// Largest mu over the two regimes: windows wholly after t0 (t >= t0 + window), so the
    /// start-up transient (the plate set moving under a heap at rest) is left out.
    #[serde(default)]
    pub mu_max_regimes: Option<f64>,
    /// The first mu of the regimes (the window [t0, t0 + window]).
    #[serde(default)]
    pub first_mu_regimes: Option<f64>,
    /// Largest `mu_plate` (plate force on all grains) over the same windows as `mu_max_regimes`.
    #[serde(default)]
    pub mu_plate_max_regimes: Option<f64>,
    /// Plateau of `mu_plate`, over the same windows as `mu_plateau`.
    #[serde(default)]
    pub mu_plate_plateau: Option<Plateau>,
    pub phi_plateau: Option<Plateau>,
    /// Velocity fields: centre t/T, frames averaged, nodes with data, largest mean |v|.
    pub velocity_fields: Vec<(f64, usize, usize, f64)>,
    /// Depth-averaged velocities of each field's columns at `velocity_profiles_at`.
    #[serde(default)]
    pub velocity_columns: Vec<ColumnVelocity>,
}

/// The depth-averaged velocity of one column of a velocity field
/// ([`VelocityField::column_mean`]), in sqrt(g d).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct ColumnVelocity {
    /// Centre of the field's window, t/T.
    pub t_over_period: f64,
    /// Where the column stands, x / (W/2) from the droplet's centre, and x in d.
    pub x_over_half_width: f64,
    pub x: f64,
    /// Lab frame (the study's field).
    pub vx: f64,
    pub vz: f64,
    /// The droplet's centre-of-mass v_x over the window ([`VelocityField::drift_vx`]): the
    /// spreading flow of the column is `vx - drift_vx`.
    #[serde(default)]
    pub drift_vx: f64,
}

/// The analysed frames of an [`Analyzer`], for checkpoints.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnalyzerState {
    n_grains: usize,
    rows: Vec<Row>,
    profiles: Vec<(usize, Profile)>,
    fields: Vec<VelocityField>,
}

/// Feeds on frames; see the module doc.
pub struct Analyzer {
    pub name: String,
    pub options: Analysis,
    pub derived: Derived,
    lambda: f64,
    n_grains: usize,
    ly: f64,
    periodic: bool,
    grid: ProfileGrid,
    /// The plate spheres' centre height for the centre rule, in d (a smooth plate: its surface
    /// minus 0.5, as if spheres of diameter 1 stood on it).
    z0_centre: f64,
    pub rows: Vec<Row>,
    /// The profiles kept, by row index ([`Analyzer::profile`]): the first frame's, the last's
    /// and the nearest to each of `profiles_at_periods` and 3 T (the frames the report and the
    /// drawn profiles read). The others are measured, reduced to their row and dropped, so that
    /// a 120-period run's checkpoint and relay carry a few profiles, not a thousand.
    profiles: Vec<(usize, Profile)>,
    pub fields: Vec<VelocityField>,
}

impl Analyzer {
    /// An analyzer for a run of `s` on the plate `bumps` (plate frame).
    pub fn new(s: &Scenario, bumps: &[Sphere]) -> Analyzer {
        let derived = Derived::of(s);
        let grid = ProfileGrid::for_plate(s, derived.r_max, bumps);
        let z0_centre = if bumps.is_empty() {
            grid.floor.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - 0.5
        } else {
            bumps.iter().map(|b| b.centre[2]).sum::<f64>() / bumps.len() as f64
        };
        Analyzer {
            name: s.name.clone(),
            options: s.analysis.clone(),
            lambda: match s.plate {
                Plate::Smooth => 0.0,
                Plate::Bumpy { lambda } => lambda,
            },
            n_grains: 0,
            ly: s.domain.ly,
            periodic: s.domain.y_boundary == crate::scenario::YBoundary::Periodic,
            grid,
            z0_centre,
            derived,
            rows: Vec::new(),
            profiles: Vec::new(),
            fields: Vec::new(),
        }
    }

    /// What a checkpoint keeps: the frames analysed so far (the rest comes from the scenario).
    pub fn state(&self) -> AnalyzerState {
        AnalyzerState {
            n_grains: self.n_grains,
            rows: self.rows.clone(),
            profiles: self.profiles.clone(),
            fields: self.fields.clone(),
        }
    }

    /// The finished velocity fields' means, field by field (None for a field still open):
    /// what a checkpoint carries after [`Analyzer::state`].
    pub fn field_means(&self) -> Vec<Option<NodeMeans>> {
        self.fields
            .iter()
            .map(|f| f.finished_means().cloned())
            .collect()
    }

    /// Goes on from a checkpoint's state and its fields' means (`means` empty for a checkpoint
    /// written before fields were finished: each field is then finished at the next frame past
    /// its window, from its sums).
    pub fn restore(
        &mut self,
        s: AnalyzerState,
        means: Vec<Option<NodeMeans>>,
    ) -> Result<(), String> {
        if !means.is_empty() && means.len() != s.fields.len() {
            return Err(format!(
                "{} velocity fields' means for {} fields",
                means.len(),
                s.fields.len()
            ));
        }
        self.n_grains = s.n_grains;
        self.rows = s.rows;
        self.profiles = s.profiles;
        self.fields = s.fields;
        for (f, m) in self.fields.iter_mut().zip(means) {
            if let Some(m) = m {
                f.restore_means(m);
            }
        }
        self.fields.iter().try_for_each(VelocityField::check)
    }

    /// Analyses one frame; `basal` is the plate force over the interval since the last frame.
    pub fn add(&mut self, f: &Frame, basal: Option<BasalForce>) -> Row {
        let period = self.derived.period;
        let t_over_period = f.t / period;
        self.n_grains = f.len();
        let profile = self.grid.measure(&f.positions, &f.radii, f.plate_x);
        let shp = shape::shape(&profile);
        let phi = packing_fraction(
            &profile,
            &f.positions,
            &f.radii,
            self.derived.r_max,
            self.ly,
            self.periodic,
        );
        let (ke_trans, ke_rot) = f.kinetic_energy_split();
        let centre_bins =
            centre_rule::profile(&f.positions, self.z0_centre, 2.0 * self.derived.r_max);
        let (height_centre, width_centre) =
            centre_rule::height_width(&centre_bins).unwrap_or((0.0, 0.0));
        let mut row = Row {
            t: f.t,
            t_over_period,
            height: profile.height,
            width: profile.width,
            centre: profile.centre,
            height_centre,
            width_centre,
            phi,
            shape_index: shp.map(|s| s.shape_index),
            parabola_rms: shp.map(|s| s.parabola_rms),
            ke_trans,
            ke_rot,
            ke_period_mean: None,
            basal,
            mu: None,
            mu_plate: None,
            width_body: profile.body_width(self.options.body_height),
        };
        // Trailing means over the rows within one period / one window (this row included).
        let eps = 1e-9;
        if t_over_period >= 1.0 - eps {
            let from = t_over_period - 1.0 + eps;
            let recent: Vec<f64> = self
                .rows
                .iter()
                .filter(|r| r.t_over_period > from)
                .map(|r| r.ke_trans + r.ke_rot)
                .chain([ke_trans + ke_rot])
                .collect();
            row.ke_period_mean = Some(recent.iter().sum::<f64>() / recent.len() as f64);
        }
        let w = self.options.window_periods;
        if t_over_period >= w - eps {
            let from = t_over_period - w + eps;
            let intervals: Vec<BasalForce> = self
                .rows
                .iter()
                .filter(|r| r.t_over_period > from)
                .filter_map(|r| r.basal)
                .chain(basal)
                .collect();
            let covered: f64 = intervals.iter().map(|b| b.duration).sum();
            if covered >= (w - 0.25) * period {
                row.mu = mu_of(&intervals);
                row.mu_plate = mu_plate_of(&intervals);
            }
        }
        // Velocity fields whose window holds this frame.
        let half = w / 2.0;
        for &tc in &self.options.velocity_at_periods {
            if (t_over_period - tc).abs() > half + eps {
                continue;
            }
            let k = match self
                .fields
                .iter()
                .position(|v| (v.t_over_period - tc).abs() < eps)
            {
                Some(k) => k,
                None => {
                    let zmin = profile.z.iter().cloned().fold(f64::INFINITY, f64::min);
                    self.fields.push(VelocityField::new(
                        tc,
                        profile.width / 2.0 + 5.0,
                        zmin - 1.0,
                        profile.height + 4.0,
                    ));
                    self.fields.len() - 1
                }
            };
            let drift = centre_of_mass_vx(&f.velocities, &f.masses);
            self.fields[k].add(&f.positions, &f.velocities, profile.centre, drift);
        }
        // Fields whose window this frame is past: reduced to their means.
        for field in &mut self.fields {
            if t_over_period > field.t_over_period + half + eps {
                field.finish();
            }
        }
        self.rows.push(row);
        self.profiles.push((self.rows.len() - 1, profile));
        self.drop_unread_profiles();
        row
    }

    /// The profile of row `k`, if it is one of those kept (see `profiles`).
    pub fn profile(&self, k: usize) -> Option<&Profile> {
        self.profiles.iter().find(|(i, _)| *i == k).map(|(_, p)| p)
    }

    /// The rows `drawn` (from [`Analyzer::drawn_profiles`]) with their profiles.
    pub fn drawn_rows<'a>(
        &'a self,
        drawn: &'a [usize],
    ) -> impl Iterator<Item = (&'a Row, &'a Profile)> + 'a {
        drawn
            .iter()
            .filter_map(|&k| Some((&self.rows[k], self.profile(k)?)))
    }

    /// Keeps the profiles of the first and the last row and of the rows nearest to each of
    /// `profiles_at_periods` and 3 T so far. The nearest row to a time over the rows so far is
    /// the nearest over the whole run once the run is past it (`nearest` takes the first of
    /// equals), and the latest row before: so what is kept at the end is what the whole run's
    /// report and drawn profiles read.
    fn drop_unread_profiles(&mut self) {
        let last = self.rows.len().saturating_sub(1);
        let wanted: Vec<usize> = self
            .options
            .profiles_at_periods
            .iter()
            .chain(&[3.0])
            .filter_map(|&t| self.nearest(t))
            .chain([0, last])
            .collect();
        self.profiles.retain(|(i, _)| wanted.contains(i));
    }

    fn regimes(&self) -> Regimes {
        Regimes {
            t0_periods: self.options.t0_periods,
            break_periods: self.options.break_periods,
            min_periods: self.options.min_periods,
        }
    }

    /// Index of the frame nearest t/T.
    pub fn nearest(&self, t_over_period: f64) -> Option<usize> {
        (0..self.rows.len()).min_by(|&a, &b| {
            let da = (self.rows[a].t_over_period - t_over_period).abs();
            let db = (self.rows[b].t_over_period - t_over_period).abs();
            da.total_cmp(&db)
        })
    }

    /// The frames whose profiles are drawn: the nearest to each `profiles_at_periods` within the
    /// run, and the last.
    pub fn drawn_profiles(&self) -> Vec<usize> {
        let last_t = self.rows.last().map_or(0.0, |r| r.t_over_period);
        let mut idx: Vec<usize> = self
            .options
            .profiles_at_periods
            .iter()
            .filter(|&&t| t <= last_t + 1e-9)
            .filter_map(|&t| self.nearest(t))
            .collect();
        idx.extend(self.rows.len().checked_sub(1));
        idx.sort_unstable();
        idx.dedup();
        idx
    }

    fn plateau(&self, value: impl Fn(&Row) -> Option<f64>) -> Option<Plateau> {
        let last_t = self.rows.last()?.t_over_period;
        let second = self.options.t0_periods + self.options.break_periods;
        let (from, second_regime) = if last_t > second + self.options.window_periods {
            (second, true)
        } else {
            (last_t - self.options.window_periods, false)
        };
        let v: Vec<f64> = self
            .rows
            .iter()
            .filter(|r| r.t_over_period >= from)
            .filter_map(&value)
            .collect();
        if v.is_empty() {
            return None;
        }
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        Some(Plateau {
            mean,
            std: var.sqrt(),
            n: v.len(),
            from_t_over_period: from,
            second_regime,
        })
    }

    /// mu of the windows wholly inside the regimes (t >= t0 + window), in time order.
    fn mu_in_regimes(&self) -> impl Iterator<Item = f64> + '_ {
        self.in_regimes(|r| r.mu)
    }

    /// `f` of the rows wholly inside the regimes (t >= t0 + window), in time order.
    fn in_regimes(&self, f: fn(&Row) -> Option<f64>) -> impl Iterator<Item = f64> + '_ {
        let from = self.options.t0_periods + self.options.window_periods - 1e-9;
        self.rows
            .iter()
            .filter(move |r| r.t_over_period >= from)
            .filter_map(f)
    }

    /// The run's scalar results and fits.
    pub fn report(&self) -> Report {
        let t: Vec<f64> = self.rows.iter().map(|r| r.t_over_period).collect();
        let w: Vec<f64> = self.rows.iter().map(|r| r.width).collect();
        let wc: Vec<f64> = self.rows.iter().map(|r| r.width_centre).collect();
        let wb = self.body_widths();
        let shape_at = |k: Option<usize>| {
            k.and_then(|k| shape::shape(self.profile(k)?).map(|s| (self.rows[k].t_over_period, s)))
        };
        let spreading = spreading_of_run(&t, &w, self.regimes());
        Report {
            name: self.name.clone(),
            n_grains: self.n_grains,
            lambda: self.lambda,
            gamma: self.derived.gamma,
            omega: self.derived.omega,
            inertial_number: self.derived.inertial_number,
            period: self.derived.period,
            frames: self.rows.len(),
            first: self.rows.first().copied(),
            last: self.rows.last().copied(),
            exponent_band: self
                .profile(0)
                .map(|p| exponent_band(&t, &w, &spreading, p.cell)),
            spreading,
            spreading_centre: Some(spreading_of_run(&t, &wc, self.regimes())),
            spreading_body: wb.last().map(|&last_width| BodySpreading {
                body_height: self.options.body_height,
                last_width,
                spreading: spreading_of_run(&t, &wb, self.regimes()),
            }),
            shape_at_3t: shape_at(self.nearest(3.0)),
            shape_last: shape_at(self.rows.len().checked_sub(1)),
            mu_plateau: self.plateau(|r| r.mu),
            mu_max: self.rows.iter().filter_map(|r| r.mu).reduce(f64::max),
            first_mu: self.rows.iter().find_map(|r| r.mu),
            mu_max_regimes: self.mu_in_regimes().reduce(f64::max),
            first_mu_regimes: self.mu_in_regimes().next(),
            mu_plate_max_regimes: self.in_regimes(|r| r.mu_plate).reduce(f64::max),
            mu_plate_plateau: self.plateau(|r| r.mu_plate),
            phi_plateau: self.plateau(|r| r.phi),
            velocity_fields: self
                .fields
                .iter()
                .map(|f| {
                    let nodes = f.nodes();
                    let vmax = nodes.iter().map(|n| n.speed).fold(0.0, f64::max);
                    (f.t_over_period, f.frames, nodes.len(), vmax)
                })
                .collect(),
            velocity_columns: self.velocity_columns(),
        }
    }

    /// W_body of every analysed frame, in d (`analysis.body_height`).
    pub fn body_widths(&self) -> Vec<f64> {
        self.rows.iter().map(|r| r.width_body).collect()
    }

    /// W/2 at the frame nearest `t_over_period` (0 with no frame): where the vertical velocity
    /// profiles and column means of a field are taken, at fractions of it.
    pub fn half_width_at(&self, t_over_period: f64) -> f64 {
        self.nearest(t_over_period)
            .map_or(0.0, |k| self.rows[k].width / 2.0)
    }

    fn velocity_columns(&self) -> Vec<ColumnVelocity> {
        let mut out = Vec::new();
        for f in &self.fields {
            let half = self.half_width_at(f.t_over_period);
            for &q in &self.options.velocity_profiles_at {
                if let Some((vx, vz)) = f.column_mean(q * half) {
                    out.push(ColumnVelocity {
                        t_over_period: f.t_over_period,
                        x_over_half_width: q,
                        x: q * half,
                        vx,
                        vz,
                        drift_vx: f.drift_vx(),
                    });
                }
            }
        }
        out
    }
}
