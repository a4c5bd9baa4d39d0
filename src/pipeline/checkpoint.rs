//! Checkpoints of a run: when to write them, what they hold, and whether one may be resumed.
//!
//! A checkpoint (`<out>/<name>.checkpoint`, format in `io::checkpoint_file`) holds everything a
//! run needs to go on exactly: rapier's whole world (bodies, colliders, the narrow phase with
//! its contact impulses, the broad phase, islands, joints, integration parameters; rapier's
//! `serde-serialize` snapshot, which its own tests hold to byte-identical continuation), our
//! scene (grains, periodic ghosts), the drive time and step, the watchdog's state, the step
//! loop's accumulators and each observer's share (how far the MCAP log and the time series got,
//! the analysed frames). A run resumed from it, any number of times, writes the same outputs as
//! the run never stopped (`tests/checkpoint.rs`).

use super::simulation::{SimState, SimStateRef};
use crate::analysis::basal_friction::BasalForceMeter;
use crate::analysis::overlap::Overlaps;
use crate::io::checkpoint_file::{self, Checkpoint, CheckpointError, Header};
use crate::output::summary::RunSummary;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

/// Exit code of a run stopped on a limit or a signal with a checkpoint written ("resume me":
/// EX_TEMPFAIL).
pub const EXIT_RESUME: u8 = 75;

/// Where a run of scenario `name` keeps its checkpoint in `out_dir`.
pub fn path_for(out_dir: &Path, name: &str) -> PathBuf {
    out_dir.join(format!("{name}.checkpoint"))
}

/// This build's identity: FNV-1a 64 of the running executable's bytes, hex. Two builds of the
/// same source with another compiler or flags differ; a resumed run is only promised to equal
/// the uninterrupted one on the same build.
pub fn build_id() -> String {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        let bytes = std::env::current_exe()
            .and_then(std::fs::read)
            .unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x100_0000_01b3);
        }
        format!("{h:016x}")
    })
    .clone()
}

/// When a run writes checkpoints and when it stops to be resumed.
#[derive(Clone)]
pub struct Checkpointing {
    /// The checkpoint file (`path_for`).
    pub path: PathBuf,
    /// What the run writes: its output folder, or the heap file a preparation writes.
    pub output: PathBuf,
    /// Every this much wall time (`--checkpoint-every-minutes`; None: never by wall time).
    pub every_wall: Option<Duration>,
    /// Stop at the next step after this wall time since `started` (`--max-wall`).
    pub max_wall: Option<Duration>,
    /// Stop after this many steps in this chunk (`--max-steps`): chunk ends that do not depend
    /// on the machine's speed.
    pub max_steps: Option<u64>,
    pub started: Instant,
    /// Set by SIGTERM and SIGUSR1: stop at the next step (checkpoint, exit 75).
    pub stop: Arc<AtomicBool>,
    /// The command line that resumes the run (printed when it stops).
    pub resume_command: String,
}

impl Checkpointing {
    /// Why the run must stop now to be resumed later, if it must, after `chunk_steps` steps
    /// taken since this process started or resumed it.
    pub fn stop_reason(&self, chunk_steps: u64) -> Option<String> {
        if self.stop.load(Ordering::Relaxed) {
            return Some("a signal (SIGTERM or SIGUSR1)".to_string());
        }
        if let Some(n) = self.max_steps.filter(|&n| chunk_steps >= n) {
            return Some(format!("the step limit (--max-steps {n})"));
        }
        match self.max_wall {
            Some(m) if self.started.elapsed() >= m => Some(format!(
                "the wall-time limit (--max-wall {})",
                format_duration(m)
            )),
            _ => None,
        }
    }
}

