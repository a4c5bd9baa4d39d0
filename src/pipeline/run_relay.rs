//! Run relays: a driven run's checkpoint small enough to travel with the repository to another
//! machine (the run's twin of `pipeline::prepare::relay`).
//!
//! A run's checkpoint holds rapier's whole world (about 70 MB at 47,000 grains) and stays with
//! the run's folder; a 120-period run of 2-3 h that a session cannot finish would be lost with a
//! machine that the next session does not get back. A run relay keeps what the run needs to go
//! on: each grain's pose, velocity v and spin w (in d, sqrt(g d), sqrt(g/d)), the plate's bumps
//! (plate frame, d), the drive time t and step, the watchdog's state, the step loop's state
//! (summary so far, plate force meters, the grains above the friction cut) and every observer's
//! share made self-contained (`Output::carry`): the live analysis whole, the time series with
//! its bytes so far, the MCAP log's messages since its last flush. zstd 19.
//!
//! `unpack` rebuilds the scene (plate, grains at their relayed places and radii, the plate at
//! x(t)), writes the carried files into the new folder (the time series) and a run checkpoint
//! of this build there, which `run` (or `resume`) goes on from.
//!
//! What does not travel: the contacts (found again on the first step, without their impulses;
//! the hook takes a slowly closing one as lasting: `ContactHooks::contacts_rebuilt`), so the
//! carried run is not the one never stopped bit for bit, as a resumed checkpoint is; and the
//! MCAP log written so far, which stays with the first folder: the log in the new folder begins
//! where the relay was packed (its metadata `relay` says so; the summary's `relays` lists the
//! times). The live analysis and the time series cover the whole run.
//!
//! File: the checkpoint layout (`io::checkpoint_file`) with `kind: "run-relay"` in its header.

use super::checkpoint::{LoopState, RunState};
use super::grain_motion::{self, SimMotion};
use super::run::{standard_outputs, write_checkpoint_of};
use super::simulation::Simulation;
use crate::dynamics::scene::Scene;
use crate::geometry::Sphere;
use crate::io::checkpoint_file::{self, Checkpoint, Header, Written};
use crate::scenario::{DriveMethod, Scenario};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The header's `kind` of a run relay.
pub const KIND: &str = "run-relay";

/// What a run relay holds besides its header.
#[derive(Serialize, Deserialize)]
struct RunRelayState {
    /// The grains' radii and motion, t, steps, phase, watchdog.
    sim: SimMotion,
    /// The plate's bumps, plate frame, in d.
    bumps: Vec<Sphere>,
    looped: LoopState,
    /// Each standard observer's carried share (`Output::carry`), in `standard_outputs` order.
    outputs: Vec<Vec<u8>>,
}

/// Why a run relay cannot be packed or unpacked (the message names the file): bad input.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct RelayError(pub String);

/// The folder a file is in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Whether there is a share for each of the scenario's observers.
fn same_count(
    outputs: &[Box<dyn crate::output::Output>],
    shares: &[Vec<u8>],
) -> Result<(), String> {
    if outputs.len() == shares.len() {
        return Ok(());
    }
    Err(format!(
        "it holds the shares of {} outputs, its scenario has {}",
        shares.len(),
        outputs.len()
    ))
}

/// Writes the relay of the run checkpoint `checkpoint` (of scenario `s`; its outputs in the
/// checkpoint's folder) to `out` (temporary file, then rename).
pub fn pack(s: &Scenario, checkpoint: &Checkpoint, out: &Path) -> Result<Written, RelayError> {
    let bad = |what: String| RelayError(format!("{}: {what}", checkpoint.path.display()));
    let state: RunState = checkpoint.state().map_err(|e| bad(e.to_string()))?;
    let sim = Simulation::from_state(s, state.sim);
    let outputs = standard_outputs(s, folder_of(&checkpoint.path));
    same_count(&outputs, &state.outputs).map_err(bad)?;
    let carried = outputs
        .iter()
        .zip(&state.outputs)
        .map(|(o, share)| o.carry(share))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| bad(e.to_string()))?;
    let relay = RunRelayState {
        sim: SimMotion::of(&sim),
        bumps: sim.scene.bumps.clone(),
        looped: state.looped,
        outputs: carried,
    };
    let header = Header {
        kind: KIND.to_string(),
        build_id: super::checkpoint::build_id(),
        contacts_rebuilt: false,
        ..checkpoint.header.clone()
    };
    checkpoint_file::write_with_level(out, &header, &relay, 19)
        .map_err(|e| RelayError(format!("cannot write {}: {e}", out.display())))
}

