//! Progress on long runs and sweeps: a bar over simulated ticks, with the
//! run's clock, state of charge and dock contacts.
//!
//! What it must not know: the command line, or anything that changes a
//! run. A bar only watches: it is drawn on stderr, and only when asked to
//! (a terminal), and a hidden bar behaves the same.
//!
//! Invariant: a run's own bar ends cleared; a bar shared by many runs ends
//! each run having counted exactly that run's ticks.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::signals::{Event, EventKind, TickRecord};

/// Ticks between two updates of a bar.
const UPDATE_EVERY_TICKS: u32 = 20;

/// How a run shows its progress.
#[derive(Clone, Debug)]
pub enum Progress {
    /// Not at all.
    Hidden,
    /// Its own bar on the terminal, with the run's clock and charge.
    Terminal,
    /// Ticks added to a bar shared by many runs (a sweep's).
    Shared(ProgressBar),
}

/// A bar over `total` ticks (or approaches), hidden unless `enabled`.
#[must_use]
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

/// One run's progress, fed with its ticks.
#[derive(Debug)]
pub struct RunProgress {
    bar: ProgressBar,
    /// Whether the bar is the run's own (else a share of a sweep's).
    own: bool,
    total_ticks: u64,
    /// Ticks already added to a shared bar.
    shown: u64,
    contacts: u32,
}

impl RunProgress {
    /// Progress over a run of `total_ticks`, shown as `progress` says.
    #[must_use = "a run's progress shows nothing unless it is fed ticks and finished"]
    pub fn start(progress: &Progress, total_ticks: u64) -> Self {
        let (bar, own) = match progress {
            Progress::Hidden => (bar(false, total_ticks), true),
            Progress::Terminal => (bar(true, total_ticks), true),
            Progress::Shared(shared) => (shared.clone(), false),
        };
        Self {
            bar,
            own,
            total_ticks,
            shown: 0,
            contacts: 0,
        }
    }

    /// Takes one tick in; the bar moves every 20 ticks.
    pub fn observe(&mut self, record: &TickRecord, events: &[Event]) {
        self.contacts += events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::DockContact))
            .count() as u32;
        if !record.tick.is_multiple_of(UPDATE_EVERY_TICKS) {
            return;
        }
        let tick = u64::from(record.tick);
        if self.own {
            self.bar.set_position(tick);
            self.bar.set_message(format!(
                "sim {} soc {:.2} contacts {}",
                clock(record.sim_s),
                record.truth.soc,
                self.contacts
            ));
        } else {
            self.bar.inc(tick - self.shown);
            self.shown = tick;
        }
    }

    /// The run is over: its own bar is cleared, a shared bar gets the rest
    /// of the run's ticks.
    pub fn finish(self) {
        if self.own {
            self.bar.finish_and_clear();
        } else {
            self.bar.inc(self.total_ticks.saturating_sub(self.shown));
        }
    }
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
