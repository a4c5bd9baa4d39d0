//! `grainspread bench-scale --lammps`: the peer (LAMMPS, `pair_style granular`, soft spheres at
//! dt 1e-4) and grainspread on the same heaps, the same simulated time and the same cores, as
//! wall time per simulated time unit and their ratio.
//!
//! Cases: the largest heap of the benchmark (exported as a LAMMPS data file, driven at the base
//! scenario's Gamma) and the peer's own settled heap (`validation/peer/quarter/settled-quarter.data.gz`, beside the inputs' folder) at
//! Gamma 1.10 and 2.47. The peer runs its inputs (`validation/peer/lammps/`) unchanged
//! (`in.vibrate`: the plate moved as x = a sin(w t)) on 2 MPI ranks.

use super::scale_bench::{timed_run, ScaleRow};
pub use crate::io::lammps_run::lammps_binaries;
use crate::io::lammps_run::{copy_inputs, run_input};
pub use crate::io::lammps_run::{PEER_DT, PEER_RANKS};
use crate::scenario::{Derived, Scenario, Start};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The peer's time step (in.vibrate), in sqrt(d/g).

/// Where the peer's inputs are (`lmp` and `mpirun` were found on PATH).
pub struct Peer {
    pub inputs: PathBuf,
}

/// One case measured on both codes.
#[derive(Debug, Clone, Serialize)]
pub struct PeerRow {
    pub case: String,
    pub grains: usize,
    pub gamma: f64,
    /// Simulated time of each run, in sqrt(d/g).
    pub sim_time: f64,
    pub peer_steps: u64,
    /// LAMMPS' "Loop time", in s.
    pub peer_loop_s: f64,
    pub peer_per_time_unit: f64,
    pub ours_dt: f64,
    pub ours_per_time_unit: f64,
    /// Peer's wall per time unit over ours (> 1: we are faster).
    pub ratio: f64,
}

impl Peer {
    /// Finds `lmp`, `mpirun` and the peer's inputs; the error says what is missing.
    pub fn find(inputs: &Path) -> Result<Peer, String> {
        lammps_binaries()?;
        for f in ["in.vibrate", "in.common", "params.in"] {
            if !inputs.join(f).is_file() {
                return Err(format!(
                    "the peer's input {} does not exist (--peer names the folder of in.vibrate)",
                    inputs.join(f).display()
                ));
            }
        }
        Ok(Peer {
            inputs: inputs.to_path_buf(),
        })
    }

    /// Runs in.vibrate on `data` at angular frequency `omega` for `nrun` steps in `work` (the
    /// inputs are copied there); returns LAMMPS' loop time in s.
    pub fn vibrate(&self, data: &Path, omega: f64, nrun: u64, work: &Path) -> Result<f64, String> {
        std::fs::create_dir_all(work).map_err(|e| format!("{}: {e}", work.display()))?;
        copy_inputs(
            &self.inputs,
            work,
            &["in.vibrate", "in.common", "params.in"],
        )?;
        run_input(
            work,
            "in.vibrate",
            &[
                ("data", data.display().to_string()),
                ("w", format!("{omega}")),
                ("nrun", nrun.to_string()),
                ("nthermo", nrun.max(1).to_string()),
            ],
            PEER_RANKS,
            nrun,
        )
        .map_err(|e| format!("{e} (data {})", data.display()))
    }

