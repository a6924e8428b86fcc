//! `summary.json`: the run's numbers, which CI reads and `summary.<field>`
//! expectations ask.
//!
//! What it does: [`SummaryBuilder`] accumulates counters from each tick's
//! [`TickRecord`] and [`Event`]s; [`SummaryBuilder::finish`] adds what only
//! the loop knows (wall time, state hash, clamp count, expectation results).
//!
//! What it must not know: how expectations are evaluated or how the loop
//! measures time; it is handed numbers.
//!
//! Invariants:
//! - memory does not grow with the ticks: counters, a few previous values,
//!   a fixed log-bucketed histogram of tick durations (never the samples),
//!   and the [`super::storyline`] figures (a number per seating);
//! - every number in a finished [`Summary`] is finite, so `summary.json`
//!   always parses back to an equal [`Summary`];
//! - everything but `wall_s`, `real_time_factor` and `tick_ns` is a function
//!   of the records and events alone.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::RecordError;
use super::storyline::{Storyline, StorylineTracker};
use crate::signals::{Event, EventKind, MemoryFigures, TickRecord, VARIABLES};

/// Charge current above which the robot counts as charging: above pin
/// leakage and sensor noise, far below any real charge current.
pub const CHARGING_THRESHOLD_A: f32 = 0.010;

/// Side of the floor cells that coverage and visit entropy count, metres:
/// about the robot's radius, so a cell is a place it can be told to be in.
pub const COVERAGE_CELL_M: f64 = 0.1;

/// Seconds in a simulated day.
pub const DAY_S: f64 = 86_400.0;

/// Seconds in a simulated hour, the bins of `rescues_by_hour`.
pub const HOUR_S: f64 = 3_600.0;

/// The verdict on one scenario expectation.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
pub struct ExpectationResult {
    /// The expectation as the scenario names it.
    pub name: String,
    /// Whether it held.
    pub passed: bool,
    /// Why it passed or failed (the observed value, the tick at fault).
    pub detail: String,
}

/// How long the loop took per tick, wall clock, nanoseconds.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct TickNs {
    /// Median, within the histogram's resolution (about 6 %).
    pub p50: u64,
    /// Slowest tick, exact.
    pub max: u64,
}

/// A run's numbers, as written to `summary.json`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Scenario seed.
    pub seed: u64,
    /// Who drove the robot: `organism`, or an observer-side comparator.
    #[serde(default)]
    pub controller: String,
    /// Where the firmware ran: `native`, `board-emu`, `qemu`, `serial:PORT@BAUD`.
    #[serde(default)]
    pub backend: String,
    /// How the serial line fared; `None` for a backend without one.
    #[serde(default)]
    pub serial: Option<crate::link::serial::SerialStats>,
    /// Ticks observed.
    pub ticks: u64,
    /// Simulated time covered, seconds.
    pub sim_s: f64,
    /// Wall-clock time of the run, seconds.
    pub wall_s: f64,
    /// `sim_s / wall_s`; 0 when wall time was not measured.
    pub real_time_factor: f64,
    /// Episodes of electrical contact with the dock.
    pub dock_contacts: u32,
    /// Time with charge current above [`CHARGING_THRESHOLD_A`], seconds.
    pub charging_s: f64,
    /// Lowest state of charge, 0..1 (0 for a run without ticks).
    pub min_soc: f64,
    /// State of charge at the last tick, 0..1 (0 for a run without ticks).
    pub final_soc: f64,
    /// Bumper closures.
    pub collisions: u32,
    /// Path length of the true pose, metres; caretaker moves excluded.
    pub distance_m: f64,
    /// Brownouts.
    pub brownouts: u32,
    /// Caretaker interventions.
    pub rescues: u32,
    /// Rescues in each simulated hour of the run (the last may be partial),
    /// from which sweeps draw their learning curves.
    pub rescues_by_hour: Vec<u32>,
    /// Time the electronics were powered: the organism's time alive, seconds.
    pub alive_s: f64,
    /// When the first brownout happened, seconds; `None` if it never did.
    pub first_brownout_s: Option<f64>,
    /// Fraction of the arena's floor cells ([`COVERAGE_CELL_M`]) the robot
    /// visited, from ground truth.
    pub coverage: f64,
    /// Shannon entropy of the ticks spent per floor cell, over the log of
    /// the cell count: 0 all in one cell, 1 evenly everywhere.
    pub visit_entropy: f64,
    /// Homeostasis quality: the variance over powered ticks of each
    /// physiology variable, averaged over the seven; `None` when the link
    /// shows no physiology (a comparator, a board without introspection).
    pub physiology_variance: Option<f64>,
    /// The twin's state hash at the end, hex u64 (16 digits).
    pub state_hash: String,
    /// Sensor values clamped at the body boundary.
    pub clamped_inputs: u64,
    /// Every expectation's verdict, in scenario order.
    pub expectations: Vec<ExpectationResult>,
    /// Wall-clock tick durations.
    pub tick_ns: TickNs,
    /// Whether the storyline shows: hunger, feeding, self-docks. Nested,
    /// not flattened: under serde_json's `arbitrary_precision` (which
    /// defmt-decoder turns on) a flattened float does not read back.
    #[serde(default)]
    pub storyline: Storyline,
    /// The organism's memory health as of the end of the run; `None` where
    /// the link cannot tell.
    #[serde(default)]
    pub memory: Option<MemoryFigures>,
}

