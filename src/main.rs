//! The `grainspread` command: a thin binary over the library.

use clap::{Parser, Subcommand};
use grainspread::commands::chunks::Chunks;
use grainspread::commands::run::{resume_cmd, run_cmd};
use grainspread::commands::{
    analyze, bench, bench_scale, compare, dt_rule, files, prepare, validate,
};
use grainspread::commands::{load_with, quick, report_scenario_error};
use grainspread::scenario;
use std::path::PathBuf;
use std::process::ExitCode;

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

#[derive(Subcommand)]
enum RelayAction {
    /// A preparation's or a run's checkpoint as a relay (replaces RELAY only with --force).
    Pack { checkpoint: PathBuf, relay: PathBuf },
    /// A relay as a checkpoint of this build: a preparation's, `<stem>.checkpoint` for the heap
    /// `<stem>.heap.json`; a run's, `<name>.checkpoint` in the run's new folder, with the files
    /// it carried (replaces CHECKPOINT or a run's outputs only with --force).
    Unpack { relay: PathBuf, checkpoint: PathBuf },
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
        #[arg(long, default_value = "validation/speed/plate_representation.md")]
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
        #[arg(long, default_value = "validation/speed/analysis_speed.md")]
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
        /// Only the tier's scenarios whose name contains one of these (comma-separated), e.g.
        /// `--only gamma_1.10,gamma_2.47`; the checks across runs use those runs only. The peer
        /// tier: the cases whose name begins with one (`gamma1.10`, `small`, `gamma2.47-s2`).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Peer tier only: make the peer's references of the selected cases with LAMMPS (`lmp`
        /// and `mpirun` on PATH; 2 ranks) into validation/peer/quarter/, instead of comparing.
        #[arg(long)]
        lammps: bool,
    },
    /// Set a candidate run beside a reference run, period by period (H, W, phi and the exponents
    /// m and n), with the noise of the reference from a second realisation of it (another heap
    /// seed); e.g. Ly = 5 d against 10 d. Reads `analyze`'s folders (`<name>.analysis/`); writes
    /// <out>/<name>/comparison.md, comparison.json, periods.csv and the figures.
    Compare {
        /// The reference run's analysis folder.
        #[arg(long)]
        reference: PathBuf,
        /// The run held against it.
        #[arg(long)]
        candidate: PathBuf,
        /// A second realisation of the reference (another seed): its difference from the
        /// reference is the noise the candidate is judged against. May be given again: the
        /// noise is then the widest of them.
        #[arg(long)]
        noise: Vec<PathBuf>,
        /// Whole periods compared (default: as many as the shortest run covers).
        #[arg(long)]
        periods: Option<usize>,
        /// The folder in --out the comparison goes to.
        #[arg(long, default_value = "comparison")]
        name: String,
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
        /// Instead of the protocol: this prepared heap (of the same box and grain count, on
        /// another plate) put onto the scenario's plate, its grains shifted as one in z to rest
        /// on it, then relaxed there (the protocol's final stage; docs/preparation.md).
        #[arg(long, value_name = "HEAP")]
        reseat_from: Option<PathBuf>,
        #[command(flatten)]
        chunks: Chunks,
    },
    /// Carry a preparation or a run to another machine: `relay pack CHECKPOINT RELAY` writes its
    /// state in a few MB (grains' poses and velocities, walls or plate, stage or the run's loop
    /// and outputs; no contacts), `relay unpack RELAY CHECKPOINT` rebuilds a checkpoint of this
    /// build from it (docs/long-runs.md, "Relays").
    Relay {
        #[command(subcommand)]
        action: RelayAction,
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
    /// The time step's evidence (scripts/dt-rule.sh's kept comparisons) judged by its criteria:
    /// overlap, H / W / phi / mu within the noise, m and n; the step accepted at each Gamma.
    DtRule {
        /// The folder of g<Gamma>/ evidence.
        #[arg(long, default_value = "validation/speed/dt_rule")]
        evidence: PathBuf,
        /// Where the table goes.
        #[arg(long, default_value = "validation/speed/dt_rule/rule.md")]
        table: PathBuf,
        /// Where the rule goes (embedded in the next build).
        #[arg(long, default_value = "scenarios/rules/dt_rule.ron")]
        rule: PathBuf,
    },
    /// The hard cases (shaking hard, tiny bumps, deep piles, fast impacts, large time steps,
    /// watchdog and CCD cost); prints a table and writes it to validation/stability.md.
    Stability {
        /// Where the table goes.
        #[arg(long, default_value = "validation/stability/stability.md")]
        table: PathBuf,
    },
    /// The plate contact isolated: 1, 3 and 10 layers of grains on the vibrated plate at three
    /// Gamma, in grainspread and (with --lammps) the peer from one data file; writes
    /// validation/peer/basal/basal.md, .json and figures beside it.
    BenchBasal(grainspread::commands::bench_basal::BasalArgs),
    /// Contact fidelity: every single-collision case against the soft-sphere reference for a
    /// grid of dt x substeps x hook modes, with the cost on a dense heap; writes
    /// validation/contacts/contact_fidelity.md and validation/contacts/contact_fidelity.svg/.png.
    BenchContacts {
        /// Grains of the dense heap the cost is measured on.
        #[arg(long, default_value_t = 5000)]
        grains: u64,
        /// Timed steps per setting on the heap.
        #[arg(long, default_value_t = 40)]
        steps: usize,
        /// Where the table goes (the plot goes beside it).
        #[arg(long, default_value = "validation/contacts/contact_fidelity.md")]
        table: PathBuf,
        /// Time steps of the grid, in sqrt(d/g) (repeat; default 0.005, 0.01, 0.02).
        #[arg(long = "dt", value_name = "DT")]
        dts: Vec<f64>,
        /// Substeps of the grid (repeat; default 1, 2, 4, 8).
        #[arg(long = "substeps", value_name = "N")]
        substeps: Vec<u32>,
        /// Change a field of the scenario the cases run in (the embedded quick scenario), as in
        /// the file: --set solver.contact_damping=2 (repeat). dt and substeps come from the grid.
        #[arg(long = "set", value_name = "FIELD.PATH=VALUE")]
        set: Vec<String>,
    },
    /// The periodic y boundary against the walls (same heap and drive): cost table
    /// (validation/speed/periodic_cost.md), W, H, phi of both (periodic_vs_walls.md beside it) and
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
        #[arg(long, default_value = "validation/speed/periodic_cost.md")]
        table: PathBuf,
    },
    /// Cost of the driven run at the study's scale: heaps of the study's shape at 5,000, 20,000
    /// and 47,000 grains (settled once, cached), driven a few periods, timed stage by stage;
    /// writes validation/speed/scale.md, .json and a plot of cost against grains (.svg, .png).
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
        /// The peer's inputs (in.vibrate, in.common, params.in; its heap in ../quarter/).
        #[arg(long, default_value = "validation/peer/lammps")]
        peer: PathBuf,
        /// Threads rapier runs on (default: RAYON_NUM_THREADS, else all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Instead of the sizes: speed against error of the levers (time step, hook pairs) on
        /// the largest heap, each from the same settled heap; writes validation/scale_levers.md.
        #[arg(long)]
        levers: bool,
        /// Where the table goes (JSON and plot beside it, same stem).
        #[arg(long, default_value = "validation/speed/scale.md")]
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
        #[arg(long, default_value = "validation/speed/settings_sweep.md")]
        table: PathBuf,
    },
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
        Some(Command::Recover { input, output }) => files::recover_cmd(&input, output, cli.force),
        Some(Command::Stability { table }) => validate::stability_cmd(table),
        Some(Command::DtRule {
            evidence,
            table,
            rule,
        }) => dt_rule::dt_rule_cmd(&evidence, &table, &rule),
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
        }) => bench_scale::bench_scale_or_levers(
            scenario, grains, periods, cache, lammps, peer, levers, threads, table, set, lever,
        ),
        Some(Command::BenchSettings {
            scenario,
            periods,
            table,
        }) => bench::bench_settings_cmd(scenario, periods, table),
        Some(Command::Check { scenario, set }) => files::check_cmd(scenario, set),
        Some(Command::BenchAnalysis {
            grains,
            log_frames,
            table,
        }) => bench::bench_analysis_cmd(grains, log_frames, table),
        Some(Command::Validate {
            tier,
            root,
            reuse,
            jobs,
            only,
            lammps,
        }) => validate::validate_cmd(tier, root, reuse, jobs, &only, lammps, &cli.out, !cli.quiet),
        Some(Command::BenchContacts {
            grains,
            steps,
            table,
            dts,
            substeps,
            set,
        }) => bench::bench_contacts_cmd(
            bench::ContactsGrid {
                grains,
                steps,
                dts,
                substeps,
                set,
            },
            table,
            !cli.quiet,
        ),
        Some(Command::Compare {
            reference,
            candidate,
            noise,
            periods,
            name,
        }) => compare::compare_cmd(&reference, &candidate, &noise, periods, &name, &cli.out),
        Some(Command::Analyze { logs }) => analyze::analyze_cmd(&logs, &cli.out, !cli.quiet),
        Some(Command::Prepare {
            scenario,
            set,
            reseat_from,
            chunks,
        }) => match load_with(&scenario, &set).and_then(|(s, t)| {
            scenario::check_for_preparation(&s, &t, &scenario.display().to_string())
                .map_err(report_scenario_error)
                .map(|_| s)
        }) {
            Ok(s) => prepare::prepare_cmd(
                &s,
                &cli.out,
                !cli.quiet,
                cli.force,
                &chunks,
                reseat_from.as_deref(),
            ),
            Err(code) => code,
        },
        Some(Command::Relay { action }) => match action {
            RelayAction::Pack { checkpoint, relay } => {
                grainspread::commands::relay::pack_cmd(&checkpoint, &relay, cli.force)
            }
            RelayAction::Unpack { relay, checkpoint } => {
                grainspread::commands::relay::unpack_cmd(&relay, &checkpoint, cli.force)
            }
        },
        Some(Command::Export { input }) => files::export_cmd(input, &cli.out),
        Some(Command::Bench {
            scenario,
            periods,
            table,
        }) => bench::plate_bench_cmd(scenario, periods, table),
        Some(Command::BenchPeriodic {
            scenario,
            grains,
            periods,
            table,
        }) => bench::bench_periodic_cmd(scenario, grains, periods, table),
        Some(Command::BenchBasal(args)) => {
            grainspread::commands::bench_basal::bench_basal_cmd(args, &cli.out)
        }
    }
}
