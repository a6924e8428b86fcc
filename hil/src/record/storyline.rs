//! The storyline figures: does the organism get hungry in time, stay while
//! it feeds, and come back to its dock on its own?
//!
//! What it does: [`StorylineTracker`] watches each tick's record (ground
//! truth, drives) and events and keeps the figures of [`Storyline`]:
//! - a *seating* is one stay on the pins: it starts when the charging
//!   circuit closes and ends when it has stayed open for [`CHATTER_S`], so
//!   pin chatter inside one seating is one seating; its length runs from the
//!   first closing to the last opening;
//! - a *docking episode* is a seating of at least [`EPISODE_S`];
//! - a *self-dock* is a seating of at least [`SELF_DOCK_HOLD_S`] reached by
//!   a robot that had been farther than [`FAR_M`] from the dock (ground
//!   truth) since its last seating or rescue, so a robot the caretaker set
//!   down beside the dock does not count;
//! - *hunger* is the energy drive (the first drive) outside its band; its
//!   onset is the state of charge when it first leaves the band after each
//!   boot or each seating that charged;
//! - a *stall* is a powered tick off the dock at under [`STALL_M_S`].
//!
//! What it must not know: how the organism works, or which channel feeds
//! its energy: it reads drives as numbers and the world's truth.
//!
//! Invariants: memory grows only with the number of seatings and hunger
//! onsets (one number each), never with the ticks; every figure of a
//! finished [`Storyline`] is finite; the same records give the same figures.

use serde::{Deserialize, Serialize};

use crate::signals::{Event, EventKind, StationState, TickRecord};

/// Pin contact broken for less than this is chatter inside one seating, s.
pub const CHATTER_S: f64 = 2.0;
/// A seating at least this long is a docking episode, s.
pub const EPISODE_S: f64 = 5.0;
/// A self-dock holds the pins at least this long, s.
pub const SELF_DOCK_HOLD_S: f64 = 60.0;
/// A self-dock starts from farther than this from the dock, m.
pub const FAR_M: f32 = 1.0;
/// Off the dock, slower than this is a stall, m/s.
pub const STALL_M_S: f64 = 0.01;
/// Bins of the self-dock learning curve, s.
pub const SELF_DOCK_BIN_S: f64 = 3.0 * 3_600.0;

/// Resolution of the alive-time record that splits a run into halves, s.
const ALIVE_BIN_S: f64 = 60.0;

/// The storyline's figures, as `summary.json` carries them.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Storyline {
    /// Self-docks (see the module doc).
    pub self_docks: u32,
    /// Self-docks begun while hungry.
    pub self_docks_hungry: u32,
    /// Self-docks per hour alive.
    pub self_docks_per_alive_h: f64,
    /// Self-docks in each [`SELF_DOCK_BIN_S`] of the run (the last may be partial).
    pub self_docks_by_bin: Vec<u32>,
    /// When each self-dock's seating began and ended, simulated seconds.
    pub self_dock_spans_s: Vec<[f64; 2]>,
    /// Self-docks per alive-hour in the second half of the run minus the
    /// first half: positive when docking on its own grows with its life.
    pub self_dock_rate_gain_per_h: f64,
    /// Docking episodes: seatings of at least [`EPISODE_S`].
    pub docking_episodes: u32,
    /// Median seating length, s (0 without seatings).
    pub seated_s_median: f64,
    /// 90th percentile of seating length, s.
    pub seated_s_p90: f64,
    /// Median length of the seatings begun while hungry, s.
    pub seated_s_median_hungry: f64,
    /// Median time from the station's first `full` in a seating to the
    /// seating's end, s, over seatings that reached full and ended.
    pub full_to_leave_s_median: Option<f64>,
    /// Median state of charge at hunger onset, 0..1; `None` if hunger never
    /// began or the link shows no drives.
    pub hunger_onset_soc: Option<f64>,
    /// Share of powered time hungry, 0..1.
    pub hungry_fraction: f64,
    /// Share of powered time off the dock spent under [`STALL_M_S`], 0..1.
    pub stall_fraction: f64,
    /// Rescues per simulated day in the first quarter of the run minus the
    /// last quarter: positive when the organism needs less help as it lives.
    pub rescue_rate_drop_per_day: f64,
}

