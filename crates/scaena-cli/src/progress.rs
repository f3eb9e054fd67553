//! A progress bar on stderr for long renders (hidden when stderr is not a
//! terminal, and for short renders).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `rows` rows of work; hidden below `min_rows`.
pub fn bar(rows: usize, min_rows: usize) -> ProgressBar {
    if rows < min_rows {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(rows as u64);
    if let Ok(style) = ProgressStyle::with_template("{prefix} [{bar:40}] {percent}% {eta}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix("rendering");
    pb
}