/// Rebuilds the run of the relay `relay` (read with `checkpoint_file::read`; `s` is its
/// scenario) in the folder of `out`: writes the carried files there and the run's checkpoint
/// of this build at `out`. The caller has checked that nothing there is replaced unasked.
pub fn unpack(s: &Scenario, relay: &Checkpoint, out: &Path) -> Result<Written, RelayError> {
    let bad = |what: String| RelayError(format!("{}: {what}", relay.path.display()));
    if relay.header.kind != KIND {
        return Err(bad(format!(
            "it is a checkpoint of `{}`, not a run relay (`{KIND}`)",
            relay.header.kind
        )));
    }
    let mut r: RunRelayState = relay.state().map_err(|e| bad(e.to_string()))?;
    let m = &r.sim;
    if m.radii.len() != m.grains.len() {
        return Err(bad(format!(
            "it holds {} grains and {} radii",
            m.grains.len(),
            m.radii.len()
        )));
    }
    let spheres: Vec<Sphere> = m
        .grains
        .iter()
        .zip(&m.radii)
        .map(|((pose, _, _), &radius)| {
            let c = pose.translation;
            Sphere {
                centre: [c.x as f64, c.y as f64, c.z as f64],
                radius: radius as f64,
            }
        })
        .collect();
    let mut sim = Simulation::from_scene(s, Scene::with_plate(s, &spheres, r.bumps.clone()));
    if let Some(what) = m.radius_mismatch(&sim) {
        return Err(bad(what));
    }
    m.restore(&mut sim);
    if let (Some(h), DriveMethod::KinematicPlate) = (sim.scene.plate_body, s.drive.method) {
        // The plate where the drive has it at t, moving as over the last step.
        let dt = s.solver.dt;
        let (x, x0) = (sim.drive.position(m.t), sim.drive.position(m.t - dt));
        let rb = &mut sim.scene.world.bodies[h];
        rb.set_translation(Vector::new(x as Real, 0.0, 0.0), true);
        rb.set_linvel(Vector::new(((x - x0) / dt) as Real, 0.0, 0.0), true);
    }
    sim.hooks.contacts_rebuilt = true;
    let dir = folder_of(out);
    std::fs::create_dir_all(dir)
        .map_err(|e| RelayError(format!("cannot create {}: {e}", dir.display())))?;
    let outputs = standard_outputs(s, dir);
    same_count(&outputs, &r.outputs).map_err(bad)?;
    let shares = outputs
        .iter()
        .zip(&r.outputs)
        .map(|(o, carried)| o.uncarry(carried))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| RelayError(format!("cannot write into {}: {e}", dir.display())))?;
    let t = r.sim.t;
    r.looped.summary.relays.push(t);
    write_checkpoint_of(&sim, &relay.header.source_ron, shares, &r.looped, out, dir)
        .map_err(|e| RelayError(format!("cannot write {}: {e}", out.display())))
}

/// Each grain's state in the run relay `relay`, for tools and tests: centre (3), orientation
/// quaternion (x, y, z, w), v (3) and w (3), in d, sqrt(g d) and sqrt(g/d); and the run's
/// time t, in sqrt(d/g).
pub fn grain_states(relay: &Checkpoint) -> Result<(f64, Vec<[f32; 13]>), RelayError> {
    let r: RunRelayState = relay.state().map_err(|e| RelayError(e.to_string()))?;
    let states = grain_motion::rows(&r.sim.grains);
    Ok((r.sim.t, states))
}