/// The seating in progress.
#[derive(Clone, Copy, Debug)]
struct Seating {
    start_s: f64,
    /// When contact last opened; `None` while closed.
    open_since_s: Option<f64>,
    far_before: bool,
    hungry_at_start: bool,
    charged: bool,
    full_since_s: Option<f64>,
}

/// Accumulates a [`Storyline`] tick by tick.
#[derive(Clone, Debug, Default)]
pub struct StorylineTracker {
    seating: Option<Seating>,
    far_since_reset: bool,
    seated_s: Vec<f64>,
    seated_hungry_s: Vec<f64>,
    full_to_leave_s: Vec<f64>,
    self_dock_spans_s: Vec<[f64; 2]>,
    self_docks_hungry: u32,
    hunger_armed: bool,
    was_hungry: bool,
    hunger_onsets: Vec<f64>,
    saw_drives: bool,
    rescue_s: Vec<f64>,
    powered_ticks: u64,
    hungry_ticks: u64,
    off_dock_ticks: u64,
    stalled_ticks: u64,
    /// Powered seconds in each [`ALIVE_BIN_S`] of the run.
    alive_by_bin_s: Vec<f64>,
    /// The last finite position and its time, `None` after a carry.
    last_xy_m: Option<(f64, f64, f64)>,
    /// Distance driven, carries excluded, m.
    distance_m: f64,
}

impl StorylineTracker {
    /// A tracker with nothing seen.
    pub fn new() -> Self {
        Self {
            hunger_armed: true,
            ..Self::default()
        }
    }

    /// Takes in one tick and its events; `tick_hz` converts ticks to time.
    pub fn observe(&mut self, r: &TickRecord, events: &[Event], tick_hz: u32) {
        let dt_s = 1.0 / f64::from(tick_hz.max(1));
        let t = &r.truth;
        let now = r.sim_s;
        let mut rescued = false;
        for e in events {
            match e.kind {
                EventKind::Rescue { .. } => rescued = true,
                EventKind::Boot { .. } => self.hunger_armed = true,
                _ => {}
            }
        }
        if rescued {
            self.rescue_s.push(now);
            self.far_since_reset = false;
            self.last_xy_m = None;
        }
        if t.dock_distance_m > FAR_M {
            self.far_since_reset = true;
        }

        let hungry = r.drives[0] > 0.0;
        self.saw_drives |= r.drives.iter().any(|d| *d != 0.0) || r.physiology[0] != 0.0;
        if t.powered {
            self.powered_ticks += 1;
            let bin = (now / ALIVE_BIN_S).clamp(0.0, 1e7) as usize;
            if self.alive_by_bin_s.len() <= bin {
                self.alive_by_bin_s.resize(bin + 1, 0.0);
            }
            self.alive_by_bin_s[bin] += dt_s;
            if hungry {
                self.hungry_ticks += 1;
            }
            if hungry && !self.was_hungry && self.hunger_armed {
                self.hunger_onsets.push(f64::from(t.soc));
                self.hunger_armed = false;
            }
            self.was_hungry = hungry;
        }

        self.seat(r, now, hungry);

        let (x, y) = (f64::from(t.x_m), f64::from(t.y_m));
        let mut speed = f64::INFINITY;
        if x.is_finite() && y.is_finite() {
            if let Some((px, py, ps)) = self.last_xy_m {
                let step_m = (x - px).hypot(y - py);
                self.distance_m += step_m;
                if now > ps {
                    speed = step_m / (now - ps);
                }
            }
            self.last_xy_m = Some((x, y, now));
        }
        if t.powered && self.seating.is_none() && speed.is_finite() {
            self.off_dock_ticks += 1;
            if speed < STALL_M_S {
                self.stalled_ticks += 1;
            }
        }
    }

    /// Seating bookkeeping for one tick.
    fn seat(&mut self, r: &TickRecord, now: f64, hungry: bool) {
        let t = &r.truth;
        match (&mut self.seating, t.contact) {
            (None, true) => {
                self.seating = Some(Seating {
                    start_s: now,
                    open_since_s: None,
                    far_before: self.far_since_reset,
                    hungry_at_start: hungry,
                    charged: false,
                    full_since_s: None,
                });
                self.far_since_reset = false;
            }
            (Some(s), true) => s.open_since_s = None,
            (Some(s), false) => {
                let opened = *s.open_since_s.get_or_insert(now);
                if now - opened >= CHATTER_S {
                    let s = *s;
                    self.end_seating(&s, opened);
                    self.seating = None;
                }
            }
            (None, false) => {}
        }
        if let Some(s) = &mut self.seating {
            if t.contact && t.charge_current_a > super::summary::CHARGING_THRESHOLD_A {
                s.charged = true;
            }
            if t.station_state == StationState::Full && s.full_since_s.is_none() {
                s.full_since_s = Some(now);
            }
        }
    }

