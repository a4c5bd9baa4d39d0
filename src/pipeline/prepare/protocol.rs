//! The protocol's stages (pour, shake, relax, open, final) and their step loop with checkpoints,
//! from the start (`prepare`) or from a checkpoint (`resume`).

use super::measures::{bottom_layer_coverage, core_packing_fraction, slopes, top_width};
use super::report::{PrepError, PrepOptions, PrepReport, Reseated, StageReport, STAGES};
use super::walls::{add_walls, pour_lattice, walled, WALL_HALF};
use super::KeSample;
use crate::dynamics::scene::Scene;
use crate::geometry::plate_floor::PlateFloor;
use crate::io::heap_file::{self, HeapFile};
use crate::output::progress::Progress;
use crate::pipeline::simulation::profile_grid;
use crate::pipeline::simulation::Simulation;
use crate::scenario::Scenario;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// Time between checks, KE samples and progress updates, in sqrt(d/g).
const SAMPLE_EVERY: f64 = 0.1;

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
    /// When this process began (or went on with) the current stage.
    stage0: Instant,
    /// Steps taken by this process (for `--max-steps`).
    chunk_steps: u64,
}

/// Where the preparation is: what a checkpoint holds besides the simulation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct PrepLoop {
    /// Right wall face position (the left is at -wall_x), in d.
    pub(super) wall_x: f64,
    pub(super) walls: Option<[RigidBodyHandle; 2]>,
    /// Preparation time, in sqrt(d/g).
    pub(super) t: f64,
    pub(super) log: Vec<KeSample>,
    /// The stages done.
    pub(super) stages: Vec<StageReport>,
    /// The current stage's step and, for relaxations, since when the energy was below its
    /// threshold (t, sqrt(d/g)).
    pub(super) k: u64,
    pub(super) below_since: Option<f64>,
    /// Where the walls were removed, once they were (|x|, d).
    pub(super) removed_at: Option<f64>,
    /// Initial wall gap and the lattice's top, in d (for the report).
    pub(super) gap: f64,
    pub(super) lattice_top: f64,
    /// Wall seconds of the earlier chunks.
    pub(super) wall_before: f64,
    /// Wall seconds of the current stage in the earlier chunks (so that a stage's `wall_s` in
    /// the report is the whole stage's, not its last chunk's).
    pub(super) stage_wall_before: f64,
    /// Where the grains came from when this is a reseat (`reseat`): the first four stages are
    /// then the prepared heap's.
    #[serde(default)]
    pub(super) reseated: Option<Reseated>,
}

/// A preparation's checkpoint, written by reference.
#[derive(Serialize)]
pub(super) struct PrepStateRef<'a> {
    pub(super) sim: crate::pipeline::simulation::SimStateRef<'a>,
    pub(super) st: &'a PrepLoop,
}

