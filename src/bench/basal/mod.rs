//! `grainspread bench-basal`: grains on the vibrated plate and nothing else, in both codes
//! from one data file: the isolating test of the plate contact against the peer.
//!
//! For each case (layers x Gamma) and seed, the layer's data file ([`layer`]) is run by
//! grainspread (the scenario's model and solver, [`ours`]) and, with `--lammps`, by the peer
//! (LAMMPS, the study's soft contact, [`peer`]); both are measured the same way ([`stats`]) over
//! the periods after a transient. Without `--lammps` the peer's side is read from the summaries
//! a `--lammps` run shipped (`validation/peer/basal/basal_peer.json`, `--peer-summaries`). The report compares, per case,
//! the mean over the seeds of each side; a quantity passes when ours lies within
//! max(5 % of the peer's, the peer's seed-to-seed difference) of the peer's.

pub mod layer;
pub mod ours;
pub mod peer;
pub mod report;
pub mod stats;

use crate::scenario::{Derived, Scenario};
use layer::LayerBox;
use serde::{Deserialize, Serialize};
use stats::{Measure, Summary};
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Nominal layer counts.
    pub layers: Vec<u32>,
    /// Gamma = a w^2 / g of each case.
    pub gammas: Vec<f64>,
    /// Seeds of the initial velocities (two give the noise).
    pub seeds: Vec<u64>,
    /// Width of the layer in x, in d.
    pub length: f64,
    /// Plate beyond each end of the layer, in d.
    pub margin: f64,
    /// Periods discarded, then periods measured.
    pub transient: f64,
    pub measured: f64,
    /// Half-width of the measured central part, in d.
    pub x_half: f64,
    /// Run the peer (LAMMPS) rather than read its shipped summaries.
    pub lammps: bool,
    /// The peer's inputs (`in.common`, `params.in`).
    pub peer_inputs: PathBuf,
    /// MPI ranks of the peer.
    pub ranks: usize,
    /// Working folder (data files, LAMMPS outputs).
    pub work: PathBuf,
}

/// One run's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Run {
    pub code: String,
    pub layers: u32,
    pub gamma: f64,
    pub seed: u64,
    pub grains: usize,
    /// Wall time of the run, in s.
    pub wall_s: f64,
    pub summary: Summary,
}

/// The scenario driven at `gamma` (its omega follows from the amplitude).
fn at_gamma(s: &Scenario, gamma: f64) -> Scenario {
    let mut s2 = s.clone();
    s2.drive.gamma = Some(gamma);
    s2.drive.omega = None;
    s2
}

/// The measurement of a case.
pub fn measure(s: &Scenario, plan: &Plan, gamma: f64) -> Measure {
    let der = Derived::of(&at_gamma(s, gamma));
    let lambda = match s.plate {
        crate::scenario::Plate::Bumpy { lambda } => lambda,
        crate::scenario::Plate::Smooth => 0.0,
    };
    Measure {
        period: der.period,
        omega: der.omega,
        amplitude: s.drive.amplitude,
        transient: plan.transient,
        z_bottom: 0.5 * lambda + s.analysis.friction_cut,
        x_half: plan.x_half,
    }
}

/// The layer box of a case.
pub fn layer_box(s: &Scenario, plan: &Plan, layers: u32) -> Result<LayerBox, String> {
    let crate::scenario::Plate::Bumpy { lambda } = s.plate else {
        return Err("bench-basal needs a bumpy plate (plate: Bumpy(lambda: ...))".into());
    };
    let b = LayerBox {
        layers,
        length: plan.length,
        ly: s.domain.ly,
        margin: plan.margin,
        lambda,
    };
    b.check(s.domain.lz)?;
    if !(plan.x_half > 0.0 && plan.x_half < plan.length / 2.0) {
        return Err(format!(
            "--centre {}: the measured half-width must be in (0, length / 2 = {})",
            plan.x_half,
            plan.length / 2.0
        ));
    }
    Ok(b)
}

/// Runs every case: ours always, the peer with `plan.lammps` (each layer count checked by
/// [`layer_box`] as it comes; `bench-basal` checks them all before).
pub fn run_all(s: &Scenario, plan: &Plan, mut log: impl FnMut(&str)) -> Result<Vec<Run>, String> {
    if plan.lammps {
        crate::bench::peer_bench::lammps_binaries()?;
        for f in ["in.common", "params.in"] {
            if !plan.peer_inputs.join(f).is_file() {
                return Err(format!(
                    "the peer's input {} does not exist (--peer names its folder)",
                    plan.peer_inputs.join(f).display()
                ));
            }
        }
    }
    let mut runs = Vec::new();
    let periods = plan.transient + plan.measured;
    for &layers in &plan.layers {
        let b = layer_box(s, plan, layers)?;
        for &gamma in &plan.gammas {
            let m = measure(s, plan, gamma);
            let mut s2 = at_gamma(s, gamma);
            s2.domain.y_boundary = crate::scenario::YBoundary::Periodic;
            s2.domain.x_walls = Some(b.walls());
            s2.domain.lx = b.lx();
            for &seed in &plan.seeds {
                let dir = plan.work.join(format!("l{layers}_g{gamma:.2}_s{seed}"));
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                let data = dir.join("data.layer");
                let d = b.data(
                    s.grains.density,
                    (s.grains.diameter_min, s.grains.diameter_max),
                    s.seed,
                    seed,
                );
                std::fs::write(&data, d.to_text())
                    .map_err(|e| format!("{}: {e}", data.display()))?;
                let grains = b.grain_count();
                let t0 = std::time::Instant::now();
                log(&format!(
                    "ours: {layers} layers ({grains} grains), Gamma {gamma:.2}, seed {seed}, {periods} periods ..."
                ));
                let acc = ours::run(&s2, &data, &dir, &m, periods, |p| {
                    log(&format!("  ours: period {p:.0}"))
                })?;
                runs.push(Run {
                    code: "ours".into(),
                    layers,
                    gamma,
                    seed,
                    grains,
                    wall_s: t0.elapsed().as_secs_f64(),
                    summary: acc.summary(),
                });
                log(&format!(
                    "  ours: done in {:.0} s",
                    t0.elapsed().as_secs_f64()
                ));
                if plan.lammps {
                    let t0 = std::time::Instant::now();
                    log(&format!(
                        "peer: {layers} layers, Gamma {gamma:.2}, seed {seed} ..."
                    ));
                    let (acc, loop_s) = peer::run(
                        &plan.peer_inputs,
                        &dir,
                        &m,
                        b.walls(),
                        periods,
                        grains as u64,
                        s.contacts.grain_plate.mu_p,
                        s.grains.density,
                        plan.ranks,
                    )?;
                    runs.push(Run {
                        code: "peer".into(),
                        layers,
                        gamma,
                        seed,
                        grains,
                        wall_s: loop_s,
                        summary: acc.summary(),
                    });
                    log(&format!(
                        "  peer: done in {:.0} s",
                        t0.elapsed().as_secs_f64()
                    ));
                }
            }
        }
    }
    Ok(runs)
}

/// The peer's runs a `--lammps` run shipped (`basal_peer.json`).
pub fn shipped_peer(p: &Path) -> Result<Vec<Run>, String> {
    let text = std::fs::read_to_string(&p).map_err(|e| {
        format!(
            "{}: {e} (run with --lammps where `lmp` is on PATH to make the peer's side)",
            p.display()
        )
    })?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}