    fn end_seating(&mut self, s: &Seating, end_s: f64) {
        let length = (end_s - s.start_s).max(0.0);
        self.seated_s.push(length);
        if s.hungry_at_start {
            self.seated_hungry_s.push(length);
        }
        if let Some(full) = s.full_since_s {
            self.full_to_leave_s.push((end_s - full).max(0.0));
        }
        if s.far_before && length >= SELF_DOCK_HOLD_S {
            self.self_dock_spans_s.push([s.start_s, end_s]);
            if s.hungry_at_start {
                self.self_docks_hungry += 1;
            }
        }
        if s.charged {
            self.hunger_armed = true;
        }
    }

    /// Powered hours before and after `mid_s`.
    fn alive_h_around(&self, mid_s: f64) -> (f64, f64) {
        let mut halves = (0.0, 0.0);
        for (b, alive) in self.alive_by_bin_s.iter().enumerate() {
            let start = b as f64 * ALIVE_BIN_S;
            let before = ((mid_s - start) / ALIVE_BIN_S).clamp(0.0, 1.0);
            halves.0 += alive * before / 3_600.0;
            halves.1 += alive * (1.0 - before) / 3_600.0;
        }
        halves
    }

    /// Ticks the robot was powered so far.
    pub fn powered_ticks(&self) -> u64 {
        self.powered_ticks
    }

    /// When the caretaker carried the robot back, simulated seconds.
    pub fn rescue_times_s(&self) -> &[f64] {
        &self.rescue_s
    }

    /// Distance the robot drove so far (a carry is not driving), m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// The figures of a run that covered `sim_s` seconds. A seating still
    /// open at the end counts as ending then.
    pub fn finish(mut self, sim_s: f64) -> Storyline {
        if let Some(s) = self.seating.take() {
            let end = s.open_since_s.unwrap_or(sim_s);
            self.end_seating(&s, end);
        }
        let share = |part: u64, whole: u64| {
            if whole == 0 {
                0.0
            } else {
                part as f64 / whole as f64
            }
        };
        let per_h = |n: usize, h: f64| if h > 0.0 { n as f64 / h } else { 0.0 };
        let (first_h, second_h) = self.alive_h_around(0.5 * sim_s);
        let docks = self.self_dock_spans_s.len();
        let in_first = self
            .self_dock_spans_s
            .iter()
            .filter(|[start, _]| *start < 0.5 * sim_s)
            .count();
        let in_second = docks - in_first;
        let bins = (sim_s / SELF_DOCK_BIN_S).ceil().max(1.0) as usize;
        let mut by_bin = vec![0u32; bins];
        for [start, _] in &self.self_dock_spans_s {
            let b = ((start / SELF_DOCK_BIN_S).max(0.0) as usize).min(bins - 1);
            by_bin[b] += 1;
        }
        let quarter_s = 0.25 * sim_s;
        let per_day = |n: usize| {
            if quarter_s > 0.0 {
                n as f64 * 86_400.0 / quarter_s
            } else {
                0.0
            }
        };
        let first_quarter = self.rescue_s.iter().filter(|t| **t < quarter_s).count();
        let last_quarter = self
            .rescue_s
            .iter()
            .filter(|t| **t >= sim_s - quarter_s)
            .count();
        Storyline {
            rescue_rate_drop_per_day: per_day(first_quarter) - per_day(last_quarter),
            self_docks: docks as u32,
            self_docks_hungry: self.self_docks_hungry,
            self_docks_per_alive_h: per_h(docks, first_h + second_h),
            self_docks_by_bin: by_bin,
            self_dock_spans_s: self.self_dock_spans_s,
            self_dock_rate_gain_per_h: per_h(in_second, second_h) - per_h(in_first, first_h),
            docking_episodes: self.seated_s.iter().filter(|s| **s >= EPISODE_S).count() as u32,
            seated_s_median: quantile(&mut self.seated_s, 0.5).unwrap_or(0.0),
            seated_s_p90: quantile(&mut self.seated_s, 0.9).unwrap_or(0.0),
            seated_s_median_hungry: quantile(&mut self.seated_hungry_s, 0.5).unwrap_or(0.0),
            full_to_leave_s_median: quantile(&mut self.full_to_leave_s, 0.5),
            hunger_onset_soc: if self.saw_drives {
                quantile(&mut self.hunger_onsets, 0.5)
            } else {
                None
            },
            hungry_fraction: share(self.hungry_ticks, self.powered_ticks),
            stall_fraction: share(self.stalled_ticks, self.off_dock_ticks),
        }
    }
}

