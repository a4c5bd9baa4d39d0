//! A whole run: settle the heap, drive it, feed every observer, write the summary.

use super::checkpoint::{Checkpointing, LoopState, RunState, RunStateRef};
use super::simulation::{SimError, Simulation};
use crate::analysis::basal_friction::AboveCut;
use crate::io::atomic_file::AtomicFile;
use crate::io::checkpoint_file::{self, Header};
use crate::output::analysis_output::AnalysisOutput;
use crate::output::lammps_dumps::LammpsDumps;
use crate::output::mcap_recorder::McapRecorder;
use crate::output::preflight::{self, Refused};
use crate::output::progress::Progress;
use crate::output::summary::{RunSummary, Shape};
use crate::output::timeseries_csv::TimeseriesCsv;
use crate::output::{Output, OutputKind, RunInfo, Sample};
use crate::scenario::Scenario;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How to run.
#[derive(Default)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub progress: bool,
    /// Set (by Ctrl-C) to end the run early; outputs are still finished (and, with
    /// `checkpoints`, a checkpoint written).
    pub interrupt: Arc<AtomicBool>,
    /// When to write checkpoints and stop to be resumed (None: never; benches and tests).
    pub checkpoints: Option<Checkpointing>,
}

impl RunOptions {
    /// Outputs in `out_dir`; no progress display, no interrupt, no checkpoints (tests, tiers).
    pub fn in_dir(out_dir: impl AsRef<Path>) -> Self {
        RunOptions {
            out_dir: out_dir.as_ref().to_path_buf(),
            ..Default::default()
        }
    }
}

/// Why a run failed.
#[derive(Debug)]
pub enum RunError {
    /// An output could not be written.
    Io { path: PathBuf, error: io::Error },
    /// The physics failed; the outputs up to that point and the summary were written.
    Sim {
        error: SimError,
        summary: Box<RunSummary>,
    },
    /// The run could not start: bad heap or LAMMPS file, or the preparation failed.
    Start(super::start::StartError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Io { path, error } => write!(f, "cannot write {}: {error}", path.display()),
            RunError::Sim { error, .. } => write!(f, "{error}"),
            RunError::Start(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RunError {}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> RunError + '_ {
    move |error| RunError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Kept here for the benches that name it so.
pub use super::simulation::profile_grid;

/// What one of a run's outputs is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFileKind {
    /// `<name>.analysis/` (a folder): the study's measurements.
    Analysis,
    /// `<name>.mcap`: the log.
    Mcap,
    /// `<name>.timeseries.csv`.
    Timeseries,
    /// `<name>.dumps/` (a folder), with `output.lammps_dump`.
    Dumps,
    /// `<name>.summary.json`, written by the run itself when it ends.
    Summary,
}

/// One output of a run, where it goes.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFile {
    pub kind: RunFileKind,
    pub path: PathBuf,
}

impl RunFile {
    /// Whether the output is a folder of files.
    pub fn is_folder(&self) -> bool {
        matches!(self.kind, RunFileKind::Analysis | RunFileKind::Dumps)
    }
}

/// Every output `run` writes in `out_dir`: the one list from which the observers are made
/// (`standard_outputs`) and against which `--force` is checked (`begin`, `relay unpack`).
pub fn run_files(s: &Scenario, out_dir: &Path) -> Vec<RunFile> {
    use RunFileKind::*;
    let mut kinds = vec![Analysis, Mcap, Timeseries, Summary];
    if s.output.lammps_dump {
        kinds.push(Dumps);
    }
    kinds
        .into_iter()
        .map(|kind| {
            let ext = match kind {
                Analysis => "analysis",
                Mcap => "mcap",
                Timeseries => "timeseries.csv",
                Dumps => "dumps",
                Summary => "summary.json",
            };
            RunFile {
                kind,
                path: out_dir.join(format!("{}.{ext}", s.name)),
            }
        })
        .collect()
}

/// The standard observers of a run with outputs in `out_dir`, one per output of `run_files`
/// but the summary, in that order.
pub fn standard_outputs(s: &Scenario, out_dir: &Path) -> Vec<Box<dyn Output>> {
    run_files(s, out_dir)
        .into_iter()
        .filter_map(|f| -> Option<Box<dyn Output>> {
            match f.kind {
                RunFileKind::Analysis => Some(Box::new(AnalysisOutput::new(f.path))),
                RunFileKind::Mcap => Some(Box::new(McapRecorder::new(f.path))),
                RunFileKind::Timeseries => Some(Box::new(TimeseriesCsv::new(f.path))),
                RunFileKind::Dumps => Some(Box::new(LammpsDumps::new(f.path))),
                RunFileKind::Summary => None,
            }
        })
        .collect()
}

/// How a run with its checkpoint at `ck` and its outputs in `out_dir` begins: from the
/// checkpoint (opened and checked against `s`) when `resume`, else afresh once its outputs may be
/// written (existing ones are replaced only when `replace`). The error says why it cannot begin.
pub fn begin(
    s: &Scenario,
    out_dir: &Path,
    ck: &Path,
    resume: bool,
    allow_other_build: bool,
    replace: bool,
) -> Result<Option<checkpoint_file::Checkpoint>, String> {
    if resume {
        let (c, _) = super::checkpoint::open(ck, "run", Some(s), allow_other_build)
            .map_err(|e| e.to_string())?;
        return Ok(Some(c));
    }
    check_outputs(s, out_dir, replace).map_err(|e| e.to_string())?;
    Ok(None)
}

/// Checks that a run may write its outputs in `out_dir` (`run_files`): none exists unless
/// `replace`, and the folder is writable.
pub fn check_outputs(s: &Scenario, out_dir: &Path, replace: bool) -> Result<(), Refused> {
    let (folders, files): (Vec<RunFile>, Vec<RunFile>) = run_files(s, out_dir)
        .into_iter()
        .partition(RunFile::is_folder);
    let paths = |v: Vec<RunFile>| v.into_iter().map(|f| f.path).collect::<Vec<_>>();
    preflight::check_outputs(&paths(files), replace)?;
    preflight::check_folders(&paths(folders), replace)
}

/// Runs a scenario with the standard outputs and writes `<name>.summary.json`.
pub fn run(s: &Scenario, source_ron: &str, opts: &RunOptions) -> Result<RunSummary, RunError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let prep = super::prepare::PrepOptions {
        progress: opts.progress,
        interrupt: opts.interrupt.clone(),
        checkpoints: None,
    };
    let (mut sim, _) =
        super::start::simulation(s, &opts.out_dir, &prep).map_err(RunError::Start)?;
    let outputs = standard_outputs(&sim.scenario, &opts.out_dir);
    run_with(&mut sim, source_ron, outputs, opts)
}