impl Summary {
    /// Names [`Self::field`] answers, for error messages listing valid names.
    pub const FIELDS: [&'static str; 36] = [
        "ticks",
        "sim_s",
        "wall_s",
        "real_time_factor",
        "dock_contacts",
        "charging_s",
        "min_soc",
        "final_soc",
        "collisions",
        "distance_m",
        "brownouts",
        "rescues",
        "alive_s",
        "coverage",
        "visit_entropy",
        "physiology_variance",
        "clamped_inputs",
        "tick_ns.p50",
        "tick_ns.max",
        "self_docks",
        "self_docks_hungry",
        "self_docks_per_alive_h",
        "self_dock_rate_gain_per_h",
        "docking_episodes",
        "seated_s_median",
        "seated_s_p90",
        "seated_s_median_hungry",
        "full_to_leave_s_median",
        "hunger_onset_soc",
        "hungry_fraction",
        "stall_fraction",
        "rescue_rate_drop_per_day",
        "memory.live_contingencies",
        "memory.contexts",
        "memory.place_cells",
        "memory.place_value_spread",
    ];

    /// A numeric field by name (see [`Self::FIELDS`]), for `summary.<field>`
    /// expectations; `None` for an unknown or non-numeric name. The seed and
    /// the hash are left out: as `f64` they would lose digits.
    pub fn field(&self, name: &str) -> Option<f64> {
        // Counts above 2^53 do not happen in a run; `as` is exact below it.
        Some(match name {
            "ticks" => self.ticks as f64,
            "sim_s" => self.sim_s,
            "wall_s" => self.wall_s,
            "real_time_factor" => self.real_time_factor,
            "dock_contacts" => f64::from(self.dock_contacts),
            "charging_s" => self.charging_s,
            "min_soc" => self.min_soc,
            "final_soc" => self.final_soc,
            "collisions" => f64::from(self.collisions),
            "distance_m" => self.distance_m,
            "brownouts" => f64::from(self.brownouts),
            "rescues" => f64::from(self.rescues),
            "alive_s" => self.alive_s,
            "coverage" => self.coverage,
            "visit_entropy" => self.visit_entropy,
            "physiology_variance" => return self.physiology_variance,
            "clamped_inputs" => self.clamped_inputs as f64,
            "tick_ns.p50" => self.tick_ns.p50 as f64,
            "tick_ns.max" => self.tick_ns.max as f64,
            "self_docks" => f64::from(self.storyline.self_docks),
            "self_docks_hungry" => f64::from(self.storyline.self_docks_hungry),
            "self_docks_per_alive_h" => self.storyline.self_docks_per_alive_h,
            "self_dock_rate_gain_per_h" => self.storyline.self_dock_rate_gain_per_h,
            "docking_episodes" => f64::from(self.storyline.docking_episodes),
            "seated_s_median" => self.storyline.seated_s_median,
            "seated_s_p90" => self.storyline.seated_s_p90,
            "seated_s_median_hungry" => self.storyline.seated_s_median_hungry,
            "full_to_leave_s_median" => return self.storyline.full_to_leave_s_median,
            "hunger_onset_soc" => return self.storyline.hunger_onset_soc,
            "hungry_fraction" => self.storyline.hungry_fraction,
            "stall_fraction" => self.storyline.stall_fraction,
            "rescue_rate_drop_per_day" => self.storyline.rescue_rate_drop_per_day,
            "memory.live_contingencies" => f64::from(self.memory?.live_contingencies),
            "memory.contexts" => f64::from(self.memory?.contexts),
            "memory.place_cells" => f64::from(self.memory?.place_cells),
            "memory.place_value_spread" => self.memory?.place_value_spread,
            _ => return None,
        })
    }

