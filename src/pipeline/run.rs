//! A whole run: settle the heap, drive it, feed every observer, write the summary.

use super::simulation::{SimError, Simulation};
use crate::analysis::basal_friction::{AboveCut, BasalForceMeter};
use crate::analysis::profile::ProfileGrid;
use crate::output::analysis_output::AnalysisOutput;
use crate::output::atomic_file::AtomicFile;
use crate::output::lammps_dumps::LammpsDumps;
use crate::output::mcap_recorder::McapRecorder;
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
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub progress: bool,
    /// Set (by Ctrl-C) to end the run early; outputs are still finished.
    pub interrupt: Arc<AtomicBool>,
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

/// The profile grid of a simulation (see `ProfileGrid::for_plate`).
pub fn profile_grid(sim: &Simulation) -> ProfileGrid {
    ProfileGrid::for_plate(&sim.scenario, sim.derived.r_max, &sim.scene.bumps)
}

/// The standard observers: MCAP log and time series, in `out_dir`.
pub fn standard_outputs(s: &Scenario, out_dir: &Path) -> Vec<Box<dyn Output>> {
    let mut v: Vec<Box<dyn Output>> = vec![
        Box::new(AnalysisOutput::new(
            out_dir.join(format!("{}.analysis", s.name)),
        )),
        Box::new(McapRecorder::new(out_dir.join(format!("{}.mcap", s.name)))),
        Box::new(TimeseriesCsv::new(
            out_dir.join(format!("{}.timeseries.csv", s.name)),
        )),
    ];
    if s.output.lammps_dump {
        v.push(Box::new(LammpsDumps::new(
            out_dir.join(format!("{}.dumps", s.name)),
        )));
    }
    v
}

/// Every file `run` writes in `out_dir`.
pub fn output_paths(s: &Scenario, out_dir: &Path) -> Vec<PathBuf> {
    ["mcap", "timeseries.csv", "summary.json"]
        .iter()
        .map(|ext| out_dir.join(format!("{}.{ext}", s.name)))
        .collect()
}

/// Runs a scenario with the standard outputs and writes `<name>.summary.json`.
pub fn run(s: &Scenario, source_ron: &str, opts: &RunOptions) -> Result<RunSummary, RunError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let prep = super::prepare::PrepOptions {
        progress: opts.progress,
        interrupt: opts.interrupt.clone(),
    };
    let (mut sim, _) =
        super::start::simulation(s, &opts.out_dir, &prep).map_err(RunError::Start)?;
    let outputs = standard_outputs(&sim.scenario, &opts.out_dir);
    run_with(&mut sim, source_ron, outputs, opts)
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
    let settle_dt = s.settle_dt();
    let max_steps = (s.settle.max_time / settle_dt).ceil() as u64;
    progress.stage("settle", max_steps);
    let dt = s.solver.dt;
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
    summary.settle_wall_s = wall0.elapsed().as_secs_f64();
    let fail = |error: SimError, mut summary: RunSummary, files: Vec<String>| {
        summary.error = Some(error.to_string());
        summary.files = files;
        let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
        if let Ok(p) = AtomicFile::write_all(&summary_path, json.as_bytes()) {
            summary.files.push(p.display().to_string());
        }
        RunError::Sim {
            error,
            summary: Box::new(summary),
        }
    };
    match settled {
        Ok(r) => summary.settle = r,
        Err(e) => {
            progress.done();
            return Err(fail(e, summary, vec![]));
        }
    }
    sim.start_drive();

    let resolved = s.to_ron();
    let info = RunInfo {
        scenario: &s,
        derived: &der,
        resolved_ron: &resolved,
        source_ron,
        bumps: &sim.scene.bumps,
        n_grains: sim.n_grains(),
    };
    for o in outputs.iter_mut() {
        o.setup(&info).map_err(io_err(&opts.out_dir))?;
    }
    let grid = profile_grid(sim);
    let sample_dt = der.period / 8.0;
    let frame_every = s.output.frame_every_eighths as u64;
    let mut sample_index = 0u64;
    let mut failure = None;
    // The plate's force on all grains, and on the grains above the friction cut plane (that set
    // renewed every sample; analysis::basal_friction).
    let bump_top = match s.plate {
        crate::scenario::Plate::Bumpy { lambda } => 0.5 * lambda,
        crate::scenario::Plate::Smooth => 0.0,
    };
    let z_cut = bump_top + s.analysis.friction_cut;
    let mut above_set = sim.grains_above(z_cut);
    let ((p0, mass), (q0, mut above_mass)) = sim.lab_momenta(&above_set);
    let (mut basal, mut above) = (BasalForceMeter::new(), BasalForceMeter::new());
    basal.reset(p0);
    above.reset(q0);
    let run0 = Instant::now();
    let mut first_period_peaks = Default::default();
    let mut in_first_period = true;
    progress.stage("drive", der.n_steps);
    loop {
        let due = sim.t >= sample_index as f64 * sample_dt - dt / 2.0;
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
            if sample_index == 0 {
                summary.start = shape;
            }
            summary.end = shape;
            let is_frame = sample_index % frame_every == 0;
            let sample = Sample {
                index: sample_index,
                frame: &frame,
                profile: &profile,
                ke_per_grain: frame.kinetic_energy_per_grain(),
                is_frame,
                frame_index: summary.frames,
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
            above_set = sim.grains_above(z_cut);
            let (_, (q, m)) = sim.lab_momenta(&above_set);
            above.reset(q);
            above_mass = m;
            summary.samples += 1;
            summary.frames += is_frame as u64;
            sample_index += 1;
        }
        if sim.steps >= der.n_steps {
            break;
        }
        if opts.interrupt.load(Ordering::Relaxed) {
            summary.interrupted = true;
            break;
        }
        if let Err(e) = sim.step() {
            failure = Some(e);
            break;
        }
        if in_first_period && sim.t >= der.period - dt / 2.0 {
            // The deepest overlaps of the first period kept apart (the start-up transient).
            in_first_period = false;
            first_period_peaks = std::mem::take(&mut sim.watchdog.peaks);
        }
        let tb = Instant::now();
        let ((p, _), (q, _)) = sim.lab_momenta(&above_set);
        basal.step(p, mass, dt);
        above.step(q, above_mass, dt);
        sim.times.basal += tb.elapsed().as_secs_f64();
        if sim.steps % 20 == 0 || sim.steps == der.n_steps {
            let el = run0.elapsed().as_secs_f64().max(1e-9);
            progress.update(
                sim.steps,
                format!(
                    "t/T {:.2}/{:.0} | {} grains | {:.0} steps/s",
                    sim.t / der.period,
                    s.duration_periods,
                    sim.n_grains(),
                    sim.steps as f64 / el
                ),
            );
        }
    }
    progress.done();
    summary.run_wall_s = run0.elapsed().as_secs_f64();
    summary.steps = sim.steps;
    summary.periods_done = sim.t / der.period;
    summary.max_overlap = sim.watchdog.peaks.max(first_period_peaks);
    summary.max_overlap_after_first_period = if !in_first_period {
        sim.watchdog.peaks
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
    summary.wall_s = wall0.elapsed().as_secs_f64();
    if let Some(e) = failure {
        return Err(fail(e, summary, files));
    }
    summary.files = files;
    summary.files.push(summary_path.display().to_string());
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    AtomicFile::write_all(&summary_path, json.as_bytes()).map_err(io_err(&summary_path))?;
    Ok(summary)
}