/// Goes on with a run from its checkpoint (read and checked by `checkpoint::open`), with the
/// standard outputs in `opts.out_dir`: the same outputs as the run never stopped.
pub fn resume(
    s: &Scenario,
    checkpoint: &checkpoint_file::Checkpoint,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let state: RunState = checkpoint.state().map_err(|e| RunError::Io {
        path: checkpoint.path.clone(),
        error: io::Error::new(io::ErrorKind::InvalidData, e.to_string()),
    })?;
    let mut sim = Simulation::from_state(s, state.sim);
    // A relay's unpack: the contacts are found again on the next step.
    sim.hooks.contacts_rebuilt = checkpoint.header.contacts_rebuilt;
    let mut outputs = standard_outputs(s, &opts.out_dir);
    if outputs.len() != state.outputs.len() {
        return Err(RunError::Io {
            path: checkpoint.path.clone(),
            error: io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "the checkpoint has {} outputs, the scenario {}",
                    state.outputs.len(),
                    outputs.len()
                ),
            ),
        });
    }
    let resolved = s.to_ron();
    let info = run_info(&sim, &resolved, &checkpoint.header.source_ron);
    for (o, st) in outputs.iter_mut().zip(&state.outputs) {
        o.resume(&info, st).map_err(io_err(&opts.out_dir))?;
    }
    drive(
        &mut sim,
        &checkpoint.header.source_ron,
        outputs,
        opts,
        state.looped,
        Instant::now(),
    )
}

fn run_info<'a>(sim: &'a Simulation, resolved: &'a str, source_ron: &'a str) -> RunInfo<'a> {
    RunInfo {
        scenario: &sim.scenario,
        derived: &sim.derived,
        resolved_ron: resolved,
        source_ron,
        bumps: &sim.scene.bumps,
        n_grains: sim.n_grains(),
    }
}

