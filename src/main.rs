//! The `grainspread` command: a thin binary over the library.

use clap::{Parser, Subcommand};
use grainspread::bench::plate_bench;
use grainspread::io::checkpoint_file::Checkpoint;
use grainspread::output::atomic_file::AtomicFile;
use grainspread::output::summary::RunSummary;
use grainspread::pipeline::checkpoint::{self, Checkpointing};
use grainspread::pipeline::run::{run, RunError, RunOptions};
use grainspread::scenario::{self, Derived, Scenario, ScenarioError};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "grainspread",
    version,
    about = "A granular droplet spreading on a vibrated bumpy plate (rapier3d)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Output folder (for the default run with no command).
    #[arg(long, default_value = "out", global = true)]
    out: PathBuf,
    /// No progress bar.
    #[arg(long, global = true)]
    quiet: bool,
    /// Replace existing outputs (each only once its new version is complete).
    #[arg(long, global = true)]
    force: bool,
}

/// Checkpoints and limits of a run (docs/long-runs.md).
#[derive(clap::Args, Clone)]
struct Chunks {
    /// Stop at the next step after this wall time (e.g. 2h30m, 45m, 90s), write a checkpoint
    /// and exit with code 75; running the same command again goes on.
    #[arg(long, value_name = "DURATION")]
    max_wall: Option<String>,
    /// Stop after this many steps of this process (like LAMMPS' `run N`), write a checkpoint
    /// and exit with code 75: chunk ends that do not depend on the machine's speed.
    #[arg(long, value_name = "STEPS")]
    max_steps: Option<u64>,
    /// Write a checkpoint every this many minutes of wall time (0: only at stops and at the
    /// scenario's `output.checkpoint_every_periods`).
    #[arg(long, default_value_t = 10.0, value_name = "MINUTES")]
    checkpoint_every_minutes: f64,
    /// Start over even if --out holds a checkpoint of this run (replaces its outputs).
    #[arg(long)]
    restart: bool,
    /// Resume a checkpoint written by another build of grainspread (the resumed run is then
    /// not promised to equal the uninterrupted one).
    #[arg(long)]
    allow_other_build: bool,
}

