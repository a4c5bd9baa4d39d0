//! `grainspread run` and `grainspread resume`: a run with its checkpoints and limits, how it
//! ended, and its exit code.

use super::chunks::{checkpointing, Chunks};
use super::prepare::prepare_at;
use super::warn_dt;
use crate::io::checkpoint_file::Checkpoint;
use crate::output::summary::RunSummary;
use crate::pipeline::checkpoint::{self};
use crate::pipeline::run::{run, RunError, RunOptions};
use crate::scenario::Scenario;
use std::path::Path;
use std::process::ExitCode;

pub fn run_cmd(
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
    let resume = !chunks.restart && path.exists();
    let replace = force || chunks.restart;
    match crate::pipeline::run::begin(s, out, &path, resume, chunks.allow_other_build, replace) {
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Ok(Some(c)) => resume_with(s, &c, &opts),
        Ok(None) => finish_run(run(s, source, &opts), &opts),
    }
}

pub fn resume_cmd(path: &Path, progress: bool, chunks: &Chunks) -> ExitCode {
    let started = std::time::Instant::now();
    let kind = match crate::io::checkpoint_file::read(path) {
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
                prepare_at(&s, &heap, progress, false, chunks, Some(c), None)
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
pub fn run_options(
    chunks: &Chunks,
    path: &Path,
    out: &Path,
    progress: bool,
    started: std::time::Instant,
) -> Result<RunOptions, ExitCode> {
    let (interrupt, stop) = crate::pipeline::checkpoint::stop_signals("run");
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

pub fn resume_with(s: &Scenario, c: &Checkpoint, opts: &RunOptions) -> ExitCode {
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
    finish_run(crate::pipeline::run::resume(s, c, opts), opts)
}

/// Prints how a run ended and gives its exit code: 0 done, 75 stopped to be resumed, 130
/// Ctrl-C, 1 the physics failed or an output could not be written, 2 bad input.
pub fn finish_run(result: Result<RunSummary, RunError>, opts: &RunOptions) -> ExitCode {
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