/// Writes the summary of a run the physics stopped, and returns the error.
fn failed(
    summary_path: &Path,
    error: SimError,
    mut summary: RunSummary,
    files: Vec<String>,
) -> RunError {
    summary.error = Some(error.to_string());
    summary.files = files;
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    if let Ok(p) = AtomicFile::write_all(summary_path, json.as_bytes()) {
        summary.files.push(p.display().to_string());
    }
    RunError::Sim {
        error,
        summary: Box::new(summary),
    }
}

/// Runs a prepared simulation with the given observers.
pub fn run_with(
    sim: &mut Simulation,
    source_ron: &str,
    mut outputs: Vec<Box<dyn Output>>,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let wall0 = Instant::now();
    let s = sim.scenario.clone();
    let der = sim.derived.clone();
    let progress = Progress::new(0, opts.progress);
    let mut summary = RunSummary {
        name: s.name.clone(),
        n_grains: sim.n_grains(),
        n_plate_spheres: sim.scene.bumps.len(),
        steps_planned: der.n_steps,
        ..Default::default()
    };
    let summary_path = opts.out_dir.join(format!("{}.summary.json", s.name));

    // Settling (t < 0): gravity only.
    let settle_dt = crate::scenario::settling::dt(&s);
    let max_steps = (s.settle.max_time / settle_dt).ceil() as u64;
    progress.stage("settle", max_steps);
    // A heap from a file or the preparation is already at rest: t = 0 is now.
    let settled = if s.start == crate::scenario::Start::Generated {
        sim.settle(|t, ke| {
            progress.update(
                (t / settle_dt) as u64,
                format!("t = {t:.1}, KE/grain {ke:.2e}"),
            )
        })
        .map(Some)
    } else {
        Ok(None)
    };
    progress.done();
    summary.settle_wall_s = wall0.elapsed().as_secs_f64();
    match settled {
        Ok(r) => summary.settle = r,
        Err(e) => return Err(failed(&summary_path, e, summary, vec![])),
    }
    sim.start_drive();

    let resolved = s.to_ron();
    let info = run_info(sim, &resolved, source_ron);
    for o in outputs.iter_mut() {
        o.setup(&info).map_err(io_err(&opts.out_dir))?;
    }
    // The plate's force on all grains, and on the grains above the friction cut plane (that set
    // renewed every sample; analysis::basal_friction).
    let bump_top = match s.plate {
        crate::scenario::Plate::Bumpy { lambda } => 0.5 * lambda,
        crate::scenario::Plate::Smooth => 0.0,
    };
    let above_set = sim.grains_above(bump_top + s.analysis.friction_cut);
    let ((p0, mass), (q0, above_mass)) = sim.lab_momenta(&above_set);
    let mut looped = LoopState {
        summary,
        in_first_period: true,
        above_set,
        mass,
        above_mass,
        ..Default::default()
    };
    looped.basal.reset(p0);
    looped.above.reset(q0);
    drive(sim, source_ron, outputs, opts, looped, wall0)
}