impl Default for Chunks {
    fn default() -> Chunks {
        Chunks {
            max_wall: None,
            max_steps: None,
            checkpoint_every_minutes: 10.0,
            restart: false,
            allow_other_build: false,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: writes <name>.mcap, <name>.summary.json, <name>.timeseries.csv.
    /// Goes on from a checkpoint it finds in --out for the same scenario (a stopped run, or a
    /// requeued job running the same command line); see docs/long-runs.md.
    Run {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Change a field for this run, written as in the file: --set drive.gamma=2.47 (repeat).
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        set: Vec<String>,
        #[command(flatten)]
        chunks: Chunks,
    },
    /// Go on with a stopped run from its checkpoint (outputs in the checkpoint's folder).
    Resume {
        /// The checkpoint, `<out>/<name>.checkpoint`.
        checkpoint: PathBuf,
        #[command(flatten)]
        chunks: Chunks,
    },
    /// Validate a scenario without running it; print it resolved (defaults filled in) and derived values.
    Check {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Change a field, written as in the file: --set drive.gamma=2.47 (repeat).
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        set: Vec<String>,
    },
    /// Speed against outcome of the plate representations and hook modes; prints a table and
    /// writes it to validation/plate_representation.md.
    Bench {
        /// Scenario file (RON); the embedded quick scenario if left out.
        scenario: Option<PathBuf>,
        /// Driven periods per variant.
        #[arg(long, default_value_t = 5.0)]
        periods: f64,
        /// Where the table goes.
        #[arg(long, default_value = "validation/plate_representation.md")]
        table: PathBuf,
    },
    /// Cost of the analysis on a full-size frame and log; prints a table and writes it to
    /// validation/analysis_speed.md.
    BenchAnalysis {
        /// Grains in the frame (the study: 47,000).
        #[arg(long, default_value_t = 47_000)]
        grains: u64,
        /// Frames in the test log (the analysis of a 960-frame log is projected from it).
        #[arg(long, default_value_t = 48)]
        log_frames: usize,
        /// Where the table goes.
        #[arg(long, default_value = "validation/analysis_speed.md")]
        table: PathBuf,
    },
    /// Run a validation tier (validation/<tier>/*.ron), analyse, compare with the study
    /// (validation/reference/study.ron); table on stdout, report in <out>/validation-<tier>/.
    /// Exit code 0 only if every check passes.
    Validate {
        /// quick (CI), standard, full, or peer (the peer's heap driven as the peer drove it,
        /// H and W by its rule against its run: validation/peer/).
        #[arg(long, default_value = "quick")]
        tier: String,
        /// The validation folder.
        #[arg(long, default_value = "validation")]
        root: PathBuf,
        /// Analyse the logs already in the output folder (`<name>.mcap`) instead of running
        /// those scenarios again (the report names them).
        #[arg(long)]
        reuse: bool,
        /// Runs side by side, each on one thread (results bit-identical to a one-thread run);
        /// 1: one after another on all threads (RAYON_NUM_THREADS sets how many).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
    },
    /// Analyse run logs: every measurement of the study, as JSON, CSV and plots, in
    /// <out>/<log name>.analysis/; with several logs also mu(I) and phi(I) in <out>/across_runs/.
    Analyze {
        /// MCAP logs written by `run`.
        #[arg(required = true)]
        logs: Vec<PathBuf>,
    },
    /// Prepare the scenario's heap by the study's protocol (the `preparation` section). With
    /// `--out FILE.json` the heap goes there; with `--out DIR` (default `out`) into the cache
    /// `DIR/heaps/prep-<hash>.heap.json` that runs with `start: Prepared` and `--out DIR` reuse.
    /// Writes the KE log beside it (`.ke.csv`, `.ke.svg`, `.ke.png`).
    /// Goes on from the checkpoint `<heap>.checkpoint` beside the heap when there is one for
    /// the same scenario (docs/long-runs.md).
    Prepare {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Change a field, written as in the file: --set grains.heap=Count(20000) (repeat).
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        set: Vec<String>,
        #[command(flatten)]
        chunks: Chunks,
    },
    /// Write LAMMPS files into `--out DIR`: a text dump per frame of an MCAP log, a data file
    /// and a dump of a heap file, or a dump of a LAMMPS data file.
    Export {
        /// An MCAP log, a heap file (.heap.json) or a LAMMPS data file.
        input: PathBuf,
    },
    /// Rewrite what a cut-short MCAP log holds (e.g. `<name>.mcap.partial` of a killed run) into
    /// a complete, indexed MCAP file.
    Recover {
        /// The damaged or unfinished log.
        input: PathBuf,
        /// The complete file to write (default: INPUT without `.partial`, else `<stem>.recovered.mcap`).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// The hard cases (shaking hard, tiny bumps, deep piles, fast impacts, large time steps,
    /// watchdog and CCD cost); prints a table and writes it to validation/stability.md.
    Stability {
        /// Where the table goes.
        #[arg(long, default_value = "validation/stability.md")]
        table: PathBuf,
    },
    /// Contact fidelity: every single-collision case against the soft-sphere reference for a
    /// grid of dt x substeps x hook modes, with the cost on a dense heap; writes
    /// validation/contact_fidelity.md and validation/contact_fidelity.svg/.png.
    BenchContacts {
        /// Grains of the dense heap the cost is measured on.
        #[arg(long, default_value_t = 5000)]
        grains: u64,
        /// Timed steps per setting on the heap.
        #[arg(long, default_value_t = 40)]
        steps: usize,
        /// Where the table goes (the plot goes beside it).
        #[arg(long, default_value = "validation/contact_fidelity.md")]
        table: PathBuf,
    },
    /// The periodic y boundary against the walls (same heap and drive): cost table
    /// (validation/periodic_cost.md), W, H, phi of both (periodic_vs_walls.md beside it) and
    /// their figure (periodic_vs_walls.svg/.png).
    BenchPeriodic {
        /// Scenario file (RON); the embedded quick scenario if left out.
        scenario: Option<PathBuf>,
        /// Grains in the heap.
        #[arg(long, default_value_t = 5000)]
        grains: u64,
        /// Driven periods per run.
        #[arg(long, default_value_t = 2.0)]
        periods: f64,
        /// Where the table goes.
        #[arg(long, default_value = "validation/periodic_cost.md")]
        table: PathBuf,
    },
    /// Cost of the driven run at the study's scale: heaps of the study's shape at 5,000, 20,000
    /// and 47,000 grains (settled once, cached), driven a few periods, timed stage by stage;
    /// writes validation/scale.md, .json and a plot of cost against grains (.svg, .png).
    BenchScale {
        /// The base scenario (its `heap: Count(N)` is replaced by each size).
        #[arg(default_value = "validation/scale/base.ron")]
        scenario: PathBuf,
        /// One size only (grains; repeat for several).
        #[arg(long)]
        grains: Vec<u64>,
        /// Driven periods per size (default: the scenario's duration_periods).
        #[arg(long)]
        periods: Option<f64>,
        /// Where the settled heaps are cached (default: $HOME/grainspread-runs/scale-heaps).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Also run the peer (LAMMPS `lmp`, 2 MPI ranks) on the same heaps: wall time per
        /// simulated time unit of both, and the ratio.
        #[arg(long)]
        lammps: bool,
        /// The peer's inputs (in.vibrate, in.common, params.in, quarter/).
        #[arg(long, default_value = "../shared/peer/lammps")]
        peer: PathBuf,
        /// Threads rapier runs on (default: RAYON_NUM_THREADS, else all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Instead of the sizes: speed against error of the levers (time step, hook pairs) on
        /// the largest heap, each from the same settled heap; writes validation/scale_levers.md.
        #[arg(long)]
        levers: bool,
        /// Where the table goes (JSON and plot beside it, same stem).
        #[arg(long, default_value = "validation/scale.md")]
        table: PathBuf,
        /// Override a field of the base scenario for the driven runs, written as in the file
        /// (repeatable; e.g. `--set solver.dt=0.04 --set settle.dt=0.01`). The settled heaps'
        /// cache key does not depend on the driven run's solver, so a heap is shared.
        #[arg(long = "set", value_name = "FIELD.PATH=VALUE")]
        set: Vec<String>,
        /// With --levers: only this lever (by its name in the table; repeatable). The reference
        /// always runs, since the errors are measured against it.
        #[arg(long)]
        lever: Vec<String>,
    },
    /// Many runs of one base scenario with fields varied (a sweep file; docs/sweeps.md): runs
    /// them here --jobs at a time, or writes a Slurm job array (--slurm); `sweep collect DIR`
    /// makes the sweep's table and figures.
    Sweep(grainspread::sweep::SweepArgs),
    /// Speed against error of the droplet run: the settings (dt, substeps, hook mode, plate
    /// representation, y boundary) varied one at a time from the most accurate one, on one
    /// reduced heap; writes <table> (.md), .json and an error-against-cost plot (.svg, .png).
    BenchSettings {
        /// The reference scenario (the most accurate setting).
        #[arg(default_value = "validation/settings/base.ron")]
        scenario: PathBuf,
        /// Driven periods per run (default: the scenario's duration_periods).
        #[arg(long)]
        periods: Option<f64>,
        /// Where the table goes (the plot and JSON beside it, same stem).
        #[arg(long, default_value = "validation/settings_sweep.md")]
        table: PathBuf,
    },
}

fn load(path: &Path) -> Result<(Scenario, String), ExitCode> {
    scenario::load_file(path).map_err(report_scenario_error)
}

/// A scenario file with the command line's `--set` overrides applied (checked like the file);
/// the text returned records them at its end.
fn load_with(path: &Path, sets: &[String]) -> Result<(Scenario, String), ExitCode> {
    let (s, text) = load(path)?;
    let s = scenario::overrides::apply(&s, sets).map_err(report_scenario_error)?;
    Ok((s, scenario::overrides::annotated_source(&text, sets)))
}

/// The embedded default scenario, `scenarios/quick.ron`.
fn quick() -> Result<Scenario, ExitCode> {
    scenario::parse_str(scenario::QUICK_RON, "<embedded scenarios/quick.ron>")
        .map_err(report_scenario_error)
}

fn report_scenario_error(e: ScenarioError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        None => match quick() {
            Ok(s) => run_cmd(
                &s,
                scenario::QUICK_RON,
                &cli.out,
                !cli.quiet,
                cli.force,
                &Chunks::default(),
            ),
            Err(code) => code,
        },
        Some(Command::Run {
            scenario,
            set,
            chunks,
        }) => match load_with(&scenario, &set) {
            Ok((s, text)) => run_cmd(&s, &text, &cli.out, !cli.quiet, cli.force, &chunks),
            Err(code) => code,
        },
        Some(Command::Sweep(args)) => {
            grainspread::sweep::main(args, &cli.out, cli.quiet, cli.force)
        }
        Some(Command::Resume { checkpoint, chunks }) => {
            resume_cmd(&checkpoint, !cli.quiet, &chunks)
        }
        Some(Command::Recover { input, output }) => recover_cmd(&input, output, cli.force),
        Some(Command::Stability { table }) => {
            let report = grainspread::validation::stability::report(|m| eprintln!("{m}"));
            print!("{report}");
            write_table(&table, &report)
        }
        Some(Command::BenchScale {
            scenario,
            grains,
            periods,
            cache,
            lammps,
            peer,
            levers,
            threads,
            table,
            set,
            lever,
        }) => {
            if threads == Some(0) {
                eprintln!("error: --threads 0: at least one thread");
                return ExitCode::from(2);
            }
            let bench = move || {
                if levers {
                    bench_levers_cmd(
                        &scenario,
                        &set,
                        &lever,
                        grains,
                        periods,
                        cache,
                        &levers_table(table),
                    )
                } else {
                    bench_scale_cmd(
                        &scenario, &set, grains, periods, cache, lammps, &peer, &table,
                    )
                }
            };
            match threads {
                // The whole benchmark inside a pool of n threads (rapier uses the caller's pool).
                Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
                    Ok(pool) => pool.install(bench),
                    Err(e) => {
                        eprintln!("error: --threads {n}: {e}");
                        ExitCode::from(1)
                    }
                },
                None => bench(),
            }
        }
        Some(Command::BenchSettings {
            scenario,
            periods,
            table,
        }) => {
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
            print_sweep(grainspread::bench::settings_bench::bench_settings(
                &s,
                &table,
                |m| eprintln!("{m}"),
            ))
        }
        Some(Command::Check { scenario, set }) => match load_with(&scenario, &set) {
            Ok((s, _)) => {
                warn_dt(&s);
                println!("// {}: valid. Resolved scenario:", scenario.display());
                println!("{}", s.to_ron());
                println!("// Derived values:");
                let d = Derived::of(&s);
                println!("{}", serde_json::to_string_pretty(&d).unwrap_or_default());
                let lim = grainspread::scenario::dt_limit::DtLimit::of(&s);
                println!("// Stable time step (solver.dt must not exceed dt):");
                println!("{}", serde_json::to_string_pretty(&lim).unwrap_or_default());
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Some(Command::BenchAnalysis {
            grains,
            log_frames,
            table,
        }) => {
            if grains == 0 || log_frames == 0 {
                eprintln!("error: --grains and --log-frames must be > 0");
                return ExitCode::from(2);
            }
            let report =
                grainspread::bench::analysis_bench::bench_analysis(grains, log_frames, |m| {
                    eprintln!("{m}")
                });
            print!("{report}");
            write_table(&table, &report)
        }
        Some(Command::Validate {
            tier,
            root,
            reuse,
            jobs,
        }) => {
            let dir = cli.out.join(format!("validation-{tier}"));
            match grainspread::validation::validate::validate(
                &root,
                &tier,
                &dir,
                !cli.quiet,
                reuse,
                jobs,
                |m| eprintln!("{m}"),
            ) {
                Ok(v) => {
                    print!("{}", v.table);
                    let passed = v.checks.iter().filter(|c| c.pass).count();
                    println!(
                        "{passed} of {} checks pass; {:.0} s; report {}",
                        v.checks.len(),
                        v.wall_s,
                        dir.join("validation.md").display()
                    );
                    if passed == v.checks.len() {
                        ExitCode::SUCCESS
                    } else {
                        ExitCode::from(1)
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Some(Command::BenchContacts {
            grains,
            steps,
            table,
        }) => {
            use grainspread::bench::contact_bench::{bench_contacts, ContactBenchOptions};
            if grains == 0 || steps == 0 {
                eprintln!("error: --grains and --steps must be > 0");
                return ExitCode::from(2);
            }
            let opts = ContactBenchOptions {
                heap_grains: grains,
                cost_steps: steps,
                progress: !cli.quiet,
                ..Default::default()
            };
            let dir = table
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let (report, plots) = bench_contacts(&opts, dir, |m| eprintln!("{m}"));
            print!("{report}");
            for p in plots {
                eprintln!("plot written to {}", p.display());
            }
            write_table(&table, &report)
        }
        Some(Command::Analyze { logs }) => analyze_cmd(&logs, &cli.out, !cli.quiet),
        Some(Command::Prepare {
            scenario,
            set,
            chunks,
        }) => match load_with(&scenario, &set).and_then(|(s, t)| {
            scenario::check_for_preparation(&s, &t, &scenario.display().to_string())
                .map_err(report_scenario_error)
                .map(|_| s)
        }) {
            Ok(s) => prepare_cmd(&s, &cli.out, !cli.quiet, cli.force, &chunks),
            Err(code) => code,
        },
        Some(Command::Export { input }) => {
            match grainspread::io::export::export(&input, &cli.out) {
                Ok(files) => {
                    println!(
                        "exported {} file(s) into {}",
                        files.len(),
                        cli.out.display()
                    );
                    ExitCode::SUCCESS
                }
                Err(e @ grainspread::io::export::ExportError::Input(_)) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Some(Command::Bench {
            scenario,
            periods,
            table,
        }) => {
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
        Some(Command::BenchPeriodic {
            scenario,
            grains,
            periods,
            table,
        }) => {
            let s = match scenario.map_or_else(quick, |p| load(&p).map(|(s, _)| s)) {
                Ok(s) => s,
                Err(code) => return code,
            };
            if !(periods > 0.0 && periods.is_finite()) || grains == 0 {
                eprintln!("error: --periods {periods} --grains {grains}: both must be > 0");
                return ExitCode::from(2);
            }
            let b = grainspread::bench::periodic_bench::bench_periodic(&s, grains, periods, |m| {
                eprintln!("{m}")
            });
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
            match grainspread::bench::periodic_bench::plot(&b.runs, dir, "periodic_vs_walls") {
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
    }
}

/// Writes a generated table (temporary file, then rename).
fn write_table(table: &Path, report: &str) -> ExitCode {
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

fn analyze_cmd(logs: &[PathBuf], out: &Path, progress: bool) -> ExitCode {
    use grainspread::pipeline::analyze::{across_runs, analyze_log, AnalyzeError};
    let mut reports = Vec::new();
    for log in logs {
        let stem = log
            .file_stem()
            .map_or("log".into(), |s| s.to_string_lossy().to_string());
        let dir = out.join(format!("{stem}.analysis"));
        let bar = grainspread::output::progress::Progress::new(0, progress);
        bar.stage(&format!("analyze {}", log.display()), 0);
        let result = analyze_log(log, &dir, |n| {
            if n % 8 == 0 {
                bar.update(n as u64, format!("{n} frames"));
            }
        });
        bar.done();
        match result {
            Ok((report, files)) => {
                println!("{}: {} frames analysed", log.display(), report.frames);
                print_report(&report);
                println!("wrote {} files in {}", files.len(), dir.display());
                for f in &files {
                    println!("  {}", f.display());
                }
                reports.push(report);
            }
            Err(AnalyzeError::Log(e)) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if reports.len() > 1 {
        let dir = out.join("across_runs");
        match across_runs(&reports, &dir) {
            Ok((plates, files)) => {
                for g in &plates {
                    let f = |l: Option<grainspread::analysis::fit::LineFit>| {
                        l.map_or("(needs 3 runs)".to_string(), |l| {
                            format!(
                                "{:.4} + ({:.4} +/- {:.4}) I",
                                l.intercept, l.slope, l.slope_err
                            )
                        })
                    };
                    println!(
                        "lambda = {}: {} runs; mu(I) = {}; phi(I) = {}",
                        g.lambda,
                        g.runs.len(),
                        f(g.mu_of_i),
                        f(g.phi_of_i)
                    );
                }
                println!("wrote {} files in {}", files.len(), dir.display());
            }
            Err(e) => {
                eprintln!("error: cannot write {}: {e}", dir.display());
                return ExitCode::from(1);
            }
        }
    }
    ExitCode::SUCCESS
}

fn print_report(r: &grainspread::analysis::analyzer::Report) {
    let o = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    if let (Some(a), Some(b)) = (&r.first, &r.last) {
        println!(
            "  H {:.2} -> {:.2} d, W {:.1} -> {:.1} d, phi {} -> {}",
            a.height,
            b.height,
            a.width,
            b.width,
            o(a.phi),
            o(b.phi)
        );
    }
    let sp = &r.spreading;
    let pl = |p: Option<grainspread::analysis::fit::PowerLaw>| {
        p.map_or("-".to_string(), |p| {
            format!("{:.3} +/- {:.3}", p.exponent, p.exponent_err)
        })
    };
    println!(
        "  m = {}, n = {}, automatic break {}",
        pl(sp.first),
        pl(sp.second),
        sp.automatic.map_or("-".to_string(), |b| format!(
            "{:.1} T ({:.3} / {:.3})",
            b.x_break, b.first, b.second
        ))
    );
    println!(
        "  shape index at 3 T {}, at the end {}; mu plateau {}, max {}",
        o(r.shape_at_3t.map(|s| s.1.shape_index)),
        o(r.shape_last.map(|s| s.1.shape_index)),
        o(r.mu_plateau.map(|p| p.mean)),
        o(r.mu_max)
    );
}

/// Warns (on stderr) when solver.dt is beyond the stable limit derived for the scenario.
fn warn_dt(s: &Scenario) {
    let lim = grainspread::scenario::dt_limit::DtLimit::of(s);
    if let Some(w) = lim.warning(s) {
        eprintln!("warning: {w}");
    }
}

fn recover_cmd(input: &Path, output: Option<PathBuf>, force: bool) -> ExitCode {
    use grainspread::output::mcap_check;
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
    if let Err(e) = grainspread::output::preflight::check_output_file(&output, force) {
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

/// The checkpointing of a run from the command line's flags; the error is bad input.
fn checkpointing(
    chunks: &Chunks,
    path: PathBuf,
    output: PathBuf,
    stop: Arc<AtomicBool>,
    started: std::time::Instant,
) -> Result<Checkpointing, String> {
    let max_wall = match &chunks.max_wall {
        Some(t) => Some(checkpoint::parse_duration(t).map_err(|e| format!("--max-wall: {e}"))?),
        None => None,
    };
    if chunks.max_steps == Some(0) {
        return Err("--max-steps: value 0 is out of range; allowed: 1 or more".to_string());
    }
    let m = chunks.checkpoint_every_minutes;
    if !(m.is_finite() && m >= 0.0) {
        return Err(format!(
            "--checkpoint-every-minutes: value {m} is out of range; allowed: [0, inf) (0: off)"
        ));
    }
    let every_wall = (m > 0.0).then(|| std::time::Duration::from_secs_f64(m * 60.0));
    // The same command line resumes (a requeued job runs it again), without --restart.
    let resume_command = std::env::args()
        .filter(|a| a != "--restart")
        .map(|a| shell_quote(&a))
        .collect::<Vec<_>>()
        .join(" ");
    Ok(Checkpointing {
        path,
        output,
        every_wall,
        max_wall,
        max_steps: chunks.max_steps,
        started,
        stop,
        resume_command,
    })
}

fn shell_quote(a: &str) -> String {
    if !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}

fn run_cmd(
    s: &Scenario,
    source: &str,
    out: &Path,
    progress: bool,
    force: bool,
    chunks: &Chunks,
) -> ExitCode {
    let started = std::time::Instant::now();
    warn_dt(s);
    let path = checkpoint::path_for(out, &s.name);
    let opts = match run_options(chunks, &path, out, progress, started) {
        Ok(o) => o,
        Err(code) => return code,
    };
    if !chunks.restart && path.exists() {
        let c = match checkpoint::open(&path, "run", Some(s), chunks.allow_other_build) {
            Ok((c, _)) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        };
        return resume_with(s, &c, &opts);
    }
    let outputs = grainspread::pipeline::run::output_paths(s, out);
    if let Err(e) = grainspread::output::preflight::check_outputs(&outputs, force || chunks.restart)
    {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    finish_run(run(s, source, &opts), &opts)
}

fn resume_cmd(path: &Path, progress: bool, chunks: &Chunks) -> ExitCode {
    let started = std::time::Instant::now();
    let kind = match grainspread::io::checkpoint_file::read(path) {
        Ok(c) => c.header.kind,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if kind == "prepare" {
        return match checkpoint::open(path, "prepare", None, chunks.allow_other_build) {
            Ok((c, s)) => {
                let heap = c.header.out_dir.clone();
                prepare_at(&s, &heap, progress, false, chunks, Some(c))
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        };
    }
    let (c, s) = match checkpoint::open(path, "run", None, chunks.allow_other_build) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let out = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    match run_options(chunks, path, &out, progress, started) {
        Ok(opts) => resume_with(&s, &c, &opts),
        Err(code) => code,
    }
}

/// A run's options from the command line: the signals it stops on and its checkpointing into
/// `path`, outputs in `out`; Err is bad input (reported, exit code 2).
fn run_options(
    chunks: &Chunks,
    path: &Path,
    out: &Path,
    progress: bool,
    started: std::time::Instant,
) -> Result<RunOptions, ExitCode> {
    let (interrupt, stop) = grainspread::pipeline::checkpoint::stop_signals("run");
    let ckpt = checkpointing(chunks, path.to_path_buf(), out.to_path_buf(), stop, started)
        .map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })?;
    Ok(RunOptions {
        out_dir: out.to_path_buf(),
        progress,
        interrupt,
        checkpoints: Some(ckpt),
    })
}

fn resume_with(s: &Scenario, c: &Checkpoint, opts: &RunOptions) -> ExitCode {
    let h = &c.header;
    if h.build_id != checkpoint::build_id() {
        eprintln!(
            "warning: {} was written by another build ({}); the resumed run is not promised to \
             equal the uninterrupted one",
            c.path.display(),
            h.build_id
        );
    }
    eprintln!(
        "resuming '{}' from {}: t/T = {:.3}, step {} ({:.0} s of wall time so far)",
        h.scenario_name,
        c.path.display(),
        h.periods_done,
        h.steps,
        h.wall_s
    );
    finish_run(grainspread::pipeline::run::resume(s, c, opts), opts)
}

/// Prints how a run ended and gives its exit code: 0 done, 75 stopped to be resumed, 130
/// Ctrl-C, 1 the physics failed or an output could not be written, 2 bad input.
fn finish_run(result: Result<RunSummary, RunError>, opts: &RunOptions) -> ExitCode {
    match result {
        Ok(summary) => {
            print!("{summary}");
            let c = opts.checkpoints.as_ref();
            if let (Some(reason), Some(c)) = (&summary.stopped, c) {
                eprintln!(
                    "stopped by {reason} at t/T = {:.3}; checkpoint {}\nresume with: {}\n   (or: grainspread resume {})",
                    summary.periods_done,
                    c.path.display(),
                    c.resume_command,
                    c.path.display()
                );
                ExitCode::from(checkpoint::EXIT_RESUME)
            } else if summary.interrupted {
                if let Some(c) = c {
                    eprintln!(
                        "interrupted at t/T = {:.3}; checkpoint {} (resume with: {})",
                        summary.periods_done,
                        c.path.display(),
                        c.resume_command
                    );
                }
                ExitCode::from(130)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(RunError::Start(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(RunError::Sim { error, summary }) => {
            print!("{summary}");
            eprintln!("error: {error}");
            ExitCode::from(1)
        }
        Err(RunError::Io { error, .. }) if error.kind() == std::io::ErrorKind::InvalidData => {
            // A checkpoint or a stopped run's output that cannot be resumed (it names the file).
            eprintln!("error: {error}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Where a preparation writing the heap `heap` keeps its checkpoint: beside it.
fn prep_checkpoint_path(heap: &Path) -> PathBuf {
    let name = heap
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let stem = name
        .strip_suffix(".heap.json")
        .or_else(|| name.strip_suffix(".json"))
        .unwrap_or(&name);
    heap.with_file_name(format!("{stem}.checkpoint"))
}

fn prepare_cmd(s: &Scenario, out: &Path, progress: bool, force: bool, chunks: &Chunks) -> ExitCode {
    use grainspread::io::heap_file;
    let path = if out.extension().is_some_and(|e| e == "json") {
        out.to_path_buf()
    } else {
        heap_file::cache_path(s, out)
    };
    prepare_at(s, &path, progress, force, chunks, None)
}

/// `prepare` into the heap file `path`, from the checkpoint `from` (a `resume`) or from the one
/// beside the heap, or from the start.
fn prepare_at(
    s: &Scenario,
    path: &Path,
    progress: bool,
    force: bool,
    chunks: &Chunks,
    from: Option<Checkpoint>,
) -> ExitCode {
    use grainspread::pipeline::prepare::{PrepError, PrepOptions};
    use grainspread::pipeline::start::StartError;
    let started = std::time::Instant::now();
    let ck_path = from
        .as_ref()
        .map_or_else(|| prep_checkpoint_path(path), |c| c.path.clone());
    let (interrupt, stop) = grainspread::pipeline::checkpoint::stop_signals("run");
    let ckpt = match checkpointing(chunks, ck_path.clone(), path.to_path_buf(), stop, started) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let from = match from {
        Some(c) => Some(c),
        None if !chunks.restart && ck_path.exists() => {
            match checkpoint::open(&ck_path, "prepare", Some(s), chunks.allow_other_build) {
                Ok((c, _)) => Some(c),
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        None => None,
    };
    if let Some(c) = &from {
        let h = &c.header;
        eprintln!(
            "resuming the preparation of '{}' from {}: stage `{}`, t = {:.2} ({:.0} s of wall time so far)",
            h.scenario_name,
            c.path.display(),
            h.stage.as_deref().unwrap_or("?"),
            h.t,
            h.wall_s
        );
    } else {
        let mut outputs = vec![path.to_path_buf()];
        outputs.extend(grainspread::output::prep_log::paths(path));
        if let Err(e) =
            grainspread::output::preflight::check_outputs(&outputs, force || chunks.restart)
        {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    let resume_command = ckpt.resume_command.clone();
    let opts = PrepOptions {
        progress,
        interrupt,
        checkpoints: Some(ckpt),
    };
    let result = grainspread::pipeline::start::prepare_to_file_from(s, path, &opts, from.as_ref());
    if let Err(e @ StartError::Prep(PrepError::Stopped { .. })) = &result {
        eprintln!(
            "{e}\nresume with: {resume_command}\n   (or: grainspread resume {})",
            ck_path.display()
        );
        return ExitCode::from(e.exit_code());
    }
    match result {
        Ok((heap, _, files)) => {
            let r = &heap.report;
            println!(
                "grainspread prepare '{}': {} grains, protocol: {}",
                s.name,
                heap.grains.len(),
                heap.protocol
            );
            if let Some(stages) = r["stages"].as_array() {
                for st in stages {
                    println!(
                        "  {:<6}: {:8.1} time units, {:7} steps, KE/grain {:.2e}{}, {:.1} s wall",
                        st["name"].as_str().unwrap_or(""),
                        st["time"].as_f64().unwrap_or(0.0),
                        st["steps"].as_u64().unwrap_or(0),
                        st["ke_end"].as_f64().unwrap_or(0.0),
                        if st["converged"].as_bool() == Some(false) {
                            " (NOT converged)"
                        } else {
                            ""
                        },
                        st["wall_s"].as_f64().unwrap_or(0.0)
                    );
                }
            }
            let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "  heap    : W = {:.1} d, H = {:.2} d, flat top {:.1} d, packing fraction {:.3}, slopes {:.1} / {:.1} deg",
                f("width"), f("height"), f("top_width"), f("packing_fraction"), f("slope_left_deg"), f("slope_right_deg")
            );
            println!(
                "  walls   : gap {:.1} d, removed at |x| = {:.1} d; wall time {:.1} s, peak memory {:.0} MiB",
                f("wall_gap"), f("walls_removed_at"), f("wall_s"), f("peak_memory_mib")
            );
            for p in files {
                println!("  wrote {}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// `grainspread bench-scale`: see the command's help.
#[allow(clippy::too_many_arguments)]
fn bench_scale_cmd(
    scenario: &Path,
    set: &[String],
    grains: Vec<u64>,
    periods: Option<f64>,
    cache: Option<PathBuf>,
    lammps: bool,
    peer: &Path,
    table: &Path,
) -> ExitCode {
    use grainspread::bench::scale_bench;
    let mut base = match load_with(scenario, set) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    // The heaps are settled with the base as written; --set changes the driven runs only.
    let settled_with = match load(scenario) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    if let Some(p) = periods {
        if !(p > 0.0 && p.is_finite()) {
            eprintln!("error: --periods {p}: must be a number > 0");
            return ExitCode::from(2);
        }
        base.duration_periods = p;
    }
    let sizes = if grains.is_empty() {
        scale_bench::DEFAULT_SIZES.to_vec()
    } else {
        grains
    };
    for &n in &sizes {
        if let Err(code) = sized_scenario(&base, n, scenario) {
            return code;
        }
    }
    let peer_setup = if lammps {
        match grainspread::bench::peer_bench::Peer::find(peer) {
            Ok(p) => Some(p),
            Err(e) => {
                eprintln!("error: --lammps: {e}");
                return ExitCode::from(2);
            }
        }
    } else {
        None
    };
    let cache = cache.unwrap_or_else(default_scale_cache);
    let wall0 = std::time::Instant::now();
    let mut rows = Vec::new();
    for &n in &sizes {
        match scale_bench::measure(&base, &settled_with, n, &cache, |m| eprintln!("{m}")) {
            Ok(r) => rows.push(r),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    let mut peer_md = String::new();
    let mut peer_json = serde_json::Value::Null;
    if let Some(p) = peer_setup {
        match p.compare(&base, &rows, &cache, |m| eprintln!("{m}")) {
            Ok((md, json)) => {
                peer_md = md;
                peer_json = json;
            }
            Err(e) => {
                eprintln!("error: the peer comparison failed: {e}");
                return ExitCode::from(1);
            }
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    let mut command = "grainspread bench-scale".to_string();
    for &n in &sizes {
        if !scale_bench::DEFAULT_SIZES.contains(&n) || sizes.len() < 3 {
            command.push_str(&format!(" --grains {n}"));
        }
    }
    if let Some(p) = periods {
        command.push_str(&format!(" --periods {p}"));
    }
    if lammps {
        command.push_str(" --lammps");
    }
    for f in set {
        command.push_str(&format!(" --set {f}"));
    }
    let md = scale_bench::render(&base, &rows, &peer_md, wall, &command);
    let json = serde_json::json!({
        "base": scenario.display().to_string(), "command": command, "wall_s": wall,
        "rows": rows, "peer": peer_json,
    });
    print!("{md}");
    match scale_bench::write_outputs(table, &md, &json, &rows) {
        Ok(files) => {
            for f in files {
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

/// Where bench-scale caches its settled heaps by default: $HOME/grainspread-runs/scale-heaps.
fn default_scale_cache() -> PathBuf {
    std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir)
        .join("grainspread-runs")
        .join("scale-heaps")
}

/// `grainspread bench-scale --levers`: the levers on one heap (the largest --grains, default
/// 47,000), each for --periods periods (default 10) from the same settled heap.
fn bench_levers_cmd(
    scenario: &Path,
    set: &[String],
    only: &[String],
    grains: Vec<u64>,
    periods: Option<f64>,
    cache: Option<PathBuf>,
    table: &Path,
) -> ExitCode {
    use grainspread::bench::{scale_bench, settings_bench};
    let mut base = match load_with(scenario, set) {
        Ok((s, _)) => s,
        Err(code) => return code,
    };
    let p = periods.unwrap_or(10.0);
    if !(p > 0.0 && p.is_finite()) {
        eprintln!("error: --periods {p}: must be a number > 0");
        return ExitCode::from(2);
    }
    base.duration_periods = p;
    let n = grains.iter().copied().max().unwrap_or(47_000);
    let s = match sized_scenario(&base, n, scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut levers = scale_bench::levers();
    if !only.is_empty() {
        for o in only {
            if !levers.iter().any(|l| l.name == o) {
                let names: Vec<&str> = levers.iter().map(|l| l.name).collect();
                eprintln!("error: --lever {o:?}: no such lever; the levers: {names:?}");
                return ExitCode::from(2);
            }
        }
        // The reference (first) always runs, and so does the setting a chosen noise floor is
        // measured against: the errors are measured against them.
        let against: Vec<&str> = levers
            .iter()
            .filter(|l| only.iter().any(|o| o == l.name))
            .filter_map(|l| l.against)
            .collect();
        let mut k = 0;
        levers.retain(|l| {
            k += 1;
            k == 1 || only.iter().any(|o| o == l.name) || against.contains(&l.name)
        });
    }
    for l in &levers {
        let mut t = s.clone();
        (l.apply)(&mut t);
        t.start = grainspread::scenario::Start::HeapFile(String::new());
        if let Err((field, message)) = scenario::check_ranges(&t) {
            eprintln!("error: lever {}: {field}: {message}", l.name);
            return ExitCode::from(2);
        }
    }
    let wall0 = std::time::Instant::now();
    let cache = cache.unwrap_or_else(default_scale_cache);
    // The heap is settled with the base as written; --set changes the driven runs only.
    let settled_with = match load(scenario).and_then(|(b, _)| sized_scenario(&b, n, scenario)) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let heap =
        match scale_bench::cached_settled_heap(&settled_with, &cache, &mut |m| eprintln!("{m}")) {
            Ok((h, _, _)) => h,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        };
    let what = format!("Speed against error of the levers at scale ({n} grains)");
    print_sweep(settings_bench::sweep(
        &s,
        &heap,
        &levers,
        table,
        &what,
        wall0,
        |m| eprintln!("{m}"),
    ))
}

/// Prints a speed-against-error sweep's table and files (exit 0), or its error (exit 1).
fn print_sweep(res: Result<grainspread::bench::settings_bench::Sweep, String>) -> ExitCode {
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

/// The levers' table: validation/scale_levers.md unless --table names another.
fn levers_table(table: PathBuf) -> PathBuf {
    if table == Path::new("validation/scale.md") {
        PathBuf::from("validation/scale_levers.md")
    } else {
        table
    }
}

/// bench-scale's base scenario with `n` grains, or exit code 2 with the reason (`--grains 0`, a
/// heap that does not fit the box, ...).
fn sized_scenario(base: &Scenario, n: u64, file: &Path) -> Result<Scenario, ExitCode> {
    use grainspread::bench::scale_bench;
    if n == 0 {
        eprintln!("error: --grains 0: a heap needs at least one grain");
        return Err(ExitCode::from(2));
    }
    let s = scale_bench::sized(base, n);
    if let Err((field, message)) = scenario::check_ranges(&s) {
        eprintln!(
            "error: --grains {n} with {}: {field}: {message}",
            file.display()
        );
        return Err(ExitCode::from(2));
    }
    Ok(s)
}
