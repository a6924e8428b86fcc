//! `population.json`: what several organisms in one world did together.
//!
//! What it does: [`PopulationBuilder`] sees every robot's tick and counts
//! what no single robot's summary can: how long the one dock was taken,
//! how often two robots touched, and how often a robot was pushed off the
//! pins by another. Each robot's own figures stay in its `summary.json`;
//! this file lists them side by side.
//!
//! What it must not know: how the robots are driven, or what a robot senses.
//!
//! Invariants: robots are listed in the world's order; a tick's records
//! come in that order too; the figures come from ground truth alone.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{RecordError, Summary};
use crate::signals::{EventKind, TickRecord};

/// Centre distance, beyond two radii, under which two robots touch, metres:
/// rapier keeps shells a few millimetres apart at contact.
const TOUCH_MARGIN_M: f64 = 0.005;

/// One robot's line of the population summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotLine {
    /// The robot's id.
    pub id: String,
    /// Docks it made itself ([`crate::record::storyline`]).
    pub self_docks: u32,
    /// Episodes of electrical contact with the dock.
    pub dock_contacts: u32,
    /// Time charging, seconds.
    pub charging_s: f64,
    /// Caretaker interventions.
    pub rescues: u32,
    /// Time its electronics were powered, seconds.
    pub alive_s: f64,
    /// State of charge at the end.
    pub final_soc: f64,
}

/// What the robots of one run did together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PopulationSummary {
    /// Scenario name.
    pub scenario: String,
    /// Scenario seed.
    pub seed: u64,
    /// The run's state hash (the twin and every life), hex u64.
    pub state_hash: String,
    /// Simulated time covered, seconds.
    pub sim_s: f64,
    /// Time some robot was on the pins, seconds.
    pub dock_occupied_s: f64,
    /// Times two robots came to touch (onsets, counted per pair).
    pub robot_contacts: u32,
    /// Times a robot left the pins while another robot touched it.
    pub displacements: u32,
    /// Each robot, in the world's order.
    pub robots: Vec<RobotLine>,
}

/// Builds a [`PopulationSummary`] tick by tick.
#[derive(Debug)]
pub struct PopulationBuilder {
    touch_m: f64,
    dt_s: f64,
    /// Ticks some robot was on the pins.
    occupied_ticks: u64,
    sim_s: f64,
    contacts: u32,
    displacements: u32,
    /// Per pair (i < j), row-major: whether they touched last tick.
    touching: Vec<bool>,
}

impl PopulationBuilder {
    /// A builder for `robots` robots of chassis radius `radius_m`, ticking
    /// at `tick_hz`.
    pub fn new(robots: usize, radius_m: f64, tick_hz: u32) -> Self {
        Self {
            touch_m: 2.0 * radius_m + TOUCH_MARGIN_M,
            dt_s: 1.0 / f64::from(tick_hz.max(1)),
            occupied_ticks: 0,
            sim_s: 0.0,
            contacts: 0,
            displacements: 0,
            touching: vec![false; robots * robots],
        }
    }

    /// One tick of every robot, in the world's order, with each robot's
    /// events of the tick.
    pub fn observe<'a>(
        &mut self,
        ticks: impl Iterator<Item = (&'a TickRecord, &'a [crate::signals::Event])>,
    ) {
        let ticks: Vec<_> = ticks.collect();
        let n = ticks.len();
        let distance = |i: usize, j: usize| {
            let (a, b) = (&ticks[i].0.truth, &ticks[j].0.truth);
            f64::from(a.x_m - b.x_m).hypot(f64::from(a.y_m - b.y_m))
        };
        for i in 0..n {
            for j in (i + 1)..n {
                let now = distance(i, j) <= self.touch_m;
                let slot = &mut self.touching[i * n + j];
                if now && !*slot {
                    self.contacts += 1;
                }
                *slot = now;
            }
        }
        for (i, (_, events)) in ticks.iter().enumerate() {
            let released = events
                .iter()
                .any(|e| matches!(e.kind, EventKind::DockRelease));
            if released && (0..n).any(|j| j != i && distance(i, j) <= self.touch_m) {
                self.displacements += 1;
            }
        }
        if ticks.iter().any(|(r, _)| r.truth.contact) {
            self.occupied_ticks += 1;
        }
        if let Some((r, _)) = ticks.first() {
            self.sim_s = r.sim_s + self.dt_s;
        }
    }

    /// The summary, given each robot's id and own summary.
    pub fn finish(self, robots: &[(&str, &Summary)]) -> PopulationSummary {
        let first = robots.first().map(|(_, s)| *s);
        PopulationSummary {
            scenario: first.map(|s| s.scenario.clone()).unwrap_or_default(),
            seed: first.map_or(0, |s| s.seed),
            state_hash: first.map(|s| s.state_hash.clone()).unwrap_or_default(),
            sim_s: self.sim_s,
            dock_occupied_s: self.occupied_ticks as f64 * self.dt_s,
            robot_contacts: self.contacts,
            displacements: self.displacements,
            robots: robots
                .iter()
                .map(|(id, s)| RobotLine {
                    id: (*id).to_owned(),
                    self_docks: s.storyline.self_docks,
                    dock_contacts: s.dock_contacts,
                    charging_s: s.charging_s,
                    rescues: s.rescues,
                    alive_s: s.alive_s,
                    final_soc: s.final_soc,
                })
                .collect(),
        }
    }
}

impl PopulationSummary {
    /// Writes the summary as pretty JSON.
    ///
    /// # Errors
    /// [`RecordError`] if the file cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), RecordError> {
        super::summary::write_json(self, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::{Event, Truth};

    fn at(tick: u32, x_m: f32, contact: bool) -> TickRecord {
        TickRecord::at(
            tick,
            Truth {
                contact,
                ..Truth::at(x_m, 0.0, 0.5)
            },
        )
    }

    #[test]
    fn touches_are_counted_once_per_meeting_and_a_release_beside_another_is_a_push() {
        let mut p = PopulationBuilder::new(2, 0.08, 20);
        let release = [Event {
            tick: 3,
            kind: EventKind::DockRelease,
        }];
        // (first robot's x and contact, its events; the second robot's x)
        let ticks: [(f32, bool, &[Event], f32); 6] = [
            (0.0, true, &[], 1.0),
            (0.0, true, &[], 0.17),       // near, not yet touching
            (0.0, true, &[], 0.16),       // they meet
            (0.0, false, &release, 0.16), // pushed off the pins
            (0.0, false, &[], 1.0),
            (0.0, false, &release, 0.16), // meet again; a release (no contact before) beside it
        ];
        for (t, (x, contact, events, other)) in ticks.into_iter().enumerate() {
            let (a, b) = (at(t as u32, x, contact), at(t as u32, other, false));
            p.observe([(&a, events), (&b, &[][..])].into_iter());
        }
        let s = p.finish(&[]);
        assert_eq!(s.robot_contacts, 2);
        assert_eq!(s.displacements, 2);
        assert!(
            (s.dock_occupied_s - 3.0 / 20.0).abs() < 1e-9,
            "{}",
            s.dock_occupied_s
        );
        assert!((s.sim_s - 6.0 / 20.0).abs() < 1e-9);
    }
}
