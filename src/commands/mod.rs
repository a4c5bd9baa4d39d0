//! The `grainspread` commands behind the CLI (`src/main.rs` parses the command line and calls
//! them): one file per command or group of commands, each printing what it did and giving the
//! process's exit code; the scenario loading and table writing they share are here, the
//! checkpoint and chunk-limit flags of `run`, `resume` and `prepare` in `chunks`.

pub mod analyze;
pub mod bench;
pub mod bench_basal;
pub mod bench_scale;
pub mod chunks;
pub mod compare;
pub mod dt_rule;
pub mod files;
pub mod prepare;
pub mod relay;
pub mod run;
pub mod validate;

use crate::io::atomic_file::AtomicFile;
use crate::scenario::{self, Scenario, ScenarioError};
use std::path::Path;
use std::process::ExitCode;

pub fn load(path: &Path) -> Result<(Scenario, String), ExitCode> {
    scenario::load_file(path).map_err(report_scenario_error)
}

/// A scenario file with the command line's `--set` overrides applied (checked like the file);
/// the text returned records them at its end. The `start` file is checked after the overrides,
/// so that `--set start=...` may replace one the file names (relative to another folder).
pub fn load_with(path: &Path, sets: &[String]) -> Result<(Scenario, String), ExitCode> {
    let (s, text) = scenario::parse_file(path).map_err(report_scenario_error)?;
    let s = scenario::overrides::apply(&s, sets).map_err(report_scenario_error)?;
    let start_set = sets.iter().rev().find(|set| {
        set.split_once('=')
            .is_some_and(|(field, _)| field.trim() == "start")
    });
    match start_set {
        Some(set) => scenario::check_start_file(&s, "", &format!("--set {set}")),
        None => scenario::check_start_file(&s, &text, &path.display().to_string()),
    }
    .map_err(report_scenario_error)?;
    Ok((s, scenario::overrides::annotated_source(&text, sets)))
}

/// The embedded default scenario, `scenarios/quick.ron`.
pub fn quick() -> Result<Scenario, ExitCode> {
    scenario::parse_str(scenario::QUICK_RON, "<embedded scenarios/quick.ron>")
        .map_err(report_scenario_error)
}

pub fn report_scenario_error(e: ScenarioError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

/// Writes a generated table (temporary file, then rename).
pub fn write_table(table: &Path, report: &str) -> ExitCode {
    if let Some(dir) = table.parent().filter(|d| !d.as_os_str().is_empty()) {
        let _ = std::fs::create_dir_all(dir);
    }
    match AtomicFile::write_all(table, report.as_bytes()) {
        Ok(p) => {
            eprintln!("table written to {}", p.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", table.display());
            ExitCode::from(1)
        }
    }
}

/// Warns (on stderr) when solver.dt is beyond the stable limit derived for the scenario.
pub fn warn_dt(s: &Scenario) {
    let lim = crate::scenario::dt_limit::DtLimit::of(s);
    if let Some(w) = lim.warning(s) {
        eprintln!("warning: {w}");
    }
}
