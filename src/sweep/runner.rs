//! Running a sweep's points on this machine: `jobs` at a time, each on a one-thread pool (as
//! `validate --jobs`), skipping points already finished and resuming those with a checkpoint,
//! with one progress display for the whole sweep and a summary at the end.
//!
//! Every point runs exactly as `grainspread run <dir>/points/<name>.ron --out <dir>` would (the
//! same scenario text, outputs and checkpoint `<dir>/<name>.checkpoint`), so a point may be run,
//! stopped and resumed by either.

use super::plan::{Plan, Point};
use crate::output::progress::Progress;
use crate::output::summary::RunSummary;
use crate::pipeline::checkpoint::{self, Checkpointing};
use crate::pipeline::run::{self, RunError, RunOptions};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Where a point stands before the sweep runs it.
#[derive(Debug, Clone, PartialEq)]
pub enum State {
    /// Its summary is there, with no checkpoint and no error: nothing to do.
    Finished,
    /// It ended with an error (the physics failed); not run again without `--force`.
    Failed(String),
    /// It has a checkpoint: it goes on from it.
    Checkpoint,
    /// Not started.
    New,
}

/// The state of point `name` in the sweep folder `dir`.
pub fn state_of(dir: &Path, name: &str) -> State {
    if checkpoint::path_for(dir, name).exists() {
        return State::Checkpoint;
    }
    let summary = dir.join(format!("{name}.summary.json"));
    match std::fs::read_to_string(&summary)
        .ok()
        .and_then(|t| serde_json::from_str::<RunSummary>(&t).ok())
    {
        Some(s) if s.error.is_some() => State::Failed(s.error.unwrap_or_default()),
        Some(s) if s.stopped.is_none() && !s.interrupted => State::Finished,
        Some(_) | None => State::New,
    }
}

/// How the sweep runs its points.
#[derive(Clone)]
pub struct RunnerOptions {
    /// Points side by side (each on one thread); 1: one after another on all threads.
    pub jobs: usize,
    pub progress: bool,
    /// Run failed points again and replace stray outputs.
    pub force: bool,
    /// Start every point over, even from a checkpoint.
    pub restart: bool,
    pub allow_other_build: bool,
    /// Stop every point at the next step after this wall time since the sweep started (each
    /// writes its checkpoint); points not started by then are left for the next call.
    pub max_wall: Option<Duration>,
    /// Stop every point after this many steps of this call (each writes its checkpoint).
    pub max_steps: Option<u64>,
    /// A checkpoint every this much wall time per point.
    pub checkpoint_every: Option<Duration>,
    /// Set by SIGTERM / SIGUSR1: stop every point with a checkpoint.
    pub stop: Arc<AtomicBool>,
    /// Set by Ctrl-C: finish every point's files with a checkpoint.
    pub interrupt: Arc<AtomicBool>,
    /// The command line that goes on with the sweep (printed when it stops).
    pub resume_command: String,
}

/// How one point ended in this call.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Finished before this call: skipped.
    Skipped,
    /// Failed before this call: skipped (run again with --force).
    SkippedFailed(String),
    /// Run to its end now (from the start or from a checkpoint).
    Done { resumed: bool },
    /// Stopped to be resumed (checkpoint written).
    Stopped(String),
    /// Ctrl-C: files finished, checkpoint written.
    Interrupted,
    /// Not started: the sweep was stopped before its turn.
    NotStarted,
    /// The run failed (physics, an output, bad input such as a checkpoint of another build).
    Failed(String),
}

/// One point's line in the sweep's summary.
#[derive(Debug, Clone)]
pub struct PointResult {
    pub name: String,
    pub values: Vec<(String, String)>,
    pub outcome: Outcome,
    /// Wall seconds this call spent on the point.
    pub wall_s: f64,
    /// Width at the start and the end (d), from the point's summary, when there is one.
    pub width: Option<(f64, f64)>,
}

/// What the sweep did.
#[derive(Debug, Clone)]
pub struct SweepRun {
    pub points: Vec<PointResult>,
    pub wall_s: f64,
}

impl SweepRun {
    /// The exit code: 130 after Ctrl-C, 75 when points are left to resume, 1 when a point failed
    /// (now or before), else 0.
    pub fn exit_code(&self) -> u8 {
        let any = |f: &dyn Fn(&Outcome) -> bool| self.points.iter().any(|p| f(&p.outcome));
        if any(&|o| *o == Outcome::Interrupted) {
            130
        } else if any(&|o| matches!(o, Outcome::Stopped(_) | Outcome::NotStarted)) {
            checkpoint::EXIT_RESUME
        } else if any(&|o| matches!(o, Outcome::Failed(_) | Outcome::SkippedFailed(_))) {
            1
        } else {
            0
        }
    }

