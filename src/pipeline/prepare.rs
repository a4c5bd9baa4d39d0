//! The study's preparation protocol (droplet-study.md, "Preparing the droplet"), as stages:
//! pour (pluviation from a randomly diluted simple cubic lattice between two walls) -> settle ->
//! shake the whole box at Gamma 4.38 -> relax -> open the walls slowly, remove them once no
//! grain touches them -> final relaxation until the kinetic energy per grain is small and steady.
//! Parameters: the scenario's `preparation` section (src/scenario/preparation.rs).
//!
//! The heap settles on the scenario's own plate; the contacts are the scenario's throughout
//! (the walls are frictionless, with grain/grain restitution). The shake is applied as the body
//! force of the box frame (plate and walls fixed, grains feel -x_box''), with the box moving as
//! x_box(t) = a (1 - cos w t), so that it starts and stops at rest.

use super::run::profile_grid;
use super::simulation::{SimError, Simulation};
use crate::analysis::profile::Profile;
use crate::dynamics::scene::Scene;
use crate::dynamics::ColliderKind;
use crate::geometry::Sphere;
use crate::io::heap_file::{self, HeapFile};
use crate::output::progress::Progress;
use crate::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Bumped when the protocol's code changes what a heap looks like (it enters the cache hash).
pub const PROTOCOL_CODE_VERSION: u32 = 1;

/// Half thickness of the x walls, in d.
const WALL_HALF: f64 = 2.5;
/// Time between checks, KE samples and progress updates, in sqrt(d/g).
const SAMPLE_EVERY: f64 = 0.1;

/// The protocol's stages, in order.
pub const STAGES: [&str; 5] = ["pour", "shake", "relax", "open", "final"];

/// A stage's name read back from a checkpoint, as its `STAGES` entry.
fn stage_of<E: serde::de::Error>(name: &str) -> Result<&'static str, E> {
    STAGES
        .iter()
        .find(|s| **s == name)
        .copied()
        .ok_or_else(|| E::custom(format!("unknown preparation stage `{name}`")))
}

/// How to prepare.
#[derive(Default)]
pub struct PrepOptions {
    pub progress: bool,
    /// Set (by Ctrl-C) to stop; without checkpoints nothing is written then.
    pub interrupt: Arc<AtomicBool>,
    /// When to write checkpoints and stop to be resumed (None: never).
    pub checkpoints: Option<super::checkpoint::Checkpointing>,
}

/// Why a preparation did not produce a heap.
#[derive(Debug, thiserror::Error)]
pub enum PrepError {
    #[error("preparation stage `{stage}`: {error}")]
    Sim {
        stage: &'static str,
        error: SimError,
    },
    /// Ctrl-C or SIGTERM: where it stopped. `t` is the preparation's time, `stage_t` the time
    /// into the stage, both in sqrt(d/g); `periods` the shaking periods done (shake stage only).
    #[error("preparation interrupted in stage `{stage}` at t = {t:.2} ({stage_t:.2} into the stage{}); no heap written, nothing replaced",
        periods.map(|p| format!(", period {p:.2} of the shake")).unwrap_or_default())]
    Interrupted {
        stage: &'static str,
        t: f64,
        stage_t: f64,
        periods: Option<f64>,
    },
    /// Stopped on a limit or a signal with a checkpoint written (exit code 75), or Ctrl-C
    /// with a checkpoint (`interrupted`, exit code 130).
    #[error("preparation stopped by {reason} in stage `{stage}` at t = {t:.2}; checkpoint {}; no heap written yet", checkpoint.display())]
    Stopped {
        stage: &'static str,
        t: f64,
        reason: String,
        checkpoint: std::path::PathBuf,
        interrupted: bool,
    },
    /// A checkpoint that cannot be written or read back.
    #[error("{0}")]
    Checkpoint(String),
}

/// One stage, as numbers.
#[derive(Debug, Clone, Serialize)]
pub struct StageReport {
    pub name: &'static str,
    /// Simulated time of the stage, in sqrt(d/g).
    pub time: f64,
    pub steps: u64,
    /// Kinetic energy per grain at the end, in m g d.
    pub ke_end: f64,
    /// Relaxations: the criterion was met (false: relax_max_time ended it). Open: the walls
    /// came free before reaching the box ends.
    pub converged: bool,
    pub wall_s: f64,
}