    /// Both codes on the largest benchmark heap and on the peer's own heap at Gamma 1.10 and 2.47,
    /// for `base.duration_periods` each; returns the Markdown section and its JSON.
    pub fn compare(
        &self,
        base: &Scenario,
        rows: &[ScaleRow],
        _cache: &Path,
        mut log: impl FnMut(&str),
    ) -> Result<(String, serde_json::Value), String> {
        let work = std::env::temp_dir().join(format!("grainspread-peer-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&work);
        std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
        let mut out = Vec::new();
        let der = Derived::of(base);
        // 1. The largest benchmark heap, exported.
        if let Some(r) = rows.iter().max_by_key(|r| r.grains) {
            let files = crate::io::export::export(Path::new(&r.heap), &work.join("export"))
                .map_err(|e| e.to_string())?;
            let data = files
                .iter()
                .find(|f| f.extension().is_some_and(|e| e == "data"))
                .ok_or("the export wrote no data file")?
                .clone();
            let sim_time = r.steps as f64 * r.dt;
            let nrun = (sim_time / PEER_DT).round() as u64;
            log(&format!(
                "peer: {} grains (our heap), Gamma {:.2}, {nrun} steps ...",
                r.grains, der.gamma
            ));
            let x = self.vibrate(&data, der.omega, nrun, &work.join("ours"))?;
            out.push(row(
                format!("our {}-grain heap", r.grains),
                r.grains,
                der.gamma,
                nrun,
                x,
                r.dt,
                r.wall_per_time_unit,
            ));
            log(&format!(
                "peer: {:.2} s per time unit, ours {:.2}",
                out.last().map_or(0.0, |p| p.peer_per_time_unit),
                r.wall_per_time_unit
            ));
        }
        // 2. The peer's own heap, at Gamma 1.10 and 2.47.
        let gz = self
            .inputs
            .join("../quarter")
            .join("settled-quarter.data.gz");
        if gz.is_file() {
            let data = work.join("settled-quarter.data");
            let unpacked = Command::new("gzip")
                .arg("-dc")
                .arg(&gz)
                .output()
                .map_err(|e| format!("cannot run gzip on {}: {e}", gz.display()))?;
            if !unpacked.status.success() {
                return Err(format!("gzip -dc {} failed", gz.display()));
            }
            std::fs::write(&data, &unpacked.stdout)
                .map_err(|e| format!("{}: {e}", data.display()))?;
            for gamma in [1.10, 2.47] {
                let mut s = base.clone();
                s.name = format!("peer_quarter_gamma_{gamma:.2}");
                s.drive.gamma = Some(gamma);
                s.drive.omega = None;
                s.start = Start::LammpsData(data.display().to_string());
                let (mut sim, _) =
                    crate::pipeline::start::simulation(&s, &work, &Default::default())
                        .map_err(|e| e.to_string())?;
                let s2 = sim.scenario.clone();
                let d2 = Derived::of(&s2);
                log(&format!(
                    "ours: the peer's heap ({} grains), Gamma {gamma:.2}, {} periods ...",
                    sim.n_grains(),
                    s2.duration_periods
                ));
                let (sum, _, _, _) = timed_run(&mut sim, &work.join(&s.name))?;
                if let Some(e) = &sum.error {
                    return Err(format!("{}: {e}", s.name));
                }
                let sim_time = sum.steps as f64 * s2.solver.dt;
                let ours = sum.run_wall_s / sim_time;
                let nrun = (sim_time / PEER_DT).round() as u64;
                log(&format!(
                    "peer: the peer's heap, Gamma {gamma:.2}, {nrun} steps ..."
                ));
                let x = self.vibrate(&data, d2.omega, nrun, &work.join(&s.name))?;
                out.push(row(
                    format!("the peer's heap (quarter/), Gamma {gamma:.2}"),
                    sim.n_grains(),
                    gamma,
                    nrun,
                    x,
                    s2.solver.dt,
                    ours,
                ));
                log(&format!(
                    "peer: {:.2} s per time unit, ours {ours:.2}",
                    out.last().map_or(0.0, |p| p.peer_per_time_unit)
                ));
            }
        }
        let _ = std::fs::remove_dir_all(&work);
        let mut md = format!(
            "\n## Side by side with the peer (LAMMPS, same heap, same simulated time, {PEER_RANKS} \
             MPI ranks against our {} threads)\n\n\
             | case | grains | Gamma | simulated time | peer steps (dt {PEER_DT}) | peer loop s | peer s / time unit | our dt | our s / time unit | peer / ours |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
            rayon::current_num_threads()
        );
        for p in &out {
            let _ = writeln!(
                md,
                "| {} | {} | {:.2} | {:.2} | {} | {:.1} | {:.2} | {} | {:.2} | **{:.2}x** |",
                p.case,
                p.grains,
                p.gamma,
                p.sim_time,
                p.peer_steps,
                p.peer_loop_s,
                p.peer_per_time_unit,
                p.ours_dt,
                p.ours_per_time_unit,
                p.ratio
            );
        }
        md.push_str(
            "\nThe peer runs `in.vibrate` (plate moved as a sin(w t)) unchanged; we drive the same \
             heap with our defaults (fixed plate, body force). \"peer / ours\" > 1: we are faster.\n",
        );
        let json = serde_json::to_value(&out).map_err(|e| e.to_string())?;
        Ok((md, json))
    }
}

fn row(
    case: String,
    grains: usize,
    gamma: f64,
    nrun: u64,
    loop_s: f64,
    ours_dt: f64,
    ours: f64,
) -> PeerRow {
    let sim_time = nrun as f64 * PEER_DT;
    let peer = loop_s / sim_time;
    PeerRow {
        case,
        grains,
        gamma,
        sim_time,
        peer_steps: nrun,
        peer_loop_s: loop_s,
        peer_per_time_unit: peer,
        ours_dt,
        ours_per_time_unit: ours,
        ratio: peer / ours,
    }
}
