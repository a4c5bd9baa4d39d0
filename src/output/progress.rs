//! The terminal progress bar (indicatif): simulated periods, grains, steps/s, ETA. Where stderr
//! is not a terminal (a job's log, `nohup`, Slurm) and progress is wanted, a plain line instead
//! at every tenth of a stage and at least every `PLAIN_EVERY_S` of wall time, like LAMMPS'
//! thermo output.
//!
//! The ETA is this module's own: the steps done since the stage's first update (a resumed stage
//! begins at its checkpoint's step, not at 0) over the wall time since then. indicatif's own
//! estimate would count the jump to the checkpoint's step as steps done in no time.

use indicatif::{HumanDuration, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Plain lines per stage where there is no terminal.
const PLAIN_LINES_PER_STAGE: u64 = 10;

/// The most wall time between two plain lines, in s: a stage whose step count is only a bound
/// (the walls' retreat ends when no grain touches them) still shows it is moving.
const PLAIN_EVERY_S: f64 = 600.0;

pub struct Progress {
    bar: ProgressBar,
    /// Progress wanted but stderr is not a terminal: plain lines.
    plain: bool,
    /// The next tenth of the stage that gets a plain line.
    next_tenth: AtomicU64,
    /// The stage's first update (wall time, step) and the last plain line's wall time.
    clock: Mutex<Clock>,
}

#[derive(Default)]
struct Clock {
    origin: Option<(Instant, u64)>,
    last_plain: Option<Instant>,
}

/// The wall time left, in s, at the rate seen since the stage's first update (`pos0` steps,
/// `elapsed_s` ago); None before any step was done since then.
pub fn eta_s(pos0: u64, elapsed_s: f64, pos: u64, total: u64) -> Option<f64> {
    (pos > pos0 && elapsed_s > 0.0)
        .then(|| total.saturating_sub(pos) as f64 * elapsed_s / (pos - pos0) as f64)
}

/// Whether a plain line is due at step `pos` of `total`: the first update of a stage, a new
/// tenth, or `PLAIN_EVERY_S` since the last line (`since_last_s`, None for none yet).
pub fn plain_due(pos: u64, total: u64, next_tenth: u64, since_last_s: Option<f64>) -> bool {
    let total = total.max(1);
    let tenth =
        next_tenth <= PLAIN_LINES_PER_STAGE && pos * PLAIN_LINES_PER_STAGE >= next_tenth * total;
    tenth || since_last_s.is_none_or(|s| s >= PLAIN_EVERY_S)
}

impl Progress {
    /// A bar over `total` steps; hidden when `visible` is false or stderr is not a terminal.
    pub fn new(total: u64, visible: bool) -> Progress {
        let bar = ProgressBar::with_draw_target(
            Some(total),
            if visible {
                ProgressDrawTarget::stderr()
            } else {
                ProgressDrawTarget::hidden()
            },
        );
        bar.set_style(
            ProgressStyle::with_template("{prefix:>8} [{bar:30}] {msg}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        let plain = visible && bar.is_hidden();
        Progress {
            bar,
            plain,
            next_tenth: AtomicU64::new(0),
            clock: Mutex::new(Clock::default()),
        }
    }

    pub fn stage(&self, name: &str, total: u64) {
        self.bar.set_prefix(name.to_string());
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.next_tenth.store(0, Ordering::Relaxed);
        let mut clock = self.clock.lock().unwrap_or_else(|e| e.into_inner());
        clock.origin = None;
        clock.last_plain = None;
    }

    pub fn update(&self, pos: u64, msg: String) {
        self.bar.set_position(pos);
        let now = Instant::now();
        let total = self.bar.length().unwrap_or(0).max(1);
        let mut clock = self.clock.lock().unwrap_or_else(|e| e.into_inner());
        let (t0, pos0) = *clock.origin.get_or_insert((now, pos));
        let eta = eta_s(pos0, (now - t0).as_secs_f64(), pos, total)
            .map(|s| HumanDuration(Duration::from_secs_f64(s)).to_string())
            .unwrap_or_else(|| "-".to_string());
        if self.plain {
            let since = clock.last_plain.map(|t| (now - t).as_secs_f64());
            let tenth = self.next_tenth.load(Ordering::Relaxed);
            if plain_due(pos, total, tenth, since) {
                clock.last_plain = Some(now);
                let reached = (pos * PLAIN_LINES_PER_STAGE / total).min(PLAIN_LINES_PER_STAGE);
                self.next_tenth.store(reached + 1, Ordering::Relaxed);
                // `progress drive: 40 % (4800/12000 steps) t/T 8.00/20 | ... | ETA 1h 2m`
                eprintln!(
                    "progress {}: {} % ({pos}/{total} steps) {msg} | ETA {eta}",
                    self.bar.prefix(),
                    pos * 100 / total
                );
            }
        }
        self.bar.set_message(format!("{msg} | ETA {eta}"));
    }

    /// A line above the bar, on stderr; printed also when the bar is hidden (job logs, --quiet).
    pub fn note(&self, line: String) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    pub fn done(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_eta_counts_only_the_steps_since_the_first_update() {
        // Resumed at step 10,000 of 40,000, 1,000 steps done in 100 s: 29,000 steps at 10/s.
        assert_eq!(eta_s(10_000, 100.0, 11_000, 40_000), Some(2_900.0));
        // Nothing done since the first update yet: no estimate (not "27 seconds").
        assert_eq!(eta_s(10_000, 5.0, 10_000, 40_000), None);
        assert_eq!(eta_s(0, 0.0, 0, 40_000), None);
        // Past the end (a bound that was not reached): nothing left.
        assert_eq!(eta_s(0, 10.0, 50, 40), Some(0.0));
    }

    #[test]
    fn plain_lines_come_at_each_tenth_and_at_least_every_ten_minutes() {
        // The first update of a stage.
        assert!(plain_due(0, 1_000, 0, None));
        assert!(plain_due(10_516, 402_822, 0, None));
        // Between tenths, only once the wall time has run out.
        assert!(!plain_due(150, 1_000, 2, Some(30.0)));
        assert!(plain_due(150, 1_000, 2, Some(PLAIN_EVERY_S)));
        assert!(plain_due(200, 1_000, 2, Some(30.0)));
        // A stage whose count is a bound: far from its next tenth, still a line every ten minutes.
        assert!(!plain_due(20_000, 402_822, 1, Some(599.0)));
        assert!(plain_due(20_000, 402_822, 1, Some(601.0)));
        // All tenths printed: only the wall-time lines.
        assert!(!plain_due(1_000, 1_000, 11, Some(1.0)));
    }
}