/// One sample of the kinetic-energy log.
#[derive(Debug, Clone, Serialize)]
pub struct KeSample {
    /// Preparation time since the pour began, in sqrt(d/g).
    pub t: f64,
    pub stage: &'static str,
    /// Kinetic energy per grain (translation + rotation, box frame), in m g d.
    pub ke_per_grain: f64,
    /// Position of the right wall's face, in d (NaN once removed).
    pub wall_x: f64,
}

// Read back from checkpoints: the stage names as text, then as their `STAGES` entry.
impl<'de> Deserialize<'de> for StageReport {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Raw {
            name: String,
            time: f64,
            steps: u64,
            ke_end: f64,
            converged: bool,
            wall_s: f64,
        }
        let r = Raw::deserialize(d)?;
        Ok(StageReport {
            name: stage_of(&r.name)?,
            time: r.time,
            steps: r.steps,
            ke_end: r.ke_end,
            converged: r.converged,
            wall_s: r.wall_s,
        })
    }
}

impl<'de> Deserialize<'de> for KeSample {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Raw {
            t: f64,
            stage: String,
            ke_per_grain: f64,
            wall_x: f64,
        }
        let r = Raw::deserialize(d)?;
        Ok(KeSample {
            t: r.t,
            stage: stage_of(&r.stage)?,
            ke_per_grain: r.ke_per_grain,
            wall_x: r.wall_x,
        })
    }
}

/// What the preparation measured on the final heap.
#[derive(Debug, Clone, Serialize)]
pub struct PrepReport {
    pub protocol: String,
    pub n_grains: usize,
    pub n_plate_spheres: usize,
    /// Initial wall gap, in d.
    pub wall_gap: f64,
    /// Height of the pouring lattice's top layer, in d.
    pub lattice_top: f64,
    /// Where the walls were removed (face position, |x|), in d.
    pub walls_removed_at: f64,
    pub stages: Vec<StageReport>,
    /// Contact width W and height H of the final heap (the study's profile definitions), in d.
    pub width: f64,
    pub height: f64,
    /// Width of the flat top: bins within 1 d of the maximum, in d.
    pub top_width: f64,
    /// Packing fraction of the core: grain volume with centres in |x| < W/4,
    /// plate_top + 1 d < z < profile top - 1 d, over that box's volume.
    pub packing_fraction: f64,
    /// Angles of the two slip faces, degrees: straight-line fit of the profile where it is
    /// between 20 % and 80 % of H.
    pub slope_left_deg: f64,
    pub slope_right_deg: f64,
    pub wall_s: f64,
    /// Peak resident memory of the process, in MiB (Linux VmHWM; 0 elsewhere).
    pub peak_memory_mib: f64,
}

/// The pouring lattice: a simple cubic lattice of step `lattice_step` between the walls, filled
/// layer by layer from the bottom, each site kept with probability `occupancy`, until `n` grains.
/// Diameters uniform in [diameter_min, diameter_max]. Returns the grains and the top layer's height.
pub fn pour_lattice(s: &Scenario, n: usize, gap: f64) -> (Vec<Sphere>, f64) {
    let p = &s.preparation;
    let der = crate::scenario::Derived::of(s);
    let (dmin, dmax) = (s.grains.diameter_min, s.grains.diameter_max);
    let margin = dmax / 2.0 + 0.01 * dmax;
    let step = p.lattice_step;
    let nx = (((gap - 2.0 * margin) / step).floor() as i64 + 1).max(1);
    let ny = (((s.domain.ly - 2.0 * margin) / step).floor() as i64 + 1).max(1);
    let x0 = -((nx - 1) as f64) * step / 2.0;
    let y0 = s.domain.ly / 2.0 - ((ny - 1) as f64) * step / 2.0;
    let z0 = der.plate_top + margin + 0.05 * dmax;
    let mut rng = Pcg64::seed_from_u64(s.seed ^ 0x5eed_0f_9a11);
    let mut out = Vec::with_capacity(n);
    let mut k = 0i64;
    let mut top = z0;
    while out.len() < n {
        let z = z0 + k as f64 * step;
        for j in 0..ny {
            for i in 0..nx {
                if out.len() < n && rng.random_bool(p.occupancy) {
                    let d = if dmax > dmin {
                        rng.random_range(dmin..dmax)
                    } else {
                        dmin
                    };
                    out.push(Sphere {
                        centre: [x0 + i as f64 * step, y0 + j as f64 * step, z],
                        radius: d / 2.0,
                    });
                    top = z;
                }
            }
        }
        k += 1;
    }
    (out, top)
}

