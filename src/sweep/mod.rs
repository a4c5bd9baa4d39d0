//! `grainspread sweep`: many runs of one base scenario with some fields varied (docs/sweeps.md).
//!
//! `plan` reads a sweep file and expands it into one scenario per point (named by its content
//! hash); `runner` runs the points here, `jobs` at a time; `slurm` writes (and submits) them as a
//! Slurm job array; `collect` makes the sweep's table and figures from the finished points.

pub mod collect;
pub mod plan;
pub mod runner;
pub mod slurm;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `grainspread sweep`'s arguments.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The sweep file (RON; docs/sweeps.md). Its points go into `<--out>/<sweep name>/`.
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Points side by side, each on one thread (results bit-identical to a one-thread run);
    /// default: one per core. 1: one after another on all threads.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Refuse a sweep of more points than this unless --yes is given.
    #[arg(long, default_value_t = 1000)]
    pub max_points: usize,
    /// Run a sweep larger than --max-points.
    #[arg(long)]
    pub yes: bool,
    #[command(flatten)]
    pub chunks: crate::pipeline::chunk_flags::Chunks,
    /// Write a Slurm job array (one task per unfinished point) and a collection job, and
    /// submit them with sbatch.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: write the scripts only (no sbatch).
    #[arg(long)]
    pub dry_run: bool,
    /// With --slurm: the partition (default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
    /// With --slurm: time per task (chunk), `HH:MM:SS` or e.g. `2h30m`; default from the measured
    /// cost in validation/speed/scale.json, else 02:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// With --slurm: memory per task.
    #[arg(long, default_value = "4G")]
    pub mem: String,
    /// With --slurm: CPUs per task (each run's threads).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
}

#[derive(clap::Subcommand, Debug)]
pub enum SweepAction {
    /// The sweep's table (Markdown, CSV) and figures from its finished points, in DIR/collected/.
    Collect {
        /// The sweep folder (`<--out>/<sweep name>`).
        dir: PathBuf,
    },
}