/// The driven run from where `st` is (t = 0 after `run_with`'s start, or a checkpoint's t):
/// samples every T/8 to the observers, checkpoints and stops as `opts.checkpoints` says, then
/// finishes the observers and writes the summary.
fn drive(
    sim: &mut Simulation,
    source_ron: &str,
    mut outputs: Vec<Box<dyn Output>>,
    opts: &RunOptions,
    mut st: LoopState,
    wall0: Instant,
) -> Result<RunSummary, RunError> {
    let s = sim.scenario.clone();
    let der = sim.derived.clone();
    let dt = s.solver.dt;
    let summary_path = opts.out_dir.join(format!("{}.summary.json", s.name));
    let progress = Progress::new(0, opts.progress);
    let grid = profile_grid(sim);
    let sample_dt = der.period / 8.0;
    let frame_every = s.output.frame_every_eighths as u64;
    let bump_top = match s.plate {
        crate::scenario::Plate::Bumpy { lambda } => 0.5 * lambda,
        crate::scenario::Plate::Smooth => 0.0,
    };
    let z_cut = bump_top + s.analysis.friction_cut;
    // Checkpoints by simulated time (`output.checkpoint_every_periods`): at the next multiple.
    let every_t = s.output.checkpoint_every_periods.map(|p| p * der.period);
    let mut next_t = every_t.map(|e| ((sim.t / e).floor() + 1.0) * e);
    let mut last_checkpoint = Instant::now();
    let mut failure = None;
    let run0 = Instant::now();
    let steps0 = sim.steps;
    progress.stage("drive", der.n_steps);
    progress.update(sim.steps, String::new());
    loop {
        let due = sim.t >= st.sample_index as f64 * sample_dt - dt / 2.0;
        if due {
            let ts = Instant::now();
            let frame = sim.frame();
            let profile = grid.measure(&frame.positions, &frame.radii, frame.plate_x);
            sim.times.sampling += ts.elapsed().as_secs_f64();
            let shape = Shape {
                t_over_period: frame.t / der.period,
                height: profile.height,
                width: profile.width,
            };
            if st.sample_index == 0 {
                st.summary.start = shape;
            }
            st.summary.end = shape;
            let is_frame = st.sample_index % frame_every == 0;
            let (basal, above) = (&mut st.basal, &mut st.above);
            let sample = Sample {
                index: st.sample_index,
                frame: &frame,
                profile: &profile,
                ke_per_grain: frame.kinetic_energy_per_grain(),
                is_frame,
                frame_index: st.summary.frames,
                grains_logged: is_frame
                    && st.summary.frames % s.output.grains_every_frames.max(1) as u64 == 0,
                basal: basal.take().map(|mut b| {
                    b.above = above.take().map(AboveCut::from);
                    b
                }),
            };
            for o in outputs.iter_mut() {
                let to = Instant::now();
                o.write(&sample).map_err(io_err(&opts.out_dir))?;
                let spent = to.elapsed().as_secs_f64();
                match o.kind() {
                    OutputKind::Analysis => sim.times.analysis += spent,
                    OutputKind::Log => sim.times.logging += spent,
                }
            }
            st.above_set = sim.grains_above(z_cut);
            let (_, (q, m)) = sim.lab_momenta(&st.above_set);
            st.above.reset(q);
            st.above_mass = m;
            st.summary.samples += 1;
            st.summary.frames += is_frame as u64;
            st.sample_index += 1;
        }
        if sim.steps >= der.n_steps {
            break;
        }
        // Between two steps: the one place a run checkpoints and stops.
        let interrupted = opts.interrupt.load(Ordering::Relaxed);
        if let Some(c) = &opts.checkpoints {
            let stop = c.stop_reason(sim.steps - steps0);
            let by_wall = c.every_wall.is_some_and(|e| last_checkpoint.elapsed() >= e);
            let by_time = next_t.is_some_and(|n| sim.t >= n - dt / 2.0);
            if interrupted || stop.is_some() || by_wall || by_time {
                // The wall times so far, over all chunks, go with the state.
                let mut saved = st.clone();
                saved.run_wall_before += run0.elapsed().as_secs_f64();
                saved.wall_before += wall0.elapsed().as_secs_f64();
                let w = write_checkpoint(sim, source_ron, &mut outputs, &saved, &c.path, opts)?;
                progress.note(format!(
                    "checkpoint at t/T {:.3} (step {}): {} ({:.1} MB, {:.1} MB uncompressed, {:.0} B per grain, {:.2} s)",
                    sim.t / der.period,
                    sim.steps,
                    c.path.display(),
                    w.bytes as f64 / 1e6,
                    w.raw_bytes as f64 / 1e6,
                    w.bytes as f64 / sim.n_grains().max(1) as f64,
                    w.seconds
                ));
                last_checkpoint = Instant::now();
                if by_time {
                    next_t = next_t.zip(every_t).map(|(n, e)| n + e);
                }
            }
            if let Some(reason) = stop {
                st.summary.stopped = Some(reason);
                break;
            }
        }
        if interrupted {
            st.summary.interrupted = true;
            break;
        }
        if let Err(e) = sim.step() {
            failure = Some(e);
            break;
        }
        if st.in_first_period && sim.t >= der.period - dt / 2.0 {
            // The deepest overlaps of the first period kept apart (the start-up transient).
            st.in_first_period = false;
            st.first_period_peaks = std::mem::take(&mut sim.watchdog.state.peaks);
        }
        let tb = Instant::now();
        let ((p, _), (q, _)) = sim.lab_momenta(&st.above_set);
        st.basal.step(p, st.mass, dt);
        st.above.step(q, st.above_mass, dt);
        sim.times.basal += tb.elapsed().as_secs_f64();
        if sim.steps % 20 == 0 || sim.steps == der.n_steps {
            let el = run0.elapsed().as_secs_f64().max(1e-9);
            progress.update(
                sim.steps,
                format!(
                    "t/T {:.2}/{} | {} grains | {:.0} steps/s",
                    sim.t / der.period,
                    s.duration_periods,
                    sim.n_grains(),
                    (sim.steps - steps0) as f64 / el
                ),
            );
        }
    }
    progress.done();
    let mut summary = st.summary;
    summary.run_wall_s = st.run_wall_before + run0.elapsed().as_secs_f64();
    summary.steps = sim.steps;
    summary.periods_done = sim.t / der.period;
    summary.max_overlap = sim.watchdog.state.peaks.max(st.first_period_peaks);
    summary.max_overlap_after_first_period = if !st.in_first_period {
        sim.watchdog.state.peaks
    } else {
        Default::default()
    };
    summary.steps_per_s = sim.steps as f64 / summary.run_wall_s.max(1e-9);
    summary.us_per_grain_step =
        1e6 * summary.run_wall_s / (sim.steps.max(1) as f64 * sim.n_grains().max(1) as f64);
    let mut files = Vec::new();
    for o in outputs.iter_mut() {
        files.extend(o.finish().map_err(io_err(&opts.out_dir))?);
    }
    if let Some(mcap) = files
        .iter()
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
    {
        let bytes = std::fs::metadata(mcap).map(|m| m.len()).unwrap_or(0);
        summary.mcap_bytes_per_frame = bytes as f64 / summary.frames.max(1) as f64;
    }
    let files: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    summary.wall_s = st.wall_before + wall0.elapsed().as_secs_f64();
    if let Some(e) = failure {
        return Err(failed(&summary_path, e, summary, files));
    }
    summary.files = files;
    summary.files.push(summary_path.display().to_string());
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    AtomicFile::write_all(&summary_path, json.as_bytes()).map_err(io_err(&summary_path))?;
    let finished = summary.stopped.is_none() && !summary.interrupted;
    if let (Some(c), true) = (&opts.checkpoints, finished) {
        // The run is complete: its checkpoint has nothing left to go on with.
        let _ = std::fs::remove_file(&c.path);
    }
    Ok(summary)
}