/// The preparation in progress: the simulation, the walls, the log.
struct Prep<'a> {
    sim: Simulation,
    /// The scenario as the user gave it (`sim` runs a walled copy of it).
    original: Scenario,
    opts: &'a PrepOptions,
    progress: Progress,
    /// The step loop's own state (what a checkpoint keeps besides the simulation).
    st: PrepLoop,
    every: u64,
    last_checkpoint: Instant,
    wall0: Instant,
    /// Steps taken by this process (for `--max-steps`).
    chunk_steps: u64,
}

/// Where the preparation is: what a checkpoint holds besides the simulation.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct PrepLoop {
    /// Right wall face position (the left is at -wall_x), in d.
    wall_x: f64,
    walls: Option<[RigidBodyHandle; 2]>,
    /// Preparation time, in sqrt(d/g).
    t: f64,
    log: Vec<KeSample>,
    /// The stages done.
    stages: Vec<StageReport>,
    /// The current stage's step and, for relaxations, since when the energy was below its
    /// threshold (t, sqrt(d/g)).
    k: u64,
    below_since: Option<f64>,
    /// Where the walls were removed, once they were (|x|, d).
    removed_at: Option<f64>,
    /// Initial wall gap and the lattice's top, in d (for the report).
    gap: f64,
    lattice_top: f64,
    /// Wall seconds of the earlier chunks.
    wall_before: f64,
}

/// A preparation's checkpoint, written by reference.
#[derive(Serialize)]
struct PrepStateRef<'a> {
    sim: super::simulation::SimStateRef<'a>,
    st: &'a PrepLoop,
}

/// A preparation's checkpoint read back.
#[derive(Deserialize)]
struct PrepState {
    sim: super::simulation::SimState,
    st: PrepLoop,
}

