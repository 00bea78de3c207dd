//! What hil shows on a terminal and nowhere else: the progress of its sweeps.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// A sweep's progress on a terminal (stderr), nothing otherwise.
pub fn progress(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(what.to_string());
    bar
}
