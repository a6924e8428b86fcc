//! Spatial memory: place cells keyed by what the organism senses, never by
//! pose. A place is the order-independent key of slow-filtered, binned
//! exteroceptive readings (the channels whose schema gives `place_bins`).
//!
//! Each cell holds visits, recency and a value `V` of expected drive
//! improvement. Values propagate TD-style across observed transitions:
//! leaving `p` for `q` after a dwell that improved drives by `R`,
//! `V(p) += α(R + γ·V(q) − V(p))`, so value spreads outward from the dock
//! instead of staying on it. A transition memory records "the action taken
//! here led there"; the spatial bias favours the action that led to the best
//! better place.
//!
//! Invariants: [`PLACE_CELLS`] cells and [`TRANSITION_WAYS`] transitions per
//! cell, never more; a tick scans at most the cells plus one cell's
//! transitions; values stay within ±[`VALUE_LIMIT`].

use super::action_code;
use crate::fixed_point::{Fx, ZERO};
use serde::{Deserialize, Serialize};

/// Number of place cells.
pub const PLACE_CELLS: usize = 64;
/// Transitions remembered per cell.
pub const TRANSITION_WAYS: usize = 4;
/// Bound on place values.
pub const VALUE_LIMIT: Fx = Fx::lit("4");

/// One place. `visits == 0` marks an empty cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlaceCell {
    /// The sensory key of the place.
    pub key: u32,
    /// Ticks spent here (saturating).
    pub visits: u16,
    /// Organism age at the last visit.
    pub last_visit: u32,
    /// Expected drive improvement from here on.
    pub value: Fx,
}

/// "Taking this action here led to that place." `count == 0` marks empty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    /// Quantised mean action of the dwell that ended in the transition.
    pub action: u16,
    /// Times observed (saturating).
    pub count: u16,
    /// Destination cell index.
    pub to: u8,
    /// Destination key, to detect a reused cell.
    pub to_key: u32,
}

/// The parameters a spatial step needs.
#[derive(Clone, Copy, Debug)]
pub struct TdParams {
    /// Learning rate α.
    pub alpha: Fx,
    /// Discount γ.
    pub gamma: Fx,
    /// Deadband for a dwell's mean action.
    pub action_deadband: Fx,
}

/// Place cells, their transitions and the current dwell.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpatialMemory<const A: usize> {
    /// The cells.
    pub cells: [PlaceCell; PLACE_CELLS],
    /// Per cell, where actions from it led.
    pub transitions: [[Transition; TRANSITION_WAYS]; PLACE_CELLS],
    /// The cell the organism is in.
    pub current: Option<u8>,
    /// Drive improvement gathered during the current dwell.
    pub dwell_reward: Fx,
    /// Sum of normalised actions during the current dwell (wide, exact).
    pub dwell_action: [i64; A],
    /// Ticks in the current dwell.
    pub dwell_ticks: u32,
}

