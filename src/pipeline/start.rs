//! Where a run's grains come from at t = 0 (`start` in the scenario): generated and quickly
//! settled, a prepared heap (cached), a heap file, or a LAMMPS data file.

use super::prepare::protocol::prepare;
use super::prepare::{KeSample, PrepError, PrepOptions};
use super::simulation::Simulation;
use crate::dynamics::scene::Scene;
use crate::io::atomic_file::AtomicFile;
use crate::io::heap_file::{self, HeapError, HeapFile};
use crate::io::lammps_data::{self, LammpsError};
use crate::output::prep_log;
use crate::scenario::{Scenario, Start};
use rapier3d::prelude::*;
use std::path::{Path, PathBuf};

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The heap file is unreadable or does not match the run (exit code 2).
    #[error("{0}")]
    Heap(#[from] HeapError),
    /// The LAMMPS data file is unreadable, malformed or unsupported (exit code 2).
    #[error("{0}")]
    Lammps(#[from] LammpsError),
    /// The preparation failed or was interrupted.
    #[error("{0}")]
    Prep(#[from] PrepError),
    #[error("cannot write {path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

impl StartError {
    /// The CLI's exit code: 2 for bad input, 130 for an interruption, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            StartError::Heap(_) | StartError::Lammps(_) => 2,
            StartError::Prep(PrepError::Interrupted { .. }) => 130,
            StartError::Prep(PrepError::Stopped { interrupted, .. }) => {
                if *interrupted {
                    130
                } else {
                    crate::pipeline::checkpoint::EXIT_RESUME
                }
            }
            StartError::Prep(PrepError::Checkpoint(_)) => 2,
            _ => 1,
        }
    }
}

/// Runs the preparation of `s` and writes the heap to `path` (atomically), with its KE log
/// (`<stem>.ke.csv`, `.ke.svg`, `.ke.png`) beside it. Returns the heap and the files written.
pub fn prepare_to_file(
    s: &Scenario,
    path: &Path,
    opts: &PrepOptions,
) -> Result<(HeapFile, Vec<KeSample>, Vec<PathBuf>), StartError> {
    prepare_to_file_from(s, path, opts, None)
}

/// As `prepare_to_file`, going on from a preparation's checkpoint when one is given; a
/// finished preparation removes its checkpoint (`opts.checkpoints`).
pub fn prepare_to_file_from(
    s: &Scenario,
    path: &Path,
    opts: &PrepOptions,
    from: Option<&crate::io::checkpoint_file::Checkpoint>,
) -> Result<(HeapFile, Vec<KeSample>, Vec<PathBuf>), StartError> {
    let io = |error| StartError::Io {
        path: path.to_path_buf(),
        error,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let (heap, log) = match from {
        Some(c) => crate::pipeline::prepare::protocol::resume(s, c, opts)?,
        None => prepare(s, opts)?,
    };
    write_prepared(s, path, heap, log, opts)
}

/// The heap of `s` made from the prepared heap in file `from` (`prepare --reseat-from`): its
/// grains put onto the plate of `s` and relaxed there (`prepare::reseat`), written to `path`
/// as `prepare_to_file` writes a prepared heap. A heap that cannot be read, or whose box or
/// grain count differ from those of `s`, is bad input (exit code 2).
pub fn reseat_to_file(
    s: &Scenario,
    path: &Path,
    opts: &PrepOptions,
    from: &Path,
) -> Result<(HeapFile, Vec<KeSample>, Vec<PathBuf>), StartError> {
    use crate::pipeline::prepare::reseat::{check_reseatable, reseat};
    let name = from.display().to_string();
    let old = HeapFile::read(from)?;
    check_reseatable(&old, s, &name)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|error| StartError::Io {
            path: path.to_path_buf(),
            error,
        })?;
    }
    let (heap, log) = reseat(s, &old, &name, opts)?;
    write_prepared(s, path, heap, log, opts)
}

/// Writes a prepared heap to `path` (atomically) with its KE log beside it, and removes the
/// preparation's checkpoint.
fn write_prepared(
    s: &Scenario,
    path: &Path,
    heap: HeapFile,
    log: Vec<KeSample>,
    opts: &PrepOptions,
) -> Result<(HeapFile, Vec<KeSample>, Vec<PathBuf>), StartError> {
    let io = |error| StartError::Io {
        path: path.to_path_buf(),
        error,
    };
    let mut files = vec![AtomicFile::write_all(path, heap.to_json().as_bytes()).map_err(io)?];
    let title = format!(
        "{}: preparation of {} grains ({})",
        s.name,
        heap.grains.len(),
        if heap.protocol == "study" {
            "study protocol"
        } else if heap.protocol.starts_with("reseated") {
            "reseated from another plate's heap"
        } else {
            "modified protocol"
        }
    );
    files.extend(prep_log::write(path, &log, s.preparation.ke_threshold, &title).map_err(io)?);
    if let Some(c) = &opts.checkpoints {
        // The heap is written: its checkpoint has nothing left to go on with.
        let _ = std::fs::remove_file(&c.path);
    }
    Ok((heap, log, files))
}