    /// Whether every expectation held.
    pub fn passed(&self) -> bool {
        self.expectations.iter().all(|e| e.passed)
    }

    /// Writes `summary.json` (pretty, so diffs between runs read well).
    pub fn write(&self, path: &Path) -> Result<(), RecordError> {
        write_json(self, path)
    }

    /// Reads a `summary.json`.
    pub fn read(path: &Path) -> Result<Summary, RecordError> {
        let text = crate::input_file::read(path, crate::input_file::BINARY_CAP_BYTES).map_err(
            |source| RecordError::Io {
                path: path.to_path_buf(),
                source,
            },
        )?;
        serde_json::from_slice(&text).map_err(|source| RecordError::Json {
            path: path.to_path_buf(),
            context: String::new(),
            source,
        })
    }
}

/// A log-bucketed histogram of u64 samples: exact below 16, then 16
/// sub-buckets per power of two (relative error under 1/16). Fixed size, so
/// a two-hour run costs the same memory as a short one.
#[derive(Clone, Debug)]
struct LogHistogram {
    counts: Box<[u64; LogHistogram::BUCKETS]>,
    total: u64,
    max: u64,
}

impl LogHistogram {
    const SUB_BITS: u32 = 4;
    const SUB: u64 = 1 << Self::SUB_BITS;
    #[allow(clippy::cast_lossless)] // `From` is not const.
    const BUCKETS: usize = (Self::SUB + (64 - Self::SUB_BITS as u64) * Self::SUB) as usize;

    fn new() -> Self {
        Self {
            counts: Box::new([0; Self::BUCKETS]),
            total: 0,
            max: 0,
        }
    }

    fn bucket(v: u64) -> usize {
        if v < Self::SUB {
            return v as usize;
        }
        let exp = 63 - u64::from(v.leading_zeros()); // >= SUB_BITS
        let shift = exp - u64::from(Self::SUB_BITS);
        let sub = (v >> shift) & (Self::SUB - 1);
        (Self::SUB + shift * Self::SUB + sub) as usize
    }

    /// The middle of bucket `b`'s value range.
    fn representative(b: usize) -> u64 {
        let b = b as u64;
        if b < Self::SUB {
            return b;
        }
        let shift = (b - Self::SUB) / Self::SUB;
        let sub = (b - Self::SUB) % Self::SUB;
        let low = (Self::SUB + sub) << shift;
        let width = 1u64 << shift;
        low.saturating_add(width / 2)
    }

    fn record(&mut self, v: u64) {
        if let Some(c) = self.counts.get_mut(Self::bucket(v)) {
            *c += 1;
        }
        self.total += 1;
        self.max = self.max.max(v);
    }

    /// The q-quantile (0..1), never above the exact maximum.
    fn quantile(&self, q: f64) -> u64 {
        if self.total == 0 {
            return 0;
        }
        let rank = ((q * self.total as f64).ceil() as u64).clamp(1, self.total);
        let mut seen = 0;
        for (b, c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Self::representative(b).min(self.max);
            }
        }
        self.max
    }
}

/// Running mean and variance (Welford), constant memory.
#[derive(Clone, Copy, Debug, Default)]
struct Welford {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Welford {
    fn push(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.n += 1;
        let d = v - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (v - self.mean);
    }

    /// Population variance; 0 below two samples.
    fn variance(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            self.m2 / self.n as f64
        }
    }
}

/// Ticks spent in each [`COVERAGE_CELL_M`] floor cell of the arena.
#[derive(Clone, Debug)]
struct VisitGrid {
    half_m: (f64, f64),
    columns: usize,
    ticks: Vec<u64>,
}

