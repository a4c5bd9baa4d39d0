//! `grainspread bench`, `bench-periodic`, `bench-contacts`, `bench-analysis` and
//! `bench-settings`: each benchmark's table printed and written (`bench-scale` is in
//! `bench_scale`).

use super::{load, quick, write_table};
use crate::bench::plate_bench;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `grainspread bench`: the plate representations and hook modes side by side.
pub fn plate_bench_cmd(scenario: Option<PathBuf>, periods: f64, table: PathBuf) -> ExitCode {
    let s = match scenario.map_or_else(quick, |p| load(&p).map(|(s, _)| s)) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if !(periods > 0.0 && periods.is_finite()) {
        eprintln!("error: --periods {periods}: must be > 0");
        return ExitCode::from(2);
    }
    let report = plate_bench::bench(&s, periods, &plate_bench::plate_variants(), |m| {
        eprintln!("{m}")
    });
    print!("{report}");
    write_table(&table, &report)
}

/// `grainspread bench-periodic`: the periodic y boundary against the walls; the cost table, the
/// comparison beside it and its figure.
pub fn bench_periodic_cmd(
    scenario: Option<PathBuf>,
    grains: u64,
    periods: f64,
    table: PathBuf,
) -> ExitCode {
    let s = match scenario.map_or_else(quick, |p| load(&p).map(|(s, _)| s)) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if !(periods > 0.0 && periods.is_finite()) || grains == 0 {
        eprintln!("error: --periods {periods} --grains {grains}: both must be > 0");
        return ExitCode::from(2);
    }
    let b = crate::bench::periodic_bench::bench_periodic(&s, grains, periods, |m| eprintln!("{m}"));
    print!("{}\n{}", b.cost, b.comparison);
    let code = write_table(&table, &b.cost);
    if code != ExitCode::SUCCESS {
        return code;
    }
    let dir = table
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let code = write_table(&dir.join("periodic_vs_walls.md"), &b.comparison);
    if code != ExitCode::SUCCESS {
        return code;
    }
    match crate::bench::periodic_bench::plot(&b.runs, dir, "periodic_vs_walls") {
        Ok(files) => {
            for f in files {
                eprintln!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: writing the figure in {}: {e}", dir.display());
            ExitCode::from(2)
        }
    }
}

/// What `grainspread bench-contacts` was asked to run (its command-line flags).
pub struct ContactsGrid {
    pub grains: u64,
    pub steps: usize,
    /// Empty: the bench's default time steps.
    pub dts: Vec<f64>,
    /// Empty: the bench's default substeps.
    pub substeps: Vec<u32>,
    /// `--set` overrides of the embedded quick scenario.
    pub set: Vec<String>,
}

/// `grainspread bench-contacts`: contact fidelity and cost; the table and its plots.
pub fn bench_contacts_cmd(grid: ContactsGrid, table: PathBuf, progress: bool) -> ExitCode {
    use crate::bench::contact_bench::{bench_contacts, ContactBenchOptions};
    if grid.grains == 0 || grid.steps == 0 {
        eprintln!("error: --grains and --steps must be > 0");
        return ExitCode::from(2);
    }
    use crate::scenario::dt_limit::DT_MAX;
    if let Some(dt) = grid.dts.iter().find(|&&dt| !(dt > 0.0 && dt <= DT_MAX)) {
        eprintln!("error: --dt {dt}: must be in (0, {DT_MAX}]");
        return ExitCode::from(2);
    }
    if grid.substeps.iter().any(|&n| n == 0 || n > 64) {
        eprintln!("error: --substeps: each must be in [1, 64]");
        return ExitCode::from(2);
    }
    let base = match super::quick().and_then(|q| {
        crate::scenario::overrides::apply(&q, &grid.set).map_err(super::report_scenario_error)
    }) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let mut command = "grainspread bench-contacts".to_string();
    for dt in &grid.dts {
        command.push_str(&format!(" --dt {dt}"));
    }
    for n in &grid.substeps {
        command.push_str(&format!(" --substeps {n}"));
    }
    for f in &grid.set {
        command.push_str(&format!(" --set {f}"));
    }
    let defaults = ContactBenchOptions::default();
    let opts = ContactBenchOptions {
        heap_grains: grid.grains,
        cost_steps: grid.steps,
        progress,
        dts: if grid.dts.is_empty() {
            defaults.dts.clone()
        } else {
            grid.dts
        },
        substeps: if grid.substeps.is_empty() {
            defaults.substeps.clone()
        } else {
            grid.substeps
        },
        base: Some(base),
        command,
        ..defaults
    };
    let (report, plots) = bench_contacts(&opts, &table, |m| eprintln!("{m}"));
    print!("{report}");
    for p in plots {
        eprintln!("plot written to {}", p.display());
    }
    write_table(&table, &report)
}

/// `grainspread bench-analysis`: the cost of the analysis on a full-size frame and log.
pub fn bench_analysis_cmd(grains: u64, log_frames: usize, table: PathBuf) -> ExitCode {
    if grains == 0 || log_frames == 0 {
        eprintln!("error: --grains and --log-frames must be > 0");
        return ExitCode::from(2);
    }
    let report =
        crate::bench::analysis_bench::bench_analysis(grains, log_frames, |m| eprintln!("{m}"));
    print!("{report}");
    write_table(&table, &report)
}

/// `grainspread bench-settings`: speed against error of the settings, one at a time.
pub fn bench_settings_cmd(scenario: PathBuf, periods: Option<f64>, table: PathBuf) -> ExitCode {
    let mut s = match load(&scenario) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    if let Some(p) = periods {
        if !(p > 0.0 && p.is_finite()) {
            eprintln!("error: --periods {p}: must be > 0");
            return ExitCode::from(2);
        }
        s.duration_periods = p;
    }
    print_sweep(crate::bench::settings_bench::bench_settings(
        &s,
        &table,
        |m| eprintln!("{m}"),
    ))
}

/// Prints a speed-against-error sweep's table and files (exit 0), or its error (exit 1).
pub fn print_sweep(res: Result<crate::bench::settings_bench::Sweep, String>) -> ExitCode {
    match res {
        Ok(sweep) => {
            print!("{}", sweep.markdown);
            for f in &sweep.files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
