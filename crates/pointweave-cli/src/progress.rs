//! Renders the library's progress callbacks with indicatif on stderr.

use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};
use pointweave::progress::Progress;

/// A progress bar on stderr, or nothing when hidden (quiet, or stderr is not a terminal).
pub struct Bar {
    bar: Mutex<Option<ProgressBar>>,
    visible: bool,
}

impl Bar {
    /// A bar that draws only when `visible`.
    pub fn new(visible: bool) -> Self {
        Self { bar: Mutex::new(None), visible }
    }
}

impl Progress for Bar {
    fn start(&self, stage: &str, total: u64) {
        if !self.visible {
            return;
        }
        let bar = if total > 0 { ProgressBar::new(total) } else { ProgressBar::new_spinner() };
        let style = ProgressStyle::with_template("{msg:>16} [{bar:40}] {pos}/{len} ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(stage.to_string());
        if let Ok(mut b) = self.bar.lock() {
            if let Some(old) = b.take() {
                old.finish_and_clear();
            }
            *b = Some(bar);
        }
    }

    fn advance(&self, units: u64) {
        if let Ok(b) = self.bar.lock() {
            if let Some(b) = b.as_ref() {
                b.inc(units);
            }
        }
    }

    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(b) = b.take() {
                b.finish_and_clear();
            }
        }
    }
}