impl Prep<'_> {
    /// Between two steps of stage `stage` at its step `k` (and `below_since`): writes a
    /// checkpoint when one is due, and stops (Err) on a limit, a signal or Ctrl-C.
    fn between_steps(
        &mut self,
        stage: &'static str,
        k: u64,
        below_since: Option<f64>,
    ) -> Result<(), PrepError> {
        let Some(c) = &self.opts.checkpoints else {
            return Ok(());
        };
        let interrupted = self.opts.interrupt.load(Ordering::Relaxed);
        let stop = c.stop_reason(self.chunk_steps);
        self.chunk_steps += 1;
        let by_wall = c
            .every_wall
            .is_some_and(|e| self.last_checkpoint.elapsed() >= e);
        if !(interrupted || stop.is_some() || by_wall) {
            return Ok(());
        }
        self.st.k = k;
        self.st.below_since = below_since;
        let path = c.path.clone();
        let written = self.write_checkpoint(stage, &path)?;
        self.progress.note(format!(
            "checkpoint in stage `{stage}` at t = {:.2} (step {k} of the stage): {} ({:.1} MB, {:.2} s)",
            self.st.t,
            path.display(),
            written.bytes as f64 / 1e6,
            written.seconds
        ));
        self.last_checkpoint = Instant::now();
        match (stop, interrupted) {
            (Some(reason), _) => Err(PrepError::Stopped {
                stage,
                t: self.st.t,
                reason,
                checkpoint: path,
                interrupted: false,
            }),
            (None, true) => Err(PrepError::Stopped {
                stage,
                t: self.st.t,
                reason: "Ctrl-C".to_string(),
                checkpoint: path,
                interrupted: true,
            }),
            _ => Ok(()),
        }
    }

    fn write_checkpoint(
        &mut self,
        stage: &'static str,
        path: &std::path::Path,
    ) -> Result<crate::io::checkpoint_file::Written, PrepError> {
        let original = &self.original;
        let output = self
            .opts
            .checkpoints
            .as_ref()
            .map_or_else(|| path.to_path_buf(), |c| c.output.clone());
        let mut st = self.st.clone();
        st.wall_before += self.wall0.elapsed().as_secs_f64();
        let header = crate::io::checkpoint_file::Header {
            kind: "prepare".to_string(),
            scenario_name: original.name.clone(),
            scenario_ron: original.to_ron(),
            source_ron: String::new(),
            build_id: super::checkpoint::build_id(),
            grainspread_version: env!("CARGO_PKG_VERSION").to_string(),
            steps: st.k,
            t: st.t,
            periods_done: 0.0,
            stage: Some(stage.to_string()),
            out_dir: output,
            n_grains: self.sim.n_grains(),
            wall_s: st.wall_before,
        };
        let state = PrepStateRef {
            sim: self.sim.state(),
            st: &st,
        };
        crate::io::checkpoint_file::write(path, &header, &state)
            .map_err(|e| PrepError::Checkpoint(format!("cannot write {}: {e}", path.display())))
    }

    fn dt(&self) -> f64 {
        self.sim.scenario.solver.dt
    }

    fn ke(&self) -> f64 {
        self.sim.frame().kinetic_energy_per_grain()
    }

    /// One step with horizontal body force `gx` (box frame); walls moved to `wall_x`.
    /// Every SAMPLE_EVERY: checks, logs, and returns Some(KE).
    fn step(&mut self, stage: &'static str, gx: f64, k: u64) -> Result<Option<f64>, PrepError> {
        if let Some([l, r]) = self.st.walls {
            let off = (self.st.wall_x + WALL_HALF) as Real;
            let w = &mut self.sim.scene.world;
            w.bodies[l].set_next_kinematic_translation(Vector::new(-off, 0.0, 0.0));
            w.bodies[r].set_next_kinematic_translation(Vector::new(off, 0.0, 0.0));
        }
        self.sim.raw_step(Vector::new(gx as Real, 0.0, -1.0), None);
        self.st.t += self.dt();
        if (k + 1) % self.every != 0 {
            return Ok(None);
        }
        self.sim
            .check(k + 1, self.st.t)
            .map_err(|error| PrepError::Sim { stage, error })?;
        if self.opts.checkpoints.is_none() && self.opts.interrupt.load(Ordering::Relaxed) {
            let stage_t = (k + 1) as f64 * self.dt();
            let p = &self.sim.scenario.preparation;
            let periods = (stage == "shake" && p.shake_gamma > 0.0 && p.shake_amplitude > 0.0)
                .then(|| {
                    let omega = (p.shake_gamma / p.shake_amplitude).sqrt();
                    stage_t * omega / (2.0 * std::f64::consts::PI)
                });
            return Err(PrepError::Interrupted {
                stage,
                t: self.st.t,
                stage_t,
                periods,
            });
        }
        let ke = self.ke();
        self.st.log.push(KeSample {
            t: self.st.t,
            stage,
            ke_per_grain: ke,
            wall_x: if self.st.walls.is_some() {
                self.st.wall_x
            } else {
                f64::NAN
            },
        });
        Ok(Some(ke))
    }

    fn finish_stage(&mut self, name: &'static str, steps: u64, converged: bool, wall0: Instant) {
        self.st.stages.push(StageReport {
            name,
            time: steps as f64 * self.dt(),
            steps,
            ke_end: self.ke(),
            converged,
            wall_s: wall0.elapsed().as_secs_f64(),
        });
        self.st.k = 0;
        self.st.below_since = None;
    }

    /// Relaxes until KE per grain < ke_threshold for steady_time, or relax_max_time.
    fn relax(&mut self, name: &'static str) -> Result<(), PrepError> {
        let p = self.sim.scenario.preparation.clone();
        let wall0 = Instant::now();
        let max_steps = (p.relax_max_time / self.dt()).ceil() as u64;
        self.progress.stage(name, max_steps);
        // From the checkpoint's step when resumed, else from 0.
        let mut below_since = self.st.below_since;
        let mut converged = false;
        let mut k = self.st.k;
        while k < max_steps {
            self.between_steps(name, k, below_since)?;
            let ke = self.step(name, 0.0, k)?;
            k += 1;
            if let Some(ke) = ke {
                if ke < p.ke_threshold {
                    let since = *below_since.get_or_insert(self.st.t);
                    if self.st.t - since >= p.steady_time - 1e-9 {
                        converged = true;
                        break;
                    }
                } else {
                    below_since = None;
                }
                self.progress.update(
                    k,
                    format!(
                        "t = {:.1}, KE/grain {ke:.2e} (< {:.0e} steady)",
                        self.st.t, p.ke_threshold
                    ),
                );
            }
        }
        self.finish_stage(name, k, converged, wall0);
        Ok(())
    }

    /// Shakes the whole box: x_box(t) = a (1 - cos w t), body force -a w^2 cos(w t).
    fn shake(&mut self) -> Result<(), PrepError> {
        let p = self.sim.scenario.preparation.clone();
        let wall0 = Instant::now();
        let omega = (p.shake_gamma / p.shake_amplitude.max(1e-300)).sqrt();
        let period = 2.0 * std::f64::consts::PI / omega;
        let dt = self.dt();
        let n = if p.shake_gamma > 0.0 && p.shake_amplitude > 0.0 {
            (p.shake_periods * period / dt).round() as u64
        } else {
            0
        };
        self.progress.stage("shake", n);
        for k in self.st.k..n {
            self.between_steps("shake", k, None)?;
            let tm = (k as f64 + 0.5) * dt;
            let gx = -p.shake_amplitude * omega * omega * (omega * tm).cos();
            if let Some(ke) = self.step("shake", gx, k)? {
                self.progress.update(
                    k + 1,
                    format!(
                        "period {:.1}/{} at Gamma {}, KE/grain {ke:.2e}",
                        (k + 1) as f64 * dt / period,
                        p.shake_periods,
                        p.shake_gamma
                    ),
                );
            }
        }
        self.finish_stage("shake", n, true, wall0);
        Ok(())
    }

    /// Moves both walls apart at wall_speed; removes them once no grain is within touch_gap of
    /// either, or when they reach the box ends.
    fn open(&mut self) -> Result<(), PrepError> {
        let p = self.sim.scenario.preparation.clone();
        let wall0 = Instant::now();
        let dt = self.dt();
        let end = self.sim.scenario.domain.lx / 2.0 - self.sim.scenario.drive.amplitude - 2.0;
        let total = ((end - self.st.wall_x).max(0.0) / p.wall_speed / dt).ceil() as u64;
        self.progress.stage("open", total);
        let mut k = self.st.k;
        let mut free = false;
        while self.st.wall_x < end {
            self.between_steps("open", k, None)?;
            self.st.wall_x = (self.st.wall_x + p.wall_speed * dt).min(end);
            let sampled = self.step("open", 0.0, k)?;
            k += 1;
            if sampled.is_some() {
                let touching = self.touching(p.touch_gap);
                self.progress.update(
                    k,
                    format!(
                        "walls at +/-{:.1} d, {touching} grains touching",
                        self.st.wall_x
                    ),
                );
                if touching == 0 {
                    free = true;
                    break;
                }
            }
        }
        self.remove_walls();
        self.st.removed_at = Some(self.st.wall_x);
        self.finish_stage("open", k, free, wall0);
        Ok(())
    }

    /// Grains whose surface is within `gap` of either wall face.
    fn touching(&self, gap: f64) -> usize {
        let w = self.st.wall_x;
        self.sim
            .scene
            .grains
            .iter()
            .filter(|g| {
                let x = self.sim.scene.world.bodies[g.body].translation().x as f64;
                x.abs() + g.radius as f64 > w - gap
            })
            .count()
    }

    fn remove_walls(&mut self) {
        if let Some(walls) = self.st.walls.take() {
            let w = &mut self.sim.scene.world;
            for h in walls {
                w.remove_body(h);
            }
        }
    }
}

