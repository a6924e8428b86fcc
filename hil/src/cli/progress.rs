//! Progress on long runs: simulated time, state of charge and dock contacts.
//! Drawn on stderr only when it is a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar over `total` ticks, hidden unless `enabled`.
pub fn bar(enabled: bool, total: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(total),
        if enabled {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) =
        ProgressStyle::with_template("{bar:30} {percent:>3}% {msg} [{elapsed} elapsed, {eta} left]")
    {
        bar.set_style(style);
    }
    bar
}

/// Simulated seconds as `H:MM:SS`.
pub fn clock(sim_s: f64) -> String {
    let s = sim_s.max(0.0) as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_reads_hours_minutes_seconds() {
        assert_eq!(clock(7322.4), "2:02:02");
        assert_eq!(clock(-1.0), "0:00:00");
    }
}