impl<const A: usize> Default for SpatialMemory<A> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const A: usize> SpatialMemory<A> {
    /// An empty memory.
    pub const fn new() -> Self {
        Self {
            cells: [PlaceCell {
                key: 0,
                visits: 0,
                last_visit: 0,
                value: ZERO,
            }; PLACE_CELLS],
            transitions: [[Transition {
                action: 0,
                count: 0,
                to: 0,
                to_key: 0,
            }; TRANSITION_WAYS]; PLACE_CELLS],
            current: None,
            dwell_reward: ZERO,
            dwell_action: [0; A],
            dwell_ticks: 0,
        }
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// Finds the cell for `key`, or recycles the least recently visited one
    /// (never `keep`).
    fn cell_for(&mut self, key: u32, now: u32, keep: Option<u8>) -> u8 {
        let mut victim: Option<(usize, bool, u32)> = None;
        for (i, c) in self.cells.iter().enumerate() {
            if c.visits > 0 && c.key == key {
                return i as u8;
            }
            if keep == Some(i as u8) {
                continue;
            }
            let empty = c.visits == 0;
            let better = victim
                .is_none_or(|(_, ve, vl)| (empty && !ve) || (empty == ve && c.last_visit < vl));
            if better {
                victim = Some((i, empty, c.last_visit));
            }
        }
        let i = victim.map_or(0, |v| v.0);
        self.cells[i] = PlaceCell {
            key,
            visits: 0,
            last_visit: now,
            value: ZERO,
        };
        self.transitions[i] = [Transition::default(); TRANSITION_WAYS];
        i as u8
    }

    /// One tick in the place keyed `key`: `reward` is this tick's drive
    /// improvement, `action` the normalised command just issued. Returns the
    /// current cell.
    pub fn step(&mut self, key: u32, now: u32, reward: Fx, action: &[Fx], td: &TdParams) -> u8 {
        let here = self.cell_for(key, now, self.current);
        if let Some(prev) = self.current.filter(|p| *p != here) {
            self.learn_transition(prev, here, td);
        }
        let cell = &mut self.cells[usize::from(here)];
        cell.visits = cell.visits.saturating_add(1);
        cell.last_visit = now;
        self.current = Some(here);
        self.dwell_reward = self.dwell_reward.saturating_add(reward);
        for (sum, a) in self.dwell_action.iter_mut().zip(action) {
            *sum = sum.wrapping_add(i64::from(a.to_bits()));
        }
        self.dwell_ticks = self.dwell_ticks.saturating_add(1);
        here
    }

    fn learn_transition(&mut self, from: u8, to: u8, td: &TdParams) {
        let (f, t) = (usize::from(from), usize::from(to));
        let target = self.dwell_reward + td.gamma * self.cells[t].value;
        let v = &mut self.cells[f].value;
        *v = (*v + td.alpha * (target - *v)).clamp(-VALUE_LIMIT, VALUE_LIMIT);

        let ticks = i64::from(self.dwell_ticks.max(1));
        let code = action_code::encode(self.dwell_action.iter().map(|sum| {
            let mean = (sum / ticks).clamp(i64::from(i32::MIN), i64::from(i32::MAX));
            action_code::quantise(Fx::from_bits(mean as i32), td.action_deadband)
        }));
        let to_key = self.cells[t].key;
        let ways = &mut self.transitions[f];
        let slot = ways
            .iter()
            .position(|w| w.count > 0 && w.action == code && w.to_key == to_key)
            .or_else(|| {
                // Replace the least observed way (first on ties).
                let mut min = 0;
                for (i, w) in ways.iter().enumerate() {
                    if w.count < ways[min].count {
                        min = i;
                    }
                }
                Some(min)
            })
            .unwrap_or(0);
        let w = &mut ways[slot];
        if w.count > 0 && w.action == code && w.to_key == to_key {
            w.count = w.count.saturating_add(1);
        } else {
            *w = Transition {
                action: code,
                count: 1,
                to,
                to_key,
            };
        }
        self.dwell_reward = ZERO;
        self.dwell_action = [0; A];
        self.dwell_ticks = 0;
    }

    /// The action code of the transition from the current cell to the most
    /// valuable place that is better than here, with its value gain.
    pub fn best_action(&self) -> Option<(u16, Fx)> {
        let here = usize::from(self.current?);
        let v_here = self.cells[here].value;
        let mut best: Option<(u16, Fx, u16)> = None;
        for w in &self.transitions[here] {
            let dest = &self.cells[usize::from(w.to)];
            if w.count == 0 || dest.visits == 0 || dest.key != w.to_key {
                continue;
            }
            let gain = dest.value - v_here;
            let better = best.is_none_or(|(_, g, n)| gain > g || (gain == g && w.count > n));
            if gain > ZERO && better {
                best = Some((w.action, gain, w.count));
            }
        }
        best.map(|(a, g, _)| (a, g))
    }

    /// Cells in use (walks the cells: for reports).
    pub fn occupied(&self) -> usize {
        self.cells.iter().filter(|c| c.visits > 0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn td() -> TdParams {
        TdParams {
            alpha: Fx::from_num(0.2),
            gamma: Fx::from_num(0.9),
            action_deadband: Fx::from_num(0.05),
        }
    }

    #[test]
    fn value_propagates_back_across_transitions() {
        let mut m = SpatialMemory::<2>::new();
        let fwd = [Fx::from_num(0.5); 2];
        // Walk a→b→c repeatedly, rewarded only on arrival at c.
        for lap in 0..30 {
            let t = lap * 10;
            m.step(1, t, ZERO, &fwd, &td());
            m.step(2, t + 1, ZERO, &fwd, &td());
            m.step(3, t + 2, Fx::from_num(0.5), &fwd, &td());
            m.step(9, t + 3, ZERO, &fwd, &td()); // leave c so its dwell is learnt
        }
        let value = |k: u32| {
            m.cells
                .iter()
                .find(|c| c.key == k)
                .map_or(ZERO, |c| c.value)
        };
        assert!(value(3) > value(2), "c {} > b {}", value(3), value(2));
        assert!(value(2) > value(1), "b {} > a {}", value(2), value(1));
        assert!(value(1) > ZERO, "value reached the start");
    }

    #[test]
    fn bias_points_along_the_transition_to_a_better_place() {
        let mut m = SpatialMemory::<2>::new();
        let left = [Fx::from_num(-0.5), Fx::from_num(0.5)];
        for lap in 0..20 {
            m.step(1, lap * 3, ZERO, &left, &td());
            m.step(2, lap * 3 + 1, Fx::from_num(1), &left, &td());
            m.step(3, lap * 3 + 2, ZERO, &left, &td());
        }
        m.step(1, 1000, ZERO, &left, &td());
        let (code, gain) = m.best_action().unwrap_or((0, ZERO));
        assert!(gain > ZERO);
        assert_eq!(action_code::direction(code, 0), Fx::from_num(-1));
        assert_eq!(action_code::direction(code, 1), Fx::from_num(1));
    }

    #[test]
    fn cells_never_exceed_their_number() {
        let mut m = SpatialMemory::<1>::new();
        for k in 0..1000u32 {
            m.step(k, k, ZERO, &[ZERO], &td());
        }
        assert_eq!(m.occupied(), PLACE_CELLS);
    }
}