/// `2h30m`, `90s`, `1.5h`, `45m`, or plain seconds, as a duration; the error says what is wrong.
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let t = text.trim();
    let bad = || format!("`{text}` is not a duration (write e.g. 2h30m, 45m, 90s or 1.5h)");
    if t.is_empty() {
        return Err(bad());
    }
    let mut total = 0.0f64;
    let mut num = String::new();
    let mut any = false;
    for c in t.chars() {
        if c.is_ascii_digit() || c == '.' {
            num.push(c);
            continue;
        }
        let unit = match c {
            'h' => 3600.0,
            'm' => 60.0,
            's' => 1.0,
            _ => return Err(bad()),
        };
        let v: f64 = num.parse().map_err(|_| bad())?;
        total += v * unit;
        num.clear();
        any = true;
    }
    if !num.is_empty() {
        total += num.parse::<f64>().map_err(|_| bad())?;
        any = true;
    }
    if !any || !total.is_finite() || total <= 0.0 {
        return Err(bad());
    }
    Ok(Duration::from_secs_f64(total))
}

/// The chunk limits of a command line, checked: `--max-wall` (a duration), `--max-steps` (1 or
/// more) and `--checkpoint-every-minutes` (0 or more, 0: off), as the wall-time limit and the
/// wall time between checkpoints; the error names the flag.
pub fn chunk_limits(
    max_wall: Option<&str>,
    max_steps: Option<u64>,
    every_minutes: f64,
) -> Result<(Option<Duration>, Option<Duration>), String> {
    let max_wall = match max_wall {
        Some(t) => Some(parse_duration(t).map_err(|e| format!("--max-wall: {e}"))?),
        None => None,
    };
    if max_steps == Some(0) {
        return Err("--max-steps: value 0 is out of range; allowed: 1 or more".to_string());
    }
    let m = every_minutes;
    if !(m.is_finite() && m >= 0.0) {
        return Err(format!(
            "--checkpoint-every-minutes: value {m} is out of range; allowed: [0, inf) (0: off)"
        ));
    }
    Ok((
        max_wall,
        (m > 0.0).then(|| Duration::from_secs_f64(m * 60.0)),
    ))
}

/// A duration as `2h30m0s`-like text.
pub fn format_duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    let (h, m, sec) = (
        (s / 3600.0).floor(),
        ((s % 3600.0) / 60.0).floor(),
        s % 60.0,
    );
    let mut out = String::new();
    if h > 0.0 {
        out += &format!("{h}h");
    }
    if m > 0.0 {
        out += &format!("{m}m");
    }
    if sec > 0.0 || out.is_empty() {
        out += &format!("{}s", (sec * 10.0).round() / 10.0);
    }
    out
}

/// The step loop's own state (what `pipeline::run` accumulates between samples).
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct LoopState {
    /// The summary so far (shapes, samples, frames, settling).
    pub summary: RunSummary,
    /// The next analysis sample, j (at t = j T / 8).
    pub sample_index: u64,
    /// The deepest overlaps of the first period, kept apart, and whether it is still on.
    pub first_period_peaks: Overlaps,
    pub in_first_period: bool,
    /// The grains above the friction cut plane, their mass and all grains' mass, in m.
    pub above_set: Vec<bool>,
    pub above_mass: f64,
    pub mass: f64,
    /// The plate force meters (all grains; above the cut).
    pub basal: BasalForceMeter,
    pub above: BasalForceMeter,
    /// Wall seconds of the earlier chunks: the driven run's, and the whole run's.
    pub run_wall_before: f64,
    pub wall_before: f64,
}

/// What a run's checkpoint holds, written by reference.
#[derive(Serialize)]
pub struct RunStateRef<'a> {
    pub sim: SimStateRef<'a>,
    pub looped: &'a LoopState,
    /// Each standard observer's share, in `run::standard_outputs` order.
    pub outputs: Vec<Vec<u8>>,
}

/// A run's checkpoint read back (fields in the order of [`RunStateRef`]).
#[derive(Deserialize)]
pub struct RunState {
    pub sim: SimState,
    pub looped: LoopState,
    pub outputs: Vec<Vec<u8>>,
}