/// A simulation whose grains are those of `heap` (positions, velocities, spins) on its plate.
pub fn from_heap(s: &Scenario, heap: &HeapFile) -> Simulation {
    let scene = Scene::with_plate(s, &heap.spheres(), heap.bump_spheres());
    let mut sim = Simulation::from_scene(s, scene);
    for (g, h) in sim.scene.grains.iter().zip(&heap.grains) {
        let rb = &mut sim.scene.world.bodies[g.body];
        rb.set_linvel(Vector::new(h[4], h[5], h[6]), true);
        rb.set_angvel(Vector::new(h[7], h[8], h[9]), true);
    }
    sim
}

/// What happened before t = 0, for the run's report.
#[derive(Debug, Clone, Default)]
pub struct StartInfo {
    /// The heap file the run started from, and whether it was prepared for this run.
    pub heap: Option<PathBuf>,
    pub prepared_now: bool,
}

/// The scenario's quickly settled heap (`settle` section), as a heap file (in memory).
pub fn settled_heap(base: &Scenario) -> Result<HeapFile, String> {
    let mut sim = Simulation::new(base);
    sim.settle(|_, _| {}).map_err(|e| e.to_string())?;
    Ok(sim.heap_file(
        base,
        "quick settling (settle section), in memory".into(),
        serde_json::Value::Null,
    ))
}

/// The simulation a run starts from. `out_dir` holds the heap cache (`<out>/heaps/`).
pub fn simulation(
    s: &Scenario,
    out_dir: &Path,
    opts: &PrepOptions,
) -> Result<(Simulation, StartInfo), StartError> {
    let (mut sim, info) = unperturbed(s, out_dir, opts)?;
    if s.velocity_noise > 0.0 {
        let kicks = velocity_kicks(sim.scene.grains.len(), s.velocity_noise, s.seed);
        for (g, k) in sim.scene.grains.iter().zip(kicks) {
            let rb = &mut sim.scene.world.bodies[g.body];
            let v = rb.linvel() + Vector::new(k[0] as Real, k[1] as Real, k[2] as Real);
            rb.set_linvel(v, true);
        }
    }
    Ok((sim, info))
}

/// The kicks of `velocity_noise` `v` (sqrt(g d)) for `n` grains in order, drawn from `seed`:
/// each component uniform in [-v, v]. The peer tier adds the same kicks to the same grains of
/// its LAMMPS data file, so both codes start from one perturbed state.
pub fn velocity_kicks(n: usize, v: f64, seed: u64) -> Vec<[f64; 3]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x6b1c_6b5e);
    (0..n)
        .map(|_| std::array::from_fn(|_| rng.random_range(-v..=v)))
        .collect()
}

fn unperturbed(
    s: &Scenario,
    out_dir: &Path,
    opts: &PrepOptions,
) -> Result<(Simulation, StartInfo), StartError> {
    match &s.start {
        Start::Generated => Ok((Simulation::new(s), StartInfo::default())),
        Start::Prepared => {
            let path = heap_file::cache_path(s, out_dir);
            let (heap, prepared_now) = if path.exists() {
                (HeapFile::read(&path)?, false)
            } else {
                let (heap, _, _) = prepare_to_file(s, &path, opts)?;
                (heap, true)
            };
            let p = path.display().to_string();
            heap.check_matches(s, &p)?;
            if heap.preparation_hash != heap_file::preparation_hash(s) {
                return Err(HeapError::Mismatch {
                    path: p,
                    what: "its preparation_hash is not this scenario's (the cache was edited)"
                        .into(),
                }
                .into());
            }
            let info = StartInfo {
                heap: Some(path),
                prepared_now,
            };
            Ok((from_heap(s, &heap), info))
        }
        Start::HeapFile(file) => {
            let path = PathBuf::from(file);
            let heap = HeapFile::read(&path)?;
            heap.check_matches(s, file)?;
            let info = StartInfo {
                heap: Some(path),
                prepared_now: false,
            };
            Ok((from_heap(s, &heap), info))
        }
        Start::LammpsData(file) => {
            let data = lammps_data::read(Path::new(file))?;
            let (s2, grains, bumps) = data.to_scene_parts(s, file)?;
            let scene = Scene::with_plate(&s2, &grains.0, bumps);
            let mut sim = Simulation::from_scene(&s2, scene);
            for (g, (v, w)) in sim.scene.grains.iter().zip(grains.1.iter().zip(&grains.2)) {
                let rb = &mut sim.scene.world.bodies[g.body];
                rb.set_linvel(Vector::new(v[0] as Real, v[1] as Real, v[2] as Real), true);
                rb.set_angvel(Vector::new(w[0] as Real, w[1] as Real, w[2] as Real), true);
            }
            Ok((sim, StartInfo::default()))
        }
    }
}