    /// The summary table (Markdown).
    pub fn table(&self, axes: &[String]) -> String {
        let mut t = format!(
            "| # | point | {} | result | wall s | W start -> end (d) |\n|---|---|{}---|---|---|\n",
            axes.join(" | "),
            "---|".repeat(axes.len())
        );
        for (k, p) in self.points.iter().enumerate() {
            let what = match &p.outcome {
                Outcome::Skipped => "finished before (skipped)".to_string(),
                Outcome::SkippedFailed(e) => {
                    format!("FAILED before (skipped; --force reruns): {e}")
                }
                Outcome::Done { resumed: false } => "done".into(),
                Outcome::Done { resumed: true } => "done (resumed)".into(),
                Outcome::Stopped(r) => format!("stopped by {r}; checkpoint written"),
                Outcome::Interrupted => "interrupted; checkpoint written".into(),
                Outcome::NotStarted => "not started".into(),
                Outcome::Failed(e) => format!("FAILED: {e}"),
            };
            t.push_str(&format!(
                "| {} | {} | {} | {} | {:.0} | {} |\n",
                k + 1,
                p.name,
                p.values
                    .iter()
                    .map(|v| v.1.replace('|', "\\|"))
                    .collect::<Vec<_>>()
                    .join(" | "),
                what.replace('|', "\\|"),
                p.wall_s,
                p.width
                    .map_or("-".into(), |(a, b)| format!("{a:.1} -> {b:.1}"))
            ));
        }
        t
    }
}

fn width_of(dir: &Path, name: &str) -> Option<(f64, f64)> {
    let t = std::fs::read_to_string(dir.join(format!("{name}.summary.json"))).ok()?;
    let s: RunSummary = serde_json::from_str(&t).ok()?;
    Some((s.start.width, s.end.width))
}

/// Runs the points of `plan` whose outputs are not finished in `dir` (the point files must have
/// been written there by `Plan::write`); `say` gets one line per event.
pub fn run_points(
    plan: &Plan,
    dir: &Path,
    opts: &RunnerOptions,
    say: impl Fn(&str) + Sync,
) -> SweepRun {
    let t0 = Instant::now();
    let states: Vec<State> = plan
        .points
        .iter()
        .map(|p| match state_of(dir, &p.name) {
            State::Checkpoint if opts.restart => State::New,
            State::Failed(_) | State::Finished if opts.restart => State::New,
            State::Failed(_) if opts.force => State::New,
            s => s,
        })
        .collect();
    let todo: Vec<usize> = (0..plan.points.len())
        .filter(|&k| matches!(states[k], State::New | State::Checkpoint))
        .collect();
    let total = plan.points.len();
    let before = total - todo.len();
    say(&format!(
        "sweep {}: {total} points: {} finished before, {} to resume from a checkpoint, {} to run; {} at a time",
        plan.file.name,
        states.iter().filter(|s| **s == State::Finished).count(),
        states.iter().filter(|s| **s == State::Checkpoint).count(),
        states.iter().filter(|s| **s == State::New).count(),
        opts.jobs.max(1).min(todo.len().max(1))
    ));
    if before > 0 {
        for (k, s) in states.iter().enumerate() {
            if let State::Failed(e) = s {
                say(&format!(
                    "  point {} {}: failed before ({e}); --force runs it again",
                    k + 1,
                    plan.points[k].name
                ));
            }
        }
    }
    let bar = Progress::new(todo.len() as u64, opts.progress);
    bar.stage("sweep", todo.len() as u64);
    let done = AtomicUsize::new(0);
    let running = AtomicUsize::new(0);
    let walls: Mutex<Vec<f64>> = Mutex::new(Vec::new());
    let status = |bar: &Progress| {
        let d = done.load(Ordering::SeqCst);
        let r = running.load(Ordering::SeqCst);
        let left = todo.len() - d;
        let eta = walls.lock().ok().and_then(|w| {
            (!w.is_empty()).then(|| {
                let mean = w.iter().sum::<f64>() / w.len() as f64;
                mean * left as f64 / opts.jobs.max(1).min(left.max(1)) as f64
            })
        });
        let msg = format!(
            "{} of {total} points done, {r} running{}",
            before + d,
            eta.map_or(String::new(), |e| format!(
                ", ETA {}",
                checkpoint::format_duration(Duration::from_secs_f64(e.max(0.0)))
            ))
        );
        bar.update(d as u64, msg.clone());
        msg
    };
    status(&bar);
    // Points that prepare the same heap (`start: Prepared`) prepare it once: the first holds
    // the heap's lock while it prepares, the others wait for the file.
    let heap_locks: Mutex<BTreeMap<PathBuf, Arc<Mutex<()>>>> = Mutex::new(BTreeMap::new());
    let results = crate::pipeline::jobs::run_each(todo.len(), opts.jobs, |j| {
        let k = todo[j];
        let p = &plan.points[k];
        let stopped_before = opts.stop.load(Ordering::SeqCst)
            || opts.interrupt.load(Ordering::SeqCst)
            || opts.max_wall.is_some_and(|m| t0.elapsed() >= m);
        if stopped_before {
            return (Outcome::NotStarted, 0.0);
        }
        running.fetch_add(1, Ordering::SeqCst);
        let line = status(&bar);
        bar.note(format!(
            "point {}/{total} {} ({}){}: started; {line}",
            k + 1,
            p.name,
            values_text(p),
            if states[k] == State::Checkpoint {
                " from its checkpoint"
            } else {
                ""
            }
        ));
        let t = Instant::now();
        let outcome = run_point(
            p,
            dir,
            states[k] == State::Checkpoint,
            opts,
            t0,
            &heap_locks,
        );
        let wall = t.elapsed().as_secs_f64();
        running.fetch_sub(1, Ordering::SeqCst);
        done.fetch_add(1, Ordering::SeqCst);
        if matches!(outcome, Outcome::Done { .. }) {
            if let Ok(mut w) = walls.lock() {
                w.push(wall);
            }
        }
        let line = status(&bar);
        bar.note(format!(
            "point {}/{total} {}: {} after {wall:.0} s; {line}",
            k + 1,
            p.name,
            match &outcome {
                Outcome::Done { .. } => "done".to_string(),
                Outcome::Stopped(r) => format!("stopped by {r} (checkpoint written)"),
                Outcome::Interrupted => "interrupted (checkpoint written)".into(),
                Outcome::Failed(e) => format!("FAILED: {e}"),
                o => format!("{o:?}"),
            }
        ));
        (outcome, wall)
    });
    bar.done();
    let mut by_point: Vec<Option<(Outcome, f64)>> = vec![None; total];
    for (j, r) in results.into_iter().enumerate() {
        by_point[todo[j]] = Some(r);
    }
    let points = plan
        .points
        .iter()
        .zip(by_point)
        .zip(&states)
        .map(|((p, r), s)| {
            let (outcome, wall_s) = r.unwrap_or_else(|| match s {
                State::Failed(e) => (Outcome::SkippedFailed(e.clone()), 0.0),
                _ => (Outcome::Skipped, 0.0),
            });
            PointResult {
                name: p.name.clone(),
                values: p.values.clone(),
                outcome,
                wall_s,
                width: width_of(dir, &p.name),
            }
        })
        .collect();
    SweepRun {
        points,
        wall_s: t0.elapsed().as_secs_f64(),
    }
}

