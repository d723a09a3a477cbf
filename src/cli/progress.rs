//! The progress bar of a study (many runs): runs finished of all, on stderr, only on a
//! terminal and only once the study has taken a second.

use std::io::IsTerminal as _;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A study's progress bar; `set` may be called from any thread.
pub struct StudyBar {
    bar: ProgressBar,
    show: bool,
    started: Instant,
    shown: Mutex<bool>,
}

impl StudyBar {
    /// A hidden bar named `what`; `quiet` keeps it hidden.
    pub fn new(what: &str, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {pos}/{len} runs ({per_sec}, {elapsed}, ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(what.to_string());
        StudyBar {
            bar,
            show: !quiet && std::io::stderr().is_terminal(),
            started: Instant::now(),
            shown: Mutex::new(false),
        }
    }

    /// `done` of `total` runs finished.
    pub fn set(&self, done: usize, total: usize) {
        if let Ok(mut shown) = self.shown.lock()
            && self.show
            && !*shown
            && self.started.elapsed() > Duration::from_secs(1)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            *shown = true;
        }
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