/// The q-quantile of `values` (nearest rank), `None` when empty.
fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len());
    Some(values[rank - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::{Truth, VARIABLES};

    const HZ: u32 = 20;

    /// A hand-made trace: one record per tick at 20 Hz.
    struct Trace {
        tracker: StorylineTracker,
        tick: u32,
    }

    impl Trace {
        fn new() -> Self {
            Self {
                tracker: StorylineTracker::new(),
                tick: 0,
            }
        }

        /// `seconds` of ticks with the truth and energy drive `make` gives.
        fn run(
            &mut self,
            seconds: f64,
            mut make: impl FnMut(f64) -> (Truth, f32),
            events: &[EventKind],
        ) {
            let ticks = (seconds * f64::from(HZ)).round() as u32;
            for k in 0..ticks {
                let sim_s = f64::from(self.tick) / f64::from(HZ);
                let (truth, energy_drive) = make(sim_s);
                let mut drives = [0.0; VARIABLES.len()];
                drives[0] = energy_drive;
                let r = TickRecord {
                    tick: self.tick,
                    sim_s,
                    sensors: Vec::new(),
                    actions: Vec::new(),
                    physiology: [0.5; VARIABLES.len()],
                    drives,
                    fuzz: 0.0,
                    truth,
                };
                let evs: Vec<Event> = if k == 0 {
                    events
                        .iter()
                        .map(|kind| Event {
                            tick: self.tick,
                            kind: kind.clone(),
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                self.tracker.observe(&r, &evs, HZ);
                self.tick += 1;
            }
        }

        fn finish(self) -> Storyline {
            let sim_s = f64::from(self.tick) / f64::from(HZ);
            self.tracker.finish(sim_s)
        }
    }

    fn truth(x_m: f32, dock_distance_m: f32, contact: bool, soc: f32) -> Truth {
        Truth {
            x_m,
            y_m: 0.0,
            yaw_deg: 0.0,
            soc,
            contact,
            pin_compression_m: [0.0; 2],
            pin_force_n: [0.0; 2],
            charge_current_a: if contact { 0.5 } else { 0.0 },
            battery_v: 3.8,
            station_state: if contact {
                StationState::Charging
            } else {
                StationState::Idle
            },
            powered: true,
            dock_distance_m,
        }
    }

    /// Wanders at 0.1 m/s from `x` for `seconds`, `dist` m from the dock.
    fn wander(trace: &mut Trace, seconds: f64, dist: f32, hungry: bool) {
        let start = f64::from(trace.tick) / f64::from(HZ);
        trace.run(
            seconds,
            |t| {
                (
                    truth((0.1 * (t - start)) as f32, dist, false, 0.4),
                    if hungry { 0.2 } else { 0.0 },
                )
            },
            &[],
        );
    }

    fn sit(trace: &mut Trace, seconds: f64, hungry: bool) {
        trace.run(
            seconds,
            |_| (truth(0.0, 0.1, true, 0.4), if hungry { 0.2 } else { 0.0 }),
            &[],
        );
    }

    #[test]
    fn a_hungry_return_from_afar_held_a_minute_is_one_self_dock() {
        let mut t = Trace::new();
        wander(&mut t, 30.0, 1.5, true);
        wander(&mut t, 10.0, 0.5, true);
        sit(&mut t, 90.0, true);
        wander(&mut t, 30.0, 0.5, false);
        let s = t.finish();
        assert_eq!(s.self_docks, 1);
        assert_eq!(s.self_docks_hungry, 1);
        assert_eq!(s.docking_episodes, 1);
        assert!(
            (s.seated_s_median - 90.0).abs() < 0.1,
            "{}",
            s.seated_s_median
        );
    }

    #[test]
    fn a_seating_that_never_left_the_dock_neighbourhood_is_not_a_self_dock() {
        let mut t = Trace::new();
        wander(&mut t, 30.0, 0.8, true);
        sit(&mut t, 90.0, true);
        wander(&mut t, 10.0, 0.8, true);
        let s = t.finish();
        assert_eq!((s.self_docks, s.docking_episodes), (0, 1));
    }

    #[test]
    fn a_short_seating_from_afar_is_not_a_self_dock_and_a_rescue_resets_far() {
        let mut t = Trace::new();
        wander(&mut t, 10.0, 2.0, true);
        sit(&mut t, 30.0, true); // too short
        wander(&mut t, 10.0, 2.0, true);
        t.run(
            1.0,
            |_| (truth(0.0, 0.1, false, 0.0), 0.5),
            &[EventKind::Rescue {
                how: "seated".into(),
            }],
        );
        sit(&mut t, 120.0, true); // after a rescue: not far since
        let s = t.finish();
        assert_eq!(s.self_docks, 0);
        assert_eq!(s.docking_episodes, 2);
    }

    #[test]
    fn pin_chatter_inside_one_seating_is_one_episode() {
        let mut t = Trace::new();
        wander(&mut t, 20.0, 1.5, true);
        for _ in 0..20 {
            sit(&mut t, 4.0, true);
            t.run(1.0, |_| (truth(0.0, 0.1, false, 0.4), 0.2), &[]);
        }
        wander(&mut t, 10.0, 0.5, false);
        let s = t.finish();
        assert_eq!(s.docking_episodes, 1);
        assert_eq!(s.self_docks, 1);
        assert!(
            (s.seated_s_median - 99.0).abs() < 0.2,
            "{}",
            s.seated_s_median
        );
    }

    #[test]
    fn hunger_onset_is_the_charge_when_the_energy_drive_first_leaves_its_band() {
        let mut t = Trace::new();
        // Charge falls from 0.6 over 100 s; hunger begins at 0.3.
        t.run(
            100.0,
            |s| {
                let soc = (0.6 - 0.006 * s) as f32;
                (
                    truth(0.0, 2.0, false, soc),
                    if soc < 0.3 { 0.1 } else { 0.0 },
                )
            },
            &[],
        );
        let s = t.finish();
        let onset = s.hunger_onset_soc.expect("hunger began");
        assert!((onset - 0.3).abs() < 0.002, "{onset}");
        assert!(
            (s.hungry_fraction - 0.5).abs() < 0.01,
            "{}",
            s.hungry_fraction
        );
    }

    #[test]
    fn stall_fraction_counts_slow_powered_ticks_off_the_dock_only() {
        let mut t = Trace::new();
        wander(&mut t, 30.0, 2.0, false);
        t.run(30.0, |_| (truth(3.0, 2.0, false, 0.5), 0.0), &[]); // standing still
        sit(&mut t, 60.0, false); // on the dock: not a stall
        let s = t.finish();
        assert!(
            (s.stall_fraction - 0.5).abs() < 0.02,
            "{}",
            s.stall_fraction
        );
    }

    #[test]
    fn rescues_early_in_life_make_a_positive_rescue_rate_drop() {
        let mut t = Trace::new();
        let rescue = [EventKind::Rescue {
            how: "seated".into(),
        }];
        t.run(1.0, |_| (truth(0.0, 0.1, false, 0.0), 0.5), &rescue);
        t.run(1.0, |_| (truth(0.0, 0.1, false, 0.0), 0.5), &rescue);
        wander(&mut t, 398.0, 2.0, false);
        let s = t.finish();
        // Two rescues in the first 100 s: 2 × 864 per day, none at the end.
        assert!(
            (s.rescue_rate_drop_per_day - 1728.0).abs() < 1e-6,
            "{}",
            s.rescue_rate_drop_per_day
        );
    }

    #[test]
    fn self_docks_late_in_life_make_a_positive_rate_gain() {
        let mut t = Trace::new();
        wander(&mut t, 600.0, 2.0, false);
        for _ in 0..3 {
            wander(&mut t, 60.0, 2.0, true);
            sit(&mut t, 80.0, true);
        }
        let s = t.finish();
        assert_eq!(s.self_docks, 3);
        assert!(
            s.self_dock_rate_gain_per_h > 0.0,
            "{}",
            s.self_dock_rate_gain_per_h
        );
        assert!(s.self_docks_per_alive_h > 0.0);
    }
}