impl VisitGrid {
    fn new((x_m, y_m): (f64, f64)) -> Self {
        let cells = |side: f64| (side / COVERAGE_CELL_M).ceil().clamp(1.0, 1000.0) as usize;
        let columns = cells(x_m);
        Self {
            half_m: (0.5 * x_m, 0.5 * y_m),
            columns,
            ticks: vec![0; columns * cells(y_m)],
        }
    }

    fn visit(&mut self, x: f64, y: f64) {
        let rows = self.ticks.len() / self.columns;
        let index = |v: f64, half: f64, n: usize| {
            (((v + half) / COVERAGE_CELL_M).floor().max(0.0) as usize).min(n - 1)
        };
        let cell =
            index(y, self.half_m.1, rows) * self.columns + index(x, self.half_m.0, self.columns);
        if let Some(t) = self.ticks.get_mut(cell) {
            *t += 1;
        }
    }

    fn coverage(&self) -> f64 {
        let visited = self.ticks.iter().filter(|t| **t > 0).count();
        visited as f64 / self.ticks.len() as f64
    }

    fn entropy(&self) -> f64 {
        let total: u64 = self.ticks.iter().sum();
        if total == 0 || self.ticks.len() < 2 {
            return 0.0;
        }
        let h: f64 = self
            .ticks
            .iter()
            .filter(|t| **t > 0)
            .map(|t| {
                let p = *t as f64 / total as f64;
                -p * p.ln()
            })
            .sum();
        h / (self.ticks.len() as f64).ln()
    }
}

/// Accumulates a [`Summary`] tick by tick.
#[derive(Clone, Debug)]
pub struct SummaryBuilder {
    scenario: String,
    seed: u64,
    tick_hz: u32,
    ticks: u64,
    last_sim_s: f64,
    dock_contacts: u32,
    was_in_contact: bool,
    charging_ticks: u64,
    min_soc: Option<f64>,
    final_soc: Option<f64>,
    collisions: u32,
    brownouts: u32,
    first_brownout_s: Option<f64>,
    visits: VisitGrid,
    physiology: [Welford; VARIABLES.len()],
    tick_ns: LogHistogram,
    storyline: StorylineTracker,
    memory: Option<MemoryFigures>,
}

impl SummaryBuilder {
    /// An empty summary of scenario `scenario` run with `seed` at `tick_hz`
    /// in an arena of `arena_m` (x, y), centred on the origin.
    pub fn new(scenario: &str, seed: u64, tick_hz: u32, arena_m: (f64, f64)) -> Self {
        Self {
            scenario: scenario.into(),
            seed,
            tick_hz,
            ticks: 0,
            last_sim_s: 0.0,
            dock_contacts: 0,
            was_in_contact: false,
            charging_ticks: 0,
            min_soc: None,
            final_soc: None,
            collisions: 0,
            brownouts: 0,
            first_brownout_s: None,
            visits: VisitGrid::new(arena_m),
            physiology: [Welford::default(); VARIABLES.len()],
            tick_ns: LogHistogram::new(),
            storyline: StorylineTracker::new(),
            memory: None,
        }
    }

    /// Takes in one tick, the events that happened with it, and how long the
    /// loop took for it (wall clock, nanoseconds).
    pub fn observe(&mut self, r: &TickRecord, events: &[Event], tick_ns: u64) {
        let t = &r.truth;
        self.ticks += 1;
        if r.sim_s.is_finite() {
            self.last_sim_s = r.sim_s;
        }
        // An episode starts at a rising edge; a run that starts docked has
        // one too.
        if t.contact && !self.was_in_contact {
            self.dock_contacts += 1;
        }
        self.was_in_contact = t.contact;
        if t.charge_current_a > CHARGING_THRESHOLD_A {
            self.charging_ticks += 1;
        }
        let soc = f64::from(t.soc);
        if soc.is_finite() {
            self.min_soc = Some(self.min_soc.map_or(soc, |m| m.min(soc)));
            self.final_soc = Some(soc);
        }

        if t.powered {
            // A link without introspection reports all zeros; the variance
            // then stays unknown rather than perfect.
            if r.physiology.iter().any(|v| *v != 0.0) {
                for (w, v) in self.physiology.iter_mut().zip(r.physiology) {
                    w.push(f64::from(v));
                }
            }
        }
        for e in events {
            match e.kind {
                EventKind::Collision => self.collisions += 1,
                EventKind::Brownout => {
                    self.brownouts += 1;
                    self.first_brownout_s.get_or_insert(r.sim_s);
                }
                _ => {}
            }
        }

        let (x, y) = (f64::from(t.x_m), f64::from(t.y_m));
        if x.is_finite() && y.is_finite() {
            self.visits.visit(x, y);
        }
        self.tick_ns.record(tick_ns);
        self.storyline.observe(r, events, self.tick_hz);
    }