/// Writes the run's checkpoint now (see `pipeline::checkpoint`).
fn write_checkpoint(
    sim: &Simulation,
    source_ron: &str,
    outputs: &mut [Box<dyn Output>],
    st: &LoopState,
    path: &Path,
    opts: &RunOptions,
) -> Result<checkpoint_file::Written, RunError> {
    let mut states = Vec::with_capacity(outputs.len());
    for o in outputs.iter_mut() {
        states.push(o.checkpoint().map_err(io_err(&opts.out_dir))?);
    }
    write_checkpoint_of(sim, source_ron, states, st, path, &opts.out_dir).map_err(io_err(path))
}

/// Writes the checkpoint of a run of `sim` with outputs in `out_dir`, the observers' shares
/// `outputs` (in `standard_outputs` order) and the loop state `st`, to `path` (also a run
/// relay's unpack, `pipeline::run_relay`).
pub fn write_checkpoint_of(
    sim: &Simulation,
    source_ron: &str,
    outputs: Vec<Vec<u8>>,
    st: &LoopState,
    path: &Path,
    out_dir: &Path,
) -> io::Result<checkpoint_file::Written> {
    let header = Header {
        contacts_rebuilt: sim.hooks.contacts_rebuilt,
        kind: "run".to_string(),
        scenario_name: sim.scenario.name.clone(),
        scenario_ron: sim.scenario.to_ron(),
        source_ron: source_ron.to_string(),
        build_id: super::checkpoint::build_id(),
        grainspread_version: env!("CARGO_PKG_VERSION").to_string(),
        steps: sim.steps,
        t: sim.t,
        periods_done: sim.t / sim.derived.period,
        stage: None,
        out_dir: out_dir.to_path_buf(),
        n_grains: sim.n_grains(),
        wall_s: st.wall_before,
    };
    let state = RunStateRef {
        sim: sim.state(),
        looped: st,
        outputs,
    };
    checkpoint_file::write(path, &header, &state)
}