/// A preparation's checkpoint read back.
#[derive(Deserialize)]
pub(super) struct PrepState {
    pub(super) sim: crate::pipeline::simulation::SimState,
    pub(super) st: PrepLoop,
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
        let output = self
            .opts
            .checkpoints
            .as_ref()
            .map_or_else(|| path.to_path_buf(), |c| c.output.clone());
        let mut st = self.st.clone();
        st.wall_before += self.wall0.elapsed().as_secs_f64();
        st.stage_wall_before += self.stage0.elapsed().as_secs_f64();
        write_checkpoint(path, &self.original, &output, &self.sim, &st, stage)
    }

    fn dt(&self) -> f64 {
        self.sim.scenario.solver.dt
    }

    /// Steps stage `stage` at its time step: the pour at the settling step (`walled`), the
    /// later stages at `preparation.after_pour_dt` where it is set. Sets rapier's step, the
    /// hook's and the sampling interval (every SAMPLE_EVERY), also when a checkpoint resumes.
    fn use_stage_step(&mut self, stage: &str) {
        let pour = crate::scenario::settling::dt(&self.original);
        let dt = match self.original.preparation.after_pour_dt {
            Some(dt) if stage != "pour" => dt,
            _ => pour,
        };
        self.sim.scenario.solver.dt = dt;
        self.sim.scene.world.integration_parameters.dt = dt as Real;
        self.sim.hooks.dt = dt;
        self.every = ((SAMPLE_EVERY / dt).round() as u64).max(1);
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
        self.sim.hooks.contacts_rebuilt = false;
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

    /// Marks where this process begins (or goes on with) a stage, for the stage's wall time.
    fn begin_stage(&mut self) {
        self.stage0 = Instant::now();
    }

    fn finish_stage(&mut self, name: &'static str, steps: u64, converged: bool) {
        self.st.stages.push(StageReport {
            name,
            time: steps as f64 * self.dt(),
            steps,
            ke_end: self.ke(),
            converged,
            wall_s: self.st.stage_wall_before + self.stage0.elapsed().as_secs_f64(),
        });
        self.st.stage_wall_before = 0.0;
        self.st.k = 0;
        self.st.below_since = None;
    }

    /// Relaxes until KE per grain < ke_threshold for steady_time, or relax_max_time.
    fn relax(&mut self, name: &'static str) -> Result<(), PrepError> {
        let p = self.sim.scenario.preparation.clone();
        self.begin_stage();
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
        self.finish_stage(name, k, converged);
        Ok(())
    }

    /// Shakes the whole box: x_box(t) = a (1 - cos w t), body force -a w^2 cos(w t).
    fn shake(&mut self) -> Result<(), PrepError> {
        let p = self.sim.scenario.preparation.clone();
        self.begin_stage();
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
        self.finish_stage("shake", n, true);
        Ok(())
    }

    /// Moves both walls apart at wall_speed; removes them once no grain is within touch_gap of
    /// either, or when they reach the box ends.
    fn open(&mut self) -> Result<(), PrepError> {
        let p = self.sim.scenario.preparation.clone();
        self.begin_stage();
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
                        "walls at +/-{:.1} d (at most +/-{end:.1} d; the stage ends when none \
                         touches), {touching} grains touching",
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
        self.finish_stage("open", k, free);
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

/// Writes the checkpoint of a preparation of `original` (the scenario as the user gave it) that
/// writes the heap `output`, at stage `stage` with the loop state `st`.
pub(super) fn write_checkpoint(
    path: &std::path::Path,
    original: &Scenario,
    output: &std::path::Path,
    sim: &Simulation,
    st: &PrepLoop,
    stage: &str,
) -> Result<crate::io::checkpoint_file::Written, PrepError> {
    let header = crate::io::checkpoint_file::Header {
        kind: "prepare".to_string(),
        scenario_name: original.name.clone(),
        scenario_ron: original.to_ron(),
        source_ron: String::new(),
        build_id: crate::pipeline::checkpoint::build_id(),
        grainspread_version: env!("CARGO_PKG_VERSION").to_string(),
        steps: st.k,
        t: st.t,
        periods_done: 0.0,
        stage: Some(stage.to_string()),
        out_dir: output.to_path_buf(),
        n_grains: sim.n_grains(),
        wall_s: st.wall_before,
        contacts_rebuilt: sim.hooks.contacts_rebuilt,
    };
    let state = PrepStateRef {
        sim: sim.state(),
        st,
    };
    crate::io::checkpoint_file::write(path, &header, &state)
        .map_err(|e| PrepError::Checkpoint(format!("cannot write {}: {e}", path.display())))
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
        stage_wall_before: 0.0,
        reseated: None,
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
    let mut sim = Simulation::from_state(&walled(s), state.sim);
    sim.hooks.contacts_rebuilt = checkpoint.header.contacts_rebuilt;
    protocol(s, sim, state.st, opts)
}

/// The stages from where `st` is, then the heap and its report.
pub(super) fn protocol(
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
        stage0: wall0,
        chunk_steps: 0,
    };
    let result = (|| {
        // The stages done before a checkpoint are skipped.
        for (i, name) in STAGES.iter().enumerate() {
            if i < prep.st.stages.len() {
                continue;
            }
            prep.use_stage_step(name);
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
    let reseated = prep.st.reseated.clone();
    let report = PrepReport {
        protocol: reseated
            .as_ref()
            .map_or_else(|| s.preparation.protocol_label(), Reseated::label),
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
        bottom_layer_coverage: bottom_layer_coverage(
            &frame.positions,
            &frame.radii,
            &profile,
            &PlateFloor::of(s, &sim.scene.bumps),
            s.domain.ly,
        ),
        slope_left_deg,
        slope_right_deg,
        wall_s: prep.st.wall_before + wall0.elapsed().as_secs_f64(),
        peak_memory_mib: crate::pipeline::process_stats::peak_mem_mib(),
        reseated,
    };
    let heap = sim.heap_file(
        s,
        report.protocol.clone(),
        serde_json::to_value(&report).unwrap_or_default(),
    );
    Ok((heap, prep.st.log))
}