fn values_text(p: &Point) -> String {
    p.values
        .iter()
        .map(|(f, v)| format!("{f}={v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs (or resumes) one point into `dir`.
fn run_point(
    p: &Point,
    dir: &Path,
    from_checkpoint: bool,
    opts: &RunnerOptions,
    started: Instant,
    heap_locks: &Mutex<BTreeMap<PathBuf, Arc<Mutex<()>>>>,
) -> Outcome {
    let s = &p.scenario;
    let ck = checkpoint::path_for(dir, &s.name);
    let ropts = RunOptions {
        out_dir: dir.to_path_buf(),
        // One display for the whole sweep: no bar per point.
        progress: false,
        interrupt: opts.interrupt.clone(),
        checkpoints: Some(Checkpointing {
            path: ck.clone(),
            output: dir.to_path_buf(),
            every_wall: opts.checkpoint_every,
            max_wall: opts.max_wall,
            max_steps: opts.max_steps,
            started,
            stop: opts.stop.clone(),
            resume_command: opts.resume_command.clone(),
        }),
    };
    let resume = from_checkpoint && !opts.restart;
    let replace = opts.force || opts.restart;
    let begun = match run::begin(s, dir, &ck, resume, opts.allow_other_build, replace) {
        Ok(b) => b,
        Err(e) => return Outcome::Failed(e),
    };
    let result = if let Some(c) = begun {
        run::resume(s, &c, &ropts)
    } else {
        if opts.restart {
            let _ = std::fs::remove_file(&ck);
        }
        if s.start == crate::scenario::Start::Prepared {
            let heap = crate::io::heap_file::cache_path(s, dir);
            let lock = heap_locks
                .lock()
                .map(|mut m| m.entry(heap.clone()).or_default().clone())
                .unwrap_or_default();
            let _held = lock.lock();
            if !heap.exists() {
                let prep = crate::pipeline::prepare::PrepOptions {
                    progress: false,
                    interrupt: opts.interrupt.clone(),
                    checkpoints: None,
                };
                if let Err(e) = crate::pipeline::start::prepare_to_file(s, &heap, &prep) {
                    return match e.exit_code() {
                        130 => Outcome::Interrupted,
                        _ => Outcome::Failed(format!("preparing {}: {e}", heap.display())),
                    };
                }
            }
        }
        run::run(s, &p.text, &ropts)
    };
    match result {
        Ok(summary) => {
            if let Some(r) = summary.stopped {
                Outcome::Stopped(r)
            } else if summary.interrupted {
                Outcome::Interrupted
            } else {
                Outcome::Done {
                    resumed: from_checkpoint,
                }
            }
        }
        Err(RunError::Sim { error, .. }) => Outcome::Failed(error.to_string()),
        Err(e) => Outcome::Failed(e.to_string()),
    }
}
