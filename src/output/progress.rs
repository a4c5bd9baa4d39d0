//! The terminal progress bar (indicatif): simulated periods, grains, steps/s, ETA. Where stderr
//! is not a terminal (a job's log, `nohup`, Slurm) and progress is wanted, a plain line instead
//! at every tenth of a stage, like LAMMPS' thermo output.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicU64, Ordering};

/// Plain lines per stage where there is no terminal.
const PLAIN_LINES_PER_STAGE: u64 = 10;

pub struct Progress {
    bar: ProgressBar,
    /// Progress wanted but stderr is not a terminal: plain lines.
    plain: bool,
    /// The next tenth of the stage that gets a plain line.
    next_tenth: AtomicU64,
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
            ProgressStyle::with_template("{prefix:>8} [{bar:30}] {msg} | ETA {eta}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        let plain = visible && bar.is_hidden();
        Progress {
            bar,
            plain,
            next_tenth: AtomicU64::new(0),
        }
    }

    pub fn stage(&self, name: &str, total: u64) {
        self.bar.set_prefix(name.to_string());
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.next_tenth.store(0, Ordering::Relaxed);
    }

    pub fn update(&self, pos: u64, msg: String) {
        self.bar.set_position(pos);
        if self.plain {
            self.plain_line(pos, &msg);
        }
        self.bar.set_message(msg);
    }

    /// A plain line when `pos` has reached the stage's next tenth (the first update of a stage
    /// included): `progress drive: 40 % (4800/12000 steps) t/T 8.00/20 | ... | ETA 1h 2m`.
    fn plain_line(&self, pos: u64, msg: &str) {
        let total = self.bar.length().unwrap_or(0).max(1);
        let tenth = self.next_tenth.load(Ordering::Relaxed);
        if tenth > PLAIN_LINES_PER_STAGE || pos * PLAIN_LINES_PER_STAGE < tenth * total {
            return;
        }
        let reached = (pos * PLAIN_LINES_PER_STAGE / total).min(PLAIN_LINES_PER_STAGE);
        self.next_tenth.store(reached + 1, Ordering::Relaxed);
        let eta = if pos == 0 {
            "-".to_string()
        } else {
            indicatif::HumanDuration(self.bar.eta()).to_string()
        };
        eprintln!(
            "progress {}: {} % ({pos}/{total} steps) {msg} | ETA {eta}",
            self.bar.prefix(),
            reached * 100 / PLAIN_LINES_PER_STAGE
        );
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