/// Adds the two x walls (kinematic, faces at +/-gap/2) and y walls tall enough for the lattice.
fn add_walls(sim: &mut Simulation, gap: f64, top: f64) -> [RigidBodyHandle; 2] {
    let s = &sim.scenario;
    let (ly, half_lx) = (s.domain.ly, s.domain.lx / 2.0);
    let half_z = (top + 20.0) / 2.0;
    let hooks = if s.solver.hooks {
        ActiveHooks::MODIFY_SOLVER_CONTACTS
    } else {
        ActiveHooks::empty()
    };
    let w = &mut sim.scene.world;
    let mut bodies = [RigidBodyHandle::invalid(); 2];
    for (i, sign) in [-1.0f64, 1.0].into_iter().enumerate() {
        let rb = RigidBodyBuilder::kinematic_position_based()
            .translation(Vector::new(
                (sign * (gap / 2.0 + WALL_HALF)) as Real,
                0.0,
                0.0,
            ))
            .build();
        let h = w.bodies.insert(rb);
        let c =
            ColliderBuilder::cuboid(WALL_HALF as Real, (ly / 2.0 + 3.0) as Real, half_z as Real)
                .translation(Vector::new(0.0, (ly / 2.0) as Real, (half_z - 3.0) as Real))
                .user_data(ColliderKind::Wall as u128)
                .active_hooks(hooks);
        w.colliders.insert_with_parent(c.build(), h, &mut w.bodies);
        bodies[i] = h;
    }
    // The scene's y walls reach z = 1.5 lz; the pour starts higher. Frictionless like them.
    for y in [-WALL_HALF, ly + WALL_HALF] {
        let c = ColliderBuilder::cuboid(half_lx as Real, WALL_HALF as Real, half_z as Real)
            .translation(Vector::new(0.0, y as Real, half_z as Real))
            .user_data(ColliderKind::Wall as u128);
        w.colliders.insert(c.build());
    }
    bodies
}

