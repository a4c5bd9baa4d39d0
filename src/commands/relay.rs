//! `grainspread relay pack | unpack`: a preparation's or a run's checkpoint as a relay of a few
//! MB that can travel in the repository to another machine, and back into a checkpoint of this
//! build there (`pipeline::prepare::relay`, `pipeline::run_relay`; docs/long-runs.md, "Relays").

use crate::io::checkpoint_file;
use crate::pipeline::checkpoint;
use crate::pipeline::prepare::relay;
use crate::pipeline::run_relay;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The heap a preparation checkpoint `<stem>.checkpoint` writes: `<stem>.heap.json` beside it
/// (the inverse of `prepare::prep_checkpoint_path`).
pub fn heap_of_checkpoint(checkpoint: &Path) -> PathBuf {
    let name = checkpoint
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let stem = name.strip_suffix(".checkpoint").unwrap_or(&name);
    checkpoint.with_file_name(format!("{stem}.heap.json"))
}

/// Refuses to replace `path` unless `force` (the outputs' preflight check; exit code 2, nothing
/// touched).
fn refuse_existing(path: &Path, force: bool) -> Result<(), ExitCode> {
    crate::output::preflight::check_output_file(path, force).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// `relay pack CHECKPOINT RELAY`.
pub fn pack_cmd(checkpoint_path: &Path, out: &Path, force: bool) -> ExitCode {
    if let Err(code) = refuse_existing(out, force) {
        return code;
    }
    let kind = match checkpoint_file::read(checkpoint_path) {
        Ok(c) => c.header.kind,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let kind = if kind == "run" { "run" } else { "prepare" };
    // Any build's checkpoint may be packed: its state must decode under this one.
    let (c, s) = match checkpoint::open(checkpoint_path, kind, None, true) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let packed = if kind == "run" {
        run_relay::pack(&s, &c, out).map_err(|e| e.to_string())
    } else {
        relay::pack(&s, &c, out).map_err(|e| e.to_string())
    };
    match packed {
        Ok(w) => {
            let h = &c.header;
            println!(
                "relay of '{}' at {}, t = {:.2}, {} grains: {} ({:.2} MB, {:.0} bytes a grain; the checkpoint {:.1} MB), {:.1} s",
                h.scenario_name,
                match &h.stage {
                    Some(stage) => format!("stage `{stage}`"),
                    None => format!("t/T = {:.3} of the run", h.periods_done),
                },
                h.t,
                h.n_grains,
                out.display(),
                w.bytes as f64 / 1e6,
                w.bytes as f64 / h.n_grains.max(1) as f64,
                std::fs::metadata(checkpoint_path).map_or(0.0, |m| m.len() as f64 / 1e6),
                w.seconds
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `relay unpack RELAY CHECKPOINT`.
pub fn unpack_cmd(relay_path: &Path, out: &Path, force: bool) -> ExitCode {
    if let Err(code) = refuse_existing(out, force) {
        return code;
    }
    let c = match checkpoint_file::read(relay_path) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if c.header.kind != relay::KIND && c.header.kind != run_relay::KIND {
        eprintln!(
            "error: {} is a checkpoint of `{}`, not a relay (`{}` or `{}`): `grainspread resume` it, or `relay pack` it first",
            relay_path.display(),
            c.header.kind,
            relay::KIND,
            run_relay::KIND
        );
        return ExitCode::from(2);
    }
    let what = format!("{} (its scenario)", relay_path.display());
    let s: Scenario = match crate::scenario::parse_str(&c.header.scenario_ron, &what) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if c.header.kind == run_relay::KIND {
        return unpack_run(&s, &c, out, force);
    }
    let heap = heap_of_checkpoint(out);
    match relay::unpack(&s, &c, out, &heap) {
        Ok((w, stage)) => {
            println!(
                "checkpoint of '{}' at stage `{stage}`, t = {:.2}, rebuilt from {}: {} ({:.1} MB)\nresume with: grainspread resume {}",
                s.name,
                c.header.t,
                relay_path.display(),
                out.display(),
                w.bytes as f64 / 1e6,
                out.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `relay unpack` of a run relay `c` (of scenario `s`) to the checkpoint `out`: the run's
/// outputs go in its folder, which must not hold them already (unless `force`).
fn unpack_run(s: &Scenario, c: &checkpoint_file::Checkpoint, out: &Path, force: bool) -> ExitCode {
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if let Err(e) = crate::pipeline::run::check_outputs(s, dir, force) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    match run_relay::unpack(s, c, out) {
        Ok(w) => {
            let expected = checkpoint::path_for(dir, &s.name);
            println!(
                "checkpoint of the run '{}' at t/T = {:.3} (t = {:.2}), rebuilt from {}: {} ({:.1} MB); its MCAP log begins again there\nresume with: grainspread resume {}",
                s.name,
                c.header.periods_done,
                c.header.t,
                c.path.display(),
                out.display(),
                w.bytes as f64 / 1e6,
                out.display()
            );
            if out != expected {
                println!(
                    "   (`grainspread run` finds it only as {})",
                    expected.display()
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
