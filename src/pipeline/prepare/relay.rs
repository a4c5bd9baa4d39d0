//! Relays: a preparation's checkpoint small enough to travel with the repository to another
//! machine.
//!
//! A checkpoint holds rapier's whole world (66 MB at 47,000 grains) and stays on the machine that
//! wrote it; a preparation of 10 h on a machine that a later session may not get back is lost with
//! it. A relay keeps only what the preparation's physics needs to go on: each grain's pose,
//! velocity v and spin w (in d, sqrt(g d), sqrt(g/d)), the walls' places, the protocol's loop state
//! (stage, step, t, KE log, stages done) and the watchdog's, zstd-compressed: about 45 bytes a
//! grain. `unpack` rebuilds the world the way the preparation built it (the walled scenario's
//! plate, the grains at their relayed places with the pouring lattice's radii, or for a reseat
//! (`prepare --reseat-from`) the radii of the heap it came from, which the relay holds; the
//! walls) and writes an ordinary checkpoint of this build, which `prepare` then resumes.
//!
//! What a relay does not keep: the contacts. They are found again on the first step after the
//! unpack, without their warm-start impulses, and every one of them is new on that step (the
//! hook gives it a new contact's treatment once). So a relayed preparation is not the one never
//! stopped bit for bit, as a resumed checkpoint is: it is the same heap state going on
//! (`tests/relay.rs` measures how far apart the two heaps end; docs/long-runs.md).
//!
//! File: the checkpoint layout (`io::checkpoint_file`) with `kind: "prepare-relay"` in its header.

use super::protocol::{write_checkpoint, PrepLoop, PrepState};
use super::report::PrepError;
use super::walls::{add_walls, pour_lattice, walled};
use crate::dynamics::scene::Scene;
use crate::geometry::Sphere;
use crate::io::checkpoint_file::{self, Checkpoint, Header, Written};
use crate::io::heap_file;
use crate::pipeline::grain_motion::{self, SimMotion};
use crate::pipeline::simulation::Simulation;
use crate::scenario::Scenario;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The header's `kind` of a relay.
pub const KIND: &str = "prepare-relay";

/// What a relay holds besides its header.
#[derive(Serialize, Deserialize)]
struct RelayState {
    st: PrepLoop,
    /// The grains' radii and motion, t, steps, phase, watchdog.
    sim: SimMotion,
    /// The x walls' translations, while they stand.
    walls: Option<[Vector; 2]>,
}

/// Writes the relay of the preparation checkpoint `checkpoint` (of scenario `s`, as the user gave
/// it) to `out` (temporary file, then rename).
pub fn pack(s: &Scenario, checkpoint: &Checkpoint, out: &Path) -> Result<Written, PrepError> {
    let state: PrepState = checkpoint
        .state()
        .map_err(|e| PrepError::Checkpoint(e.to_string()))?;
    let sim = Simulation::from_state(&walled(s), state.sim);
    let bodies = &sim.scene.world.bodies;
    let walls = state
        .st
        .walls
        .map(|hs| hs.map(|h| bodies[h].position().translation));
    let relay = RelayState {
        sim: SimMotion::of(&sim),
        walls,
        st: state.st,
    };
    let header = Header {
        kind: KIND.to_string(),
        build_id: crate::pipeline::checkpoint::build_id(),
        ..checkpoint.header.clone()
    };
    checkpoint_file::write_with_level(out, &header, &relay, 19)
        .map_err(|e| PrepError::Checkpoint(format!("cannot write {}: {e}", out.display())))
}

/// Rebuilds the preparation of the relay `relay` (read with `checkpoint_file::read`; `s` is its
/// scenario) and writes it as a checkpoint of this build at `out`, for the heap `heap`.
/// Returns what was written and the stage it is at.
pub fn unpack(
    s: &Scenario,
    relay: &Checkpoint,
    out: &Path,
    heap: &Path,
) -> Result<(Written, String), PrepError> {
    let bad = |what: String| PrepError::Checkpoint(format!("{}: {what}", relay.path.display()));
    if relay.header.kind != KIND {
        return Err(bad(format!(
            "it is a checkpoint of `{}`, not a relay (`{KIND}`)",
            relay.header.kind
        )));
    }
    let mut r: RelayState = relay.state().map_err(|e| bad(e.to_string()))?;
    let n = heap_file::scenario_grain_count(s);
    // A reseat's grains came from another prepared heap, not from this scenario's pouring
    // lattice: their radii are the relay's own. The protocol's grains are the lattice's.
    let radii: Vec<f64> = if r.st.reseated.is_some() {
        if r.sim.grains.len() != n || r.sim.radii.len() != n {
            return Err(bad(format!(
                "it holds {} grains ({} radii); its scenario has {n}",
                r.sim.grains.len(),
                r.sim.radii.len()
            )));
        }
        r.sim.radii.iter().map(|&x| x as f64).collect()
    } else {
        let (lattice, _) = pour_lattice(s, n, r.st.gap);
        if lattice.len() != r.sim.grains.len() || r.sim.radii.len() != r.sim.grains.len() {
            return Err(bad(format!(
                "it holds {} grains; its scenario pours {}",
                r.sim.grains.len(),
                lattice.len()
            )));
        }
        lattice.iter().map(|g| g.radius).collect()
    };
    let grains: Vec<Sphere> = radii
        .iter()
        .zip(&r.sim.grains)
        .map(|(&radius, (pose, _, _))| {
            let c = pose.translation;
            Sphere {
                centre: [c.x as f64, c.y as f64, c.z as f64],
                radius,
            }
        })
        .collect();
    let walled = walled(s);
    let mut sim = Simulation::from_scene(&walled, Scene::with_grains(&walled, &grains));
    if let Some(what) = r.sim.radius_mismatch(&sim) {
        return Err(bad(format!("{what} (its scenario's pouring lattice)")));
    }
    // The walls as the preparation added them (the y walls stay when the x walls go).
    let walls = add_walls(&mut sim, r.st.gap, r.st.lattice_top);
    match r.walls {
        Some(at) => {
            for (h, t) in walls.iter().zip(at) {
                sim.scene.world.bodies[*h].set_translation(t, false);
            }
            r.st.walls = Some(walls);
        }
        None => {
            for h in walls {
                sim.scene.world.remove_body(h);
            }
            r.st.walls = None;
        }
    }
    r.sim.restore(&mut sim);
    sim.hooks.contacts_rebuilt = true;
    let stage = relay.header.stage.clone().unwrap_or_default();
    let written = write_checkpoint(out, s, heap, &sim, &r.st, &stage)?;
    Ok((written, stage))
}

/// Each grain's state in the relay `relay`, for tools and tests: centre (3), orientation
/// quaternion (x, y, z, w), v (3) and w (3), in d, sqrt(g d) and sqrt(g/d); and the
/// preparation's time t, in sqrt(d/g).
pub fn grain_states(relay: &Checkpoint) -> Result<(f64, Vec<[f32; 13]>), PrepError> {
    let r: RelayState = relay
        .state()
        .map_err(|e| PrepError::Checkpoint(e.to_string()))?;
    let states = grain_motion::rows(&r.sim.grains);
    Ok((r.st.t, states))
}