/// The copy of `s` the protocol runs: its own frictionless y walls (the periodic y boundary is
/// not combined with preparation yet), stepped at the settling step (`settle.dt`, else
/// `solver.dt`).
fn walled(s: &Scenario) -> Scenario {
    let mut walled = s.clone();
    walled.domain.y_boundary = crate::scenario::YBoundary::Walls;
    walled.solver.dt = s.settle_dt();
    walled.settle.dt = None;
    walled
}

/// Runs the protocol on scenario `s`. Returns the heap (with its report) and the KE log.
pub fn prepare(s: &Scenario, opts: &PrepOptions) -> Result<(HeapFile, Vec<KeSample>), PrepError> {
    let n = heap_file::scenario_grain_count(s);
    let gap = s.preparation.gap(n, s.domain.ly);
    let (grains, lattice_top) = pour_lattice(s, n, gap);
    let walled = walled(s);
    let mut sim = Simulation::from_scene(&walled, Scene::with_grains(&walled, &grains));
    let walls = add_walls(&mut sim, gap, lattice_top);
    let st = PrepLoop {
        wall_x: gap / 2.0,
        walls: Some(walls),
        t: 0.0,
        log: Vec::new(),
        stages: Vec::new(),
        k: 0,
        below_since: None,
        removed_at: None,
        gap,
        lattice_top,
        wall_before: 0.0,
    };
    protocol(s, sim, st, opts)
}

/// Goes on with a preparation from its checkpoint (read and checked by `checkpoint::open`):
/// the stage and step it reached. The heap is the one the preparation never stopped gives.
pub fn resume(
    s: &Scenario,
    checkpoint: &crate::io::checkpoint_file::Checkpoint,
    opts: &PrepOptions,
) -> Result<(HeapFile, Vec<KeSample>), PrepError> {
    let state: PrepState = checkpoint
        .state()
        .map_err(|e| PrepError::Checkpoint(e.to_string()))?;
    let sim = Simulation::from_state(&walled(s), state.sim);
    protocol(s, sim, state.st, opts)
}

/// The stages from where `st` is, then the heap and its report.
fn protocol(
    s: &Scenario,
    sim: Simulation,
    st: PrepLoop,
    opts: &PrepOptions,
) -> Result<(HeapFile, Vec<KeSample>), PrepError> {
    let wall0 = Instant::now();
    let n = sim.n_grains();
    let every = ((SAMPLE_EVERY / sim.scenario.solver.dt).round() as u64).max(1);
    let mut prep = Prep {
        sim,
        original: s.clone(),
        opts,
        progress: Progress::new(0, opts.progress),
        st,
        every,
        last_checkpoint: Instant::now(),
        wall0,
        chunk_steps: 0,
    };
    let result = (|| {
        // The stages done before a checkpoint are skipped.
        for (i, name) in STAGES.iter().enumerate() {
            if i < prep.st.stages.len() {
                continue;
            }
            match *name {
                "shake" => prep.shake()?,
                "open" => prep.open()?,
                relaxation => prep.relax(relaxation)?,
            }
        }
        Ok(prep.st.removed_at.unwrap_or(f64::NAN))
    })();
    prep.progress.done();
    let removed_at = result?;
    let (gap, lattice_top) = (prep.st.gap, prep.st.lattice_top);

    let sim = &prep.sim;
    let frame = sim.frame();
    let grid = profile_grid(sim);
    let profile = grid.measure(&frame.positions, &frame.radii, 0.0);
    let (slope_left_deg, slope_right_deg) = slopes(&profile);
    let report = PrepReport {
        protocol: s.preparation.protocol_label(),
        n_grains: n,
        n_plate_spheres: sim.scene.bumps.len(),
        wall_gap: gap,
        lattice_top,
        walls_removed_at: removed_at,
        stages: prep.st.stages.clone(),
        width: profile.width,
        height: profile.height,
        top_width: top_width(&profile),
        packing_fraction: core_packing_fraction(
            &frame.positions,
            &frame.radii,
            &profile,
            sim.derived.plate_top,
            s.domain.ly,
        ),
        slope_left_deg,
        slope_right_deg,
        wall_s: prep.st.wall_before + wall0.elapsed().as_secs_f64(),
        peak_memory_mib: super::process_stats::peak_mem_mib(),
    };
    let heap = sim.heap_file(
        s,
        report.protocol.clone(),
        serde_json::to_value(&report).unwrap_or_default(),
    );
    Ok((heap, prep.st.log))
}

