//! The terminal progress bar (indicatif): simulated periods, grains, steps/s, ETA.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Progress {
    bar: ProgressBar,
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
        Progress { bar }
    }

    pub fn stage(&self, name: &str, total: u64) {
        self.bar.set_prefix(name.to_string());
        self.bar.set_length(total);
        self.bar.set_position(0);
    }

    pub fn update(&self, pos: u64, msg: String) {
        self.bar.set_position(pos);
        self.bar.set_message(msg);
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
