//! `grainspread check`, `export` and `recover`: a scenario checked and printed resolved, LAMMPS
//! files written from our files, a cut-short MCAP log made whole.

use super::{load_with, warn_dt};
use crate::scenario::Derived;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `grainspread check`: validates the scenario (with its `--set` overrides) and prints it
/// resolved, its derived values and its stable time step.
pub fn check_cmd(scenario: PathBuf, set: Vec<String>) -> ExitCode {
    match load_with(&scenario, &set) {
        Ok((s, _)) => {
            warn_dt(&s);
            println!("// {}: valid. Resolved scenario:", scenario.display());
            if let Some(step) = crate::scenario::step_rule::describe(&s) {
                println!("// Time step: {step}");
            }
            println!("{}", s.to_ron());
            println!("// Derived values:");
            let d = Derived::of(&s);
            println!("{}", serde_json::to_string_pretty(&d).unwrap_or_default());
            let lim = crate::scenario::dt_limit::DtLimit::of(&s);
            println!("// Stable time step (solver.dt must not exceed dt):");
            println!("{}", serde_json::to_string_pretty(&lim).unwrap_or_default());
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}

/// `grainspread export`: LAMMPS files from `input` into the folder `out`.
pub fn export_cmd(input: PathBuf, out: &Path) -> ExitCode {
    match crate::io::export::export(&input, out) {
        Ok(files) => {
            println!("exported {} file(s) into {}", files.len(), out.display());
            ExitCode::SUCCESS
        }
        Err(e @ crate::io::export::ExportError::Input(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// `grainspread recover`: rewrites what the cut-short MCAP log `input` holds into a complete,
/// indexed MCAP file.
pub fn recover_cmd(input: &Path, output: Option<PathBuf>, force: bool) -> ExitCode {
    use crate::io::mcap_check;
    let output = output.unwrap_or_else(|| {
        let name = input.to_string_lossy();
        match name.strip_suffix(".partial") {
            Some(stem) => PathBuf::from(stem),
            None => input.with_extension("recovered.mcap"),
        }
    });
    if output == input {
        eprintln!(
            "error: the output must differ from the input {}",
            input.display()
        );
        return ExitCode::from(2);
    }
    if let Err(e) = crate::output::preflight::check_output_file(&output, force) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    match mcap_check::recover(input, &output) {
        Ok(r) => {
            println!(
                "recovered {} messages, {} attachments, {} metadata records from {} into {}{}",
                r.messages,
                r.attachments,
                r.metadata,
                input.display(),
                r.output.display(),
                r.stopped
                    .map(|e| format!(" (the input ends early: {e})"))
                    .unwrap_or_default()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
