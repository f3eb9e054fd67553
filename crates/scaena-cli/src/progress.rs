//! A progress bar on stderr for long renders (hidden when stderr is not a
//! terminal, and for short renders).

use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use std::time::Duration;

/// A bar over `rows` rows of work; hidden below `min_rows`.
pub fn bar(rows: usize, min_rows: usize) -> ProgressBar {
    if rows < min_rows {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(rows as u64);
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {percent:>3}%  {elapsed} elapsed, {left}",
    )
    .map(|s| {
        s.with_key(
            "left",
            |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = w.write_str(&time_left(
                    state.elapsed(),
                    state.pos(),
                    state.len().unwrap_or(0),
                ));
            },
        )
    });
    if let Ok(style) = style {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix("rendering");
    // Redrawn on a clock, so the time left keeps moving between rows.
    pb.enable_steady_tick(Duration::from_millis(250));
    pb
}

/// Show the bar full and leave it on the screen.
pub fn finish(pb: &ProgressBar) {
    if let Some(len) = pb.length() {
        pb.set_position(len);
    }
    pb.finish();
}

/// The time left, from the mean rate so far (steady for a render, whose
/// rows cost about the same): "about 12 s left", or "estimating" until a
/// few per cent and a fifth of a second are done.
pub fn time_left(elapsed: Duration, done: u64, total: u64) -> String {
    if total == 0 || done >= total {
        return "done".to_string();
    }
    let t = elapsed.as_secs_f64();
    if done == 0 || t < 0.2 || (done as f64) < 0.02 * total as f64 {
        return "estimating the time left".to_string();
    }
    let left = t * (total - done) as f64 / done as f64;
    format!("about {} left", duration(left))
}

/// "40 ms", "0.4 s", "12 s", "3 min 05 s", "2 h 03 min".
pub fn duration(s: f64) -> String {
    let whole = s.round() as u64;
    if s < 0.1 {
        format!("{:.0} ms", s * 1000.0)
    } else if s < 10.0 {
        format!("{s:.1} s")
    } else if whole < 60 {
        format!("{whole} s")
    } else if whole < 3600 {
        format!("{} min {:02} s", whole / 60, whole % 60)
    } else {
        format!("{} h {:02} min", whole / 3600, whole % 3600 / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_left_follows_the_rate_so_far() {
        let s = Duration::from_secs;
        assert_eq!(time_left(s(0), 0, 1000), "estimating the time left");
        assert_eq!(
            time_left(Duration::from_millis(100), 600, 1000),
            "estimating the time left"
        );
        assert_eq!(time_left(s(10), 10, 1000), "estimating the time left");
        assert_eq!(time_left(s(10), 500, 1000), "about 10 s left");
        assert_eq!(time_left(s(60), 250, 1000), "about 3 min 00 s left");
        assert_eq!(time_left(s(2), 500, 1000), "about 2.0 s left");
        assert_eq!(time_left(s(7200), 500, 1000), "about 2 h 00 min left");
        assert_eq!(time_left(s(3), 1000, 1000), "done");
        assert_eq!(duration(0.042), "42 ms");
    }

    #[test]
    fn a_finished_bar_is_full() {
        let pb = bar(5000, 10);
        pb.inc(4990);
        finish(&pb);
        assert_eq!(pb.position(), 5000);
        assert!(pb.is_finished());
    }
}
