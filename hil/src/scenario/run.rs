//! The `[run]` table: seed, length and clocks of a run.
//!
//! What it must not know: the world or the body.
//!
//! Invariants: a resolved [`RunSpec`] has `15 <= tick_hz <= 30`,
//! `physics_hz` a multiple of `tick_hz` (at most [`MAX_PHYSICS_HZ`]), a
//! finite positive `duration_s` whose tick count fits a `u32`, a finite
//! positive `snapshot_every_s`, and a seed TOML can write back.
//!
//! `controller = "axis-docker"` or `"random-walk"` puts an observer-side
//! comparator in the firmware's place (see [`crate::comparator`]); the
//! default is the organism.

use serde::Deserialize;

use super::document::{Document, Seg};
use super::error::ScenarioError;
use crate::comparator::Controller;

/// The control tick rates the firmware is built for.
pub const TICK_HZ: core::ops::RangeInclusive<u32> = 15..=30;
/// Most physics substeps per second: beyond this a long run's wall time
/// grows without making contacts any better resolved.
pub const MAX_PHYSICS_HZ: u32 = 4800;
/// Largest seed: TOML integers are signed 64-bit, and a recording must be
/// able to write the seed back.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// Seed, length and clocks of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// The one seed every random stream is derived from
    /// ([`super::scenario_stream_seed`]).
    pub seed: u64,
    /// Length of the run, seconds of virtual time.
    pub duration_s: f64,
    /// Control ticks per second (the firmware's loop rate).
    pub tick_hz: u32,
    /// Physics substeps per second; a multiple of `tick_hz`.
    pub physics_hz: u32,
    /// Virtual time between life-state snapshots, seconds.
    pub snapshot_every_s: f64,
    /// Who drives the robot: the firmware, or an observer-side comparator.
    pub controller: Controller,
}

impl RunSpec {
    /// Control ticks in the run: `ceil(duration_s · tick_hz)`.
    pub fn ticks(&self) -> u32 {
        let t = (self.duration_s * f64::from(self.tick_hz)).ceil();
        if t >= f64::from(u32::MAX) {
            u32::MAX
        } else {
            t.max(0.0) as u32
        }
    }

    /// Physics substeps per control tick.
    pub fn substeps_per_tick(&self) -> u32 {
        self.physics_hz / self.tick_hz.max(1)
    }

    /// Control ticks between snapshots (at least 1).
    pub fn snapshot_every_ticks(&self) -> u32 {
        let t = (self.snapshot_every_s * f64::from(self.tick_hz)).round();
        if t >= f64::from(u32::MAX) {
            u32::MAX
        } else {
            (t as u32).max(1)
        }
    }
}

/// `[run]` as written.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRun {
    pub name: Option<String>,
    pub seed: Option<u64>,
    pub duration_s: Option<f64>,
    pub tick_hz: Option<u32>,
    pub physics_hz: Option<u32>,
    pub snapshot_every_s: Option<f64>,
    #[serde(default)]
    pub controller: Controller,
}

fn run_key(key: &str) -> [Seg<'_>; 2] {
    [Seg::Key("run"), Seg::Key(key)]
}

/// Checks a seed override (it must fit TOML).
pub(crate) fn check_seed(seed: u64) -> Result<(), String> {
    if seed > MAX_SEED {
        Err(format!("{seed} is above {MAX_SEED}"))
    } else {
        Ok(())
    }
}

/// Checks a duration against a tick rate.
pub(crate) fn check_duration(duration_s: f64, tick_hz: u32) -> Result<(), String> {
    if !duration_s.is_finite() || duration_s <= 0.0 {
        return Err(format!("{duration_s} must be a positive number of seconds"));
    }
    if duration_s * f64::from(tick_hz) > f64::from(u32::MAX) {
        return Err(format!(
            "{duration_s} s at {tick_hz} Hz is more ticks than a u32 tick counter holds"
        ));
    }
    Ok(())
}

impl RawRun {
    /// The run as used, with defaults, or the first value at fault.
    pub fn resolve(&self, doc: &Document<'_>) -> Result<RunSpec, ScenarioError> {
        let seed = self.seed.ok_or_else(|| {
            doc.error(&run_key("seed"), "missing")
                .with_hint("add `seed = 1` under [run]; every random stream is derived from it")
        })?;
        check_seed(seed).map_err(|m| {
            doc.error(&run_key("seed"), m)
                .with_hint("TOML integers are signed 64-bit: use a seed below 2^63")
        })?;
        let tick_hz = self.tick_hz.unwrap_or(20);
        if !TICK_HZ.contains(&tick_hz) {
            return Err(doc
                .error(&run_key("tick_hz"), format!("{tick_hz} is outside 15..=30"))
                .with_hint("use a tick_hz between 15 and 30"));
        }
        let duration_s = self.duration_s.ok_or_else(|| {
            doc.error(&run_key("duration_s"), "missing")
                .with_hint("add `duration_s = 600` (seconds of virtual time) under [run]")
        })?;
        check_duration(duration_s, tick_hz).map_err(|m| {
            doc.error(&run_key("duration_s"), m).with_hint(
                "give the run's length in seconds, e.g. `duration_s = 7200` for two hours",
            )
        })?;
        let physics_hz = self.physics_hz.unwrap_or(240);
        if physics_hz == 0 || !physics_hz.is_multiple_of(tick_hz) || physics_hz > MAX_PHYSICS_HZ {
            let lower = (physics_hz / tick_hz).max(1) * tick_hz;
            return Err(doc
                .error(
                    &run_key("physics_hz"),
                    format!(
                        "{physics_hz} is not a multiple of tick_hz = {tick_hz} up to {MAX_PHYSICS_HZ}"
                    ),
                )
                .with_hint(format!(
                    "use a whole number of substeps per tick, e.g. physics_hz = {}",
                    lower.min(MAX_PHYSICS_HZ / tick_hz * tick_hz)
                )));
        }
        let snapshot_every_s = self.snapshot_every_s.unwrap_or(60.0);
        if !snapshot_every_s.is_finite() || snapshot_every_s <= 0.0 {
            return Err(doc
                .error(
                    &run_key("snapshot_every_s"),
                    format!("{snapshot_every_s} must be a positive number of seconds"),
                )
                .with_hint(
                    "snapshots are written every snapshot_every_s of virtual time, e.g. 60",
                ));
        }
        Ok(RunSpec {
            seed,
            duration_s,
            tick_hz,
            physics_hz,
            snapshot_every_s,
            controller: self.controller,
        })
    }
}