/// Why a checkpoint is not resumed. Every one is bad input (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum Refusal {
    #[error(transparent)]
    File(#[from] CheckpointError),
    #[error("{} is a checkpoint of `{found}`, not of `{want}`", path.display())]
    OtherKind {
        path: PathBuf,
        found: String,
        want: String,
    },
    #[error("{} is a checkpoint of another scenario: {difference} (`--restart` starts over)", path.display())]
    OtherScenario { path: PathBuf, difference: String },
    #[error(
        "{} was written by another build of grainspread ({found}; this one is {this}): a resumed \
         run is only promised to equal the uninterrupted one on the same build. Resume it with \
         the binary that wrote it, or pass --allow-other-build to go on anyway",
        path.display()
    )]
    OtherBuild {
        path: PathBuf,
        found: String,
        this: String,
    },
    #[error("{}: its scenario does not load: {message}", path.display())]
    BadScenario { path: PathBuf, message: String },
}

/// The first field where two scenarios differ, as `field: A in the checkpoint, B here`.
pub fn scenario_difference(checkpoint: &Scenario, here: &Scenario) -> Option<String> {
    let a = serde_json::to_value(checkpoint).ok()?;
    let b = serde_json::to_value(here).ok()?;
    fn walk(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Option<String> {
        use serde_json::Value::Object;
        match (a, b) {
            (Object(x), Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    let null = serde_json::Value::Null;
                    if let Some(d) = walk(x.get(k).unwrap_or(&null), y.get(k).unwrap_or(&null), &p)
                    {
                        return Some(d);
                    }
                }
                None
            }
            _ if a == b => None,
            _ => Some(format!(
                "`{path}` is {a} in the checkpoint and {b} in the scenario"
            )),
        }
    }
    walk(&a, &b, "")
}

/// Reads the checkpoint at `path` (kind `run` or `prepare`) and checks that it can be resumed:
/// written by this build (unless `allow_other_build`) and, when `scenario` is given, of that
/// scenario. Returns the checkpoint and its scenario.
pub fn open(
    path: &Path,
    kind: &str,
    scenario: Option<&Scenario>,
    allow_other_build: bool,
) -> Result<(Checkpoint, Scenario), Refusal> {
    let c = checkpoint_file::read(path)?;
    let h: &Header = &c.header;
    if h.kind != kind {
        return Err(Refusal::OtherKind {
            path: path.to_path_buf(),
            found: h.kind.clone(),
            want: kind.to_string(),
        });
    }
    let what = format!("{} (its scenario)", path.display());
    let found =
        crate::scenario::parse_str(&h.scenario_ron, &what).map_err(|e| Refusal::BadScenario {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    if let Some(s) = scenario {
        if let Some(difference) = scenario_difference(&found, s) {
            return Err(Refusal::OtherScenario {
                path: path.to_path_buf(),
                difference,
            });
        }
    }
    if h.build_id != build_id() && !allow_other_build {
        return Err(Refusal::OtherBuild {
            path: path.to_path_buf(),
            found: h.build_id.clone(),
            this: build_id(),
        });
    }
    Ok((c, found))
}

/// The flags a run (or a sweep: `what`) stops on: Ctrl-C (`interrupt`: finish the files,
/// checkpoint, exit 130) and SIGTERM / SIGUSR1 (`stop`: checkpoint, exit 75).
pub fn stop_signals(what: &str) -> (Arc<AtomicBool>, Arc<AtomicBool>) {
    let interrupt = Arc::new(AtomicBool::new(false));
    let stop = Arc::new(AtomicBool::new(false));
    use signal_hook::consts::{SIGINT, SIGTERM, SIGUSR1};
    for (sig, flag) in [(SIGINT, &interrupt), (SIGTERM, &stop), (SIGUSR1, &stop)] {
        if let Err(e) = signal_hook::flag::register(sig, flag.clone()) {
            eprintln!("warning: signal {sig} will not stop the {what} cleanly: {e}");
        }
    }
    (interrupt, stop)
}
