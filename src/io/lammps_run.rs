//! Running the peer (LAMMPS, Debian's `lmp` under `mpirun`) on an input the project wrote, and
//! reading back what it wrote: its loop time and its text dumps. Used by the peer benches and the
//! peer tier.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The peer's time step (its `in.vibrate`), in sqrt(d/g).
pub const PEER_DT: f64 = 1e-4;
/// MPI ranks the peer runs on (this machine's cores).
pub const PEER_RANKS: usize = 2;

/// Copies the peer's input files `names` from `inputs` into the work folder `work`.
pub fn copy_inputs(inputs: &Path, work: &Path, names: &[&str]) -> Result<(), String> {
    for f in names {
        std::fs::copy(inputs.join(f), work.join(f))
            .map_err(|e| format!("{}: {e}", inputs.join(f).display()))?;
    }
    Ok(())
}

fn on_path(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(name))
            .find(|f| f.is_file())
    })
}

/// `lmp` and `mpirun` on PATH, or which of them is missing and how to install it.
pub fn lammps_binaries() -> Result<(PathBuf, PathBuf), String> {
    let hint = "(install the peer: apt-get install lammps openmpi-bin)";
    let lmp = on_path("lmp").ok_or(format!("`lmp` is not on PATH {hint}"))?;
    let mpirun = on_path("mpirun").ok_or(format!("`mpirun` is not on PATH {hint}"))?;
    Ok((lmp, mpirun))
}

/// LAMMPS' "Loop time of X on P procs for N steps" from its log: (X, N).
pub fn loop_time(log: &str) -> Option<(f64, u64)> {
    let line = log.lines().rev().find(|l| l.starts_with("Loop time of "))?;
    let w: Vec<&str> = line.split_whitespace().collect();
    let x = w.get(3)?.parse().ok()?;
    let n = w.get(8)?.parse().ok()?;
    Some((x, n))
}

/// Runs `lmp -in input` in `work` on `ranks` MPI ranks with `-var NAME VALUE` for each of
/// `vars`, logging to `work/log.<input>`; succeeds only if LAMMPS ran `nrun` steps, and returns
/// its loop time in s. A failure names LAMMPS' first ERROR line.
pub fn run_input(
    work: &Path,
    input: &str,
    vars: &[(&str, String)],
    ranks: usize,
    nrun: u64,
) -> Result<f64, String> {
    let (lmp, mpirun) = lammps_binaries()?;
    let log = work.join(format!("log.{}", input.trim_start_matches("in.")));
    let mut cmd = Command::new(&mpirun);
    cmd.args(["-np", &ranks.to_string(), "--allow-run-as-root"])
        .arg(&lmp)
        .args(["-in", input]);
    for (k, v) in vars {
        cmd.args(["-var", k, v]);
    }
    let out = cmd
        .arg("-log")
        .arg(&log)
        .args(["-screen", "none"])
        .current_dir(work)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", mpirun.display()))?;
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    match loop_time(&text) {
        Some((x, n)) if n == nrun && out.status.success() => Ok(x),
        _ => Err(format!(
            "LAMMPS did not finish {nrun} steps in {} (exit {}): {}",
            work.display(),
            out.status,
            text.lines()
                .find(|l| l.starts_with("ERROR"))
                .unwrap_or("(no ERROR line in its log)")
        )),
    }
}

/// The frames of a LAMMPS dump (custom or local): (timestep, rows of at least `cols` numbers).
pub fn read_dump(path: &Path, cols: usize) -> Result<Vec<(u64, Vec<Vec<f64>>)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out: Vec<(u64, Vec<Vec<f64>>)> = Vec::new();
    let mut lines = text.lines().enumerate();
    while let Some((k, l)) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step = lines
                .next()
                .and_then(|(_, s)| s.trim().parse().ok())
                .ok_or(format!("{}:{}: no timestep", path.display(), k + 2))?;
            out.push((step, Vec::new()));
        } else if l.starts_with("ITEM:") {
            continue;
        } else if let Some(f) = out.last_mut() {
            let row: Vec<f64> = l
                .split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect();
            if row.len() >= cols && l.split_whitespace().count() == row.len() {
                f.1.push(row);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_loop_time_of_a_lammps_log() {
        let log = "Step Time\n0 0\nLoop time of 8.61 on 2 procs for 2000 steps with 54447 atoms\n";
        assert_eq!(loop_time(log), Some((8.61, 2000)));
        assert_eq!(loop_time("no loop here"), None);
    }
}