fn bad(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

/// Runs `grainspread sweep` (global flags: `out`, `quiet`, `force`); the exit code as for `run`:
/// 0 done, 75 points left to resume, 130 Ctrl-C, 1 a point failed, 2 bad input.
pub fn main(args: SweepArgs, out: &Path, quiet: bool, force: bool) -> ExitCode {
    if let Some(SweepAction::Collect { dir }) = &args.action {
        return collect_cmd(dir, quiet);
    }
    let Some(file) = &args.sweep else {
        return bad("name a sweep file: grainspread sweep SWEEP.ron");
    };
    if args.dry_run && !args.slurm {
        return bad(
            "--dry-run goes with --slurm (it writes the Slurm scripts without submitting them)",
        );
    }
    if args.jobs == Some(0) {
        return bad("--jobs 0: at least one");
    }
    if args.cpus_per_task == 0 {
        return bad("--cpus-per-task 0: at least one");
    }
    let (max_wall, checkpoint_every) = match crate::pipeline::checkpoint::chunk_limits(
        args.chunks.max_wall.as_deref(),
        args.chunks.max_steps,
        args.chunks.checkpoint_every_minutes,
    ) {
        Ok(limits) => limits,
        Err(e) => return bad(e),
    };
    let parsed = match plan::read(file) {
        Ok(f) => f,
        Err(e) => return bad(e),
    };
    let limit = (!args.yes).then_some(args.max_points);
    let plan = match plan::expand(parsed, limit) {
        Ok(p) => p,
        Err(e) => return bad(e),
    };
    let slurm_opts = if args.slurm {
        let time = match &args.time {
            Some(t) => match slurm::parse_time(t) {
                Ok(t) => t,
                Err(e) => return bad(e),
            },
            None => match slurm::time_from_cost(
                &plan,
                Path::new("validation/speed/scale.json"),
                args.cpus_per_task,
            ) {
                Some((t, est)) => {
                    eprintln!(
                        "sweep: --time {t} per task (longest point estimated at {:.0} min on {} CPU(s) from validation/speed/scale.json)",
                        est / 60.0,
                        args.cpus_per_task
                    );
                    t
                }
                None => slurm::DEFAULT_TIME.to_string(),
            },
        };
        Some(slurm::SlurmOptions {
            partition: args.partition.clone(),
            time,
            mem: args.mem.clone(),
            cpus_per_task: args.cpus_per_task,
            max_wall: args.chunks.max_wall.clone(),
            max_steps: args.chunks.max_steps,
        })
    } else {
        None
    };
    let dir = out.join(&plan.file.name);
    if let Err(e) = plan.write(&dir) {
        eprintln!(
            "error: cannot write the sweep's points into {}: {e}",
            dir.display()
        );
        return ExitCode::from(1);
    }
    let axes_text = plan
        .file
        .axes
        .iter()
        .map(|a| format!("{} ({})", a.field.text, a.values.len()))
        .collect::<Vec<_>>();
    println!(
        "sweep {}: {} points ({} of {}), scenarios in {}",
        plan.file.name,
        plan.points.len(),
        match plan.file.combine {
            plan::Combine::Product => "product",
            plan::Combine::Zip => "zip",
        },
        axes_text.join(match plan.file.combine {
            plan::Combine::Product => " x ",
            plan::Combine::Zip => ", ",
        }),
        dir.join("points").display()
    );
    if let Some(o) = slurm_opts {
        return slurm_cmd(&plan, &dir, &o, args.dry_run);
    }
    let (interrupt, stop) = crate::pipeline::checkpoint::stop_signals("sweep");
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let resume_command = std::env::args()
        .filter(|a| a != "--restart")
        .collect::<Vec<_>>()
        .join(" ");
    let opts = runner::RunnerOptions {
        jobs,
        progress: !quiet,
        force,
        restart: args.chunks.restart,
        allow_other_build: args.chunks.allow_other_build,
        max_wall,
        max_steps: args.chunks.max_steps,
        checkpoint_every,
        stop,
        interrupt,
        resume_command: resume_command.clone(),
    };
    let result = runner::run_points(&plan, &dir, &opts, |m| eprintln!("{m}"));
    let axes: Vec<String> = plan
        .file
        .axes
        .iter()
        .map(|a| a.field.text.clone())
        .collect();
    print!("{}", result.table(&axes));
    let code = result.exit_code();
    let count = |f: &dyn Fn(&runner::Outcome) -> bool| {
        result.points.iter().filter(|p| f(&p.outcome)).count()
    };
    use runner::Outcome as O;
    println!(
        "sweep {}: {} done now, {} finished before, {} failed, {} left to resume; {:.0} s; outputs in {}",
        plan.file.name,
        count(&|o| matches!(o, O::Done { .. })),
        count(&|o| *o == O::Skipped),
        count(&|o| matches!(o, O::Failed(_) | O::SkippedFailed(_))),
        count(&|o| matches!(o, O::Stopped(_) | O::NotStarted | O::Interrupted)),
        result.wall_s,
        dir.display()
    );
    match code {
        0 => println!(
            "collect the results with: grainspread sweep collect {}",
            dir.display()
        ),
        75 | 130 => eprintln!("go on with: {resume_command}"),
        _ => {}
    }
    ExitCode::from(code)
}

fn slurm_cmd(plan: &plan::Plan, dir: &Path, o: &slurm::SlurmOptions, dry_run: bool) -> ExitCode {
    let todo: Vec<usize> = (0..plan.points.len())
        .filter(|&k| {
            !matches!(
                runner::state_of(dir, &plan.points[k].name),
                runner::State::Finished
            )
        })
        .collect();
    if todo.is_empty() {
        println!(
            "every point is finished; collect with: grainspread sweep collect {}",
            dir.display()
        );
        return ExitCode::SUCCESS;
    }
    let scripts = match slurm::write(plan, &todo, dir, o) {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "error: cannot write the Slurm scripts into {}: {e}",
                dir.join("slurm").display()
            );
            return ExitCode::from(1);
        }
    };
    println!(
        "wrote {} ({} array tasks, --time {} --mem {} --cpus-per-task {}), {} and {}",
        scripts.array.display(),
        scripts.tasks,
        o.time,
        o.mem,
        o.cpus_per_task,
        scripts.collect.display(),
        scripts.submit.display()
    );
    if dry_run {
        println!(
            "--dry-run: nothing submitted; submit with {}",
            scripts.submit.display()
        );
        return ExitCode::SUCCESS;
    }
    match slurm::submit(&scripts) {
        Ok((array, collect)) => {
            println!("submitted: array job {array}, collection job {collect} (afterok:{array})");
            ExitCode::SUCCESS
        }
        Err((code, m)) => {
            eprintln!("error: {m}");
            ExitCode::from(code)
        }
    }
}

fn collect_cmd(dir: &Path, quiet: bool) -> ExitCode {
    match collect::collect(dir, |m| {
        if !quiet {
            eprintln!("{m}")
        }
    }) {
        Ok(c) => {
            print!("{}", c.markdown);
            for f in &c.files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err((code, m)) => {
            eprintln!("error: {m}");
            ExitCode::from(code)
        }
    }
}