/// Width of the flat top: the bins within 1 d of the profile's maximum, in d.
pub fn top_width(p: &Profile) -> f64 {
    let max = p.z.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = p.span;
    (lo..=hi).filter(|&i| p.z[i] > max - 1.0).count() as f64 * p.cell
}

/// Slip-face angles (left, right), degrees: least-squares line through the profile bins between
/// 20 % and 80 % of H above the profile's minimum, on each side of the highest bin.
pub fn slopes(p: &Profile) -> (f64, f64) {
    let zmin = p.z.iter().cloned().fold(f64::INFINITY, f64::min);
    let (lo, hi) = p.span;
    if hi <= lo {
        return (f64::NAN, f64::NAN);
    }
    let peak = (lo..=hi).fold(lo, |b, i| if p.z[i] > p.z[b] { i } else { b });
    let fit = |range: Vec<usize>| {
        let pts: Vec<(f64, f64)> = range
            .into_iter()
            .filter(|&i| {
                let h = p.z[i] - zmin;
                h > 0.2 * p.height && h < 0.8 * p.height
            })
            .map(|i| (p.x0 + (i as f64 + 0.5) * p.cell, p.z[i]))
            .collect();
        if pts.len() < 2 {
            return f64::NAN;
        }
        let n = pts.len() as f64;
        let mx = pts.iter().map(|q| q.0).sum::<f64>() / n;
        let mz = pts.iter().map(|q| q.1).sum::<f64>() / n;
        let sxz: f64 = pts.iter().map(|q| (q.0 - mx) * (q.1 - mz)).sum();
        let sxx: f64 = pts.iter().map(|q| (q.0 - mx).powi(2)).sum();
        (sxz / sxx).abs().atan().to_degrees()
    };
    (fit((lo..=peak).collect()), fit((peak..=hi).collect()))
}

/// Packing fraction of the heap's core: the volume of grains whose centres lie in
/// |x - centre| < W/4, plate_top + 1 d < z < (lowest profile top over that x range) - 1 d,
/// 0 < y < ly, over the volume of that box. NaN when the heap is too small for a core.
pub fn core_packing_fraction(
    positions: &[[f32; 3]],
    radii: &[f32],
    p: &Profile,
    plate_top: f64,
    ly: f64,
) -> f64 {
    let half = p.width / 4.0;
    let (x_lo, x_hi) = (p.centre - half, p.centre + half);
    let top = (0..p.z.len())
        .filter(|&i| {
            let x = p.x0 + (i as f64 + 0.5) * p.cell;
            x > x_lo && x < x_hi
        })
        .map(|i| p.z[i])
        .fold(f64::INFINITY, f64::min);
    let (z_lo, z_hi) = (plate_top + 1.0, top - 1.0);
    if !(z_hi > z_lo && x_hi > x_lo) {
        return f64::NAN;
    }
    let vol: f64 = positions
        .iter()
        .zip(radii)
        .filter(|(q, _)| {
            let (x, z) = (q[0] as f64, q[2] as f64);
            x > x_lo && x < x_hi && z > z_lo && z < z_hi
        })
        .map(|(_, &r)| 4.0 / 3.0 * std::f64::consts::PI * (r as f64).powi(3))
        .sum();
    vol / ((x_hi - x_lo) * (z_hi - z_lo) * ly)
}