    /// Takes in the organism's memory health, as the loop last asked it.
    pub fn observe_memory(&mut self, m: MemoryFigures) {
        self.memory = Some(m);
    }

    /// The summary, with what only the loop knows.
    pub fn finish(
        self,
        wall_s: f64,
        state_hash: u64,
        clamped_inputs: u64,
        expectations: Vec<ExpectationResult>,
    ) -> Summary {
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let dt_s = if self.tick_hz > 0 {
            1.0 / f64::from(self.tick_hz)
        } else {
            0.0
        };
        let sim_s = if self.tick_hz > 0 {
            self.ticks as f64 * dt_s
        } else {
            self.last_sim_s
        };
        let wall_s = finite(wall_s).max(0.0);
        let hours = (sim_s / HOUR_S).ceil().max(1.0) as usize;
        let rescue_times_s = self.storyline.rescue_times_s();
        let mut rescues_by_hour = vec![0u32; hours];
        for t in rescue_times_s {
            let hour = (t / HOUR_S).max(0.0) as usize;
            if rescues_by_hour.len() <= hour {
                rescues_by_hour.resize(hour + 1, 0);
            }
            rescues_by_hour[hour] += 1;
        }
        let rescues = rescue_times_s.len() as u32;
        let physiology_variance = (self.physiology[0].n > 1).then(|| {
            self.physiology.iter().map(Welford::variance).sum::<f64>()
                / self.physiology.len() as f64
        });
        let real_time_factor = if wall_s > 0.0 {
            finite(sim_s / wall_s)
        } else {
            0.0
        };
        Summary {
            scenario: self.scenario,
            seed: self.seed,
            controller: String::new(),
            backend: String::new(),
            serial: None,
            ticks: self.ticks,
            sim_s,
            wall_s,
            real_time_factor,
            dock_contacts: self.dock_contacts,
            charging_s: self.charging_ticks as f64 * dt_s,
            min_soc: self.min_soc.unwrap_or(0.0),
            final_soc: self.final_soc.unwrap_or(0.0),
            collisions: self.collisions,
            distance_m: finite(self.storyline.distance_m()),
            brownouts: self.brownouts,
            rescues,
            rescues_by_hour,
            alive_s: self.storyline.powered_ticks() as f64 * dt_s,
            first_brownout_s: self.first_brownout_s,
            coverage: self.visits.coverage(),
            visit_entropy: self.visits.entropy(),
            physiology_variance: physiology_variance.map(finite),
            state_hash: format!("{state_hash:016x}"),
            clamped_inputs,
            expectations,
            tick_ns: TickNs {
                p50: self.tick_ns.quantile(0.5),
                max: self.tick_ns.max,
            },
            storyline: self.storyline.finish(sim_s),
            memory: self.memory,
        }
    }
}

/// Writes `value` as pretty JSON with a final newline.
pub(super) fn write_json(value: &impl Serialize, path: &Path) -> Result<(), RecordError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|source| RecordError::Json {
        path: path.to_path_buf(),
        context: String::new(),
        source,
    })?;
    text.push('\n');
    std::fs::write(path, text).map_err(|source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_buckets_are_monotonic_and_cover_u64() {
        let mut last = 0;
        for v in (0..20_000u64).chain([u64::MAX / 2, u64::MAX]) {
            let b = LogHistogram::bucket(v);
            assert!(b < LogHistogram::BUCKETS);
            assert!(b >= last);
            last = b;
        }
    }

    #[test]
    fn histogram_median_is_within_a_sixteenth() {
        let mut h = LogHistogram::new();
        for v in 1..=10_001u64 {
            h.record(v * 1000);
        }
        let p50 = h.quantile(0.5) as f64;
        assert!((p50 / 5_001_000.0 - 1.0).abs() < 1.0 / 16.0, "{p50}");
        assert_eq!(h.max, 10_001_000);
    }
}
