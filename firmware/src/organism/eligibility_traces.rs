//! Eligibility traces: credit for a drive improvement flows back over the
//! recent contingencies, weighted `λ^j` for the one observed `j` ticks ago,
//! so an energy gain at contact credits the approach and not only the last
//! action. `λ = 0` is one-step credit.
//!
//! Invariant: at most [`TRACE_LEN`] contingencies are credited per tick.

use super::contingency_memory::{ContingencyKey, ContingencyMemory};
use crate::fixed_point::{Fx, ONE, ZERO};
use serde::{Deserialize, Serialize};

/// How many recent contingencies a trace remembers (λ^32 ≈ 0.19 at 0.95).
pub const TRACE_LEN: usize = 32;

/// One traced contingency: where it was stored and what it was.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceEntry {
    /// Memory slot it was stored in.
    pub slot: u16,
    /// Its key, to skip it if the slot was reused since.
    pub key: ContingencyKey,
}

/// A ring of the most recent contingencies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EligibilityTraces {
    ring: [TraceEntry; TRACE_LEN],
    head: u8,
    len: u8,
}

/// `λ^j` for `j < TRACE_LEN`, computed once per configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceWeights([Fx; TRACE_LEN]);

impl TraceWeights {
    /// No credit flows; a placeholder until configured.
    pub const NONE: Self = Self([ZERO; TRACE_LEN]);

    /// Weights for trace decay `lambda`.
    pub fn new(lambda: Fx) -> Self {
        let lambda = lambda.clamp(ZERO, ONE);
        let mut w = [ZERO; TRACE_LEN];
        let mut p = ONE;
        for slot in &mut w {
            *slot = p;
            p *= lambda;
        }
        Self(w)
    }
}

impl EligibilityTraces {
    /// No contingency traced.
    pub const EMPTY: Self = Self {
        ring: [TraceEntry {
            slot: 0,
            key: ContingencyKey {
                action: 0,
                context: 0,
                sensor: 0,
            },
        }; TRACE_LEN],
        head: 0,
        len: 0,
    };

    /// Pushes the newest contingency, dropping the oldest when full.
    pub fn push(&mut self, entry: TraceEntry) {
        self.ring[usize::from(self.head)] = entry;
        self.head = ((usize::from(self.head) + 1) % TRACE_LEN) as u8;
        self.len = (usize::from(self.len) + 1).min(TRACE_LEN) as u8;
    }

    /// Moves each traced contingency's drive record toward `target`, with
    /// weight `λ^age`.
    pub fn credit<const C: usize>(
        &self,
        memory: &mut ContingencyMemory<C>,
        weights: &TraceWeights,
        target: Fx,
        rate: Fx,
    ) {
        for (age, weight) in weights.0.iter().enumerate().take(usize::from(self.len)) {
            if *weight == ZERO {
                break;
            }
            let at = (usize::from(self.head) + TRACE_LEN - 1 - age) % TRACE_LEN;
            let e = self.ring[at];
            memory.credit(e.slot, e.key, *weight, target, rate);
        }
    }

    /// Number of traced contingencies.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Oldest first, as stored: the raw ring, its head and length (for
    /// snapshots).
    pub fn raw(&self) -> (&[TraceEntry; TRACE_LEN], u8, u8) {
        (&self.ring, self.head, self.len)
    }

    /// Rebuilds a ring from [`Self::raw`] parts; out-of-range heads clamp.
    pub fn from_raw(ring: [TraceEntry; TRACE_LEN], head: u8, len: u8) -> Self {
        Self {
            ring,
            head: head % TRACE_LEN as u8,
            len: len.min(TRACE_LEN as u8),
        }
    }

    /// Whether nothing is traced yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::organism::contingency_memory::DecayTable;

    #[test]
    fn credit_reaches_back_with_geometric_weight_and_stops_at_zero_lambda() {
        let d = DecayTable::new(Fx::from_num(0.005), 4);
        for (lambda, expect_old_credited) in [(0.95, true), (0.0, false)] {
            let mut m = ContingencyMemory::<32>::new();
            let mut t = EligibilityTraces::default();
            let mut keys = [ContingencyKey::default(); 3];
            for (i, k) in keys.iter_mut().enumerate() {
                k.sensor = i as u32 + 1;
                let slot = m
                    .observe(*k, 0, 0, Fx::from_num(0.1), &d, false)
                    .slot
                    .unwrap_or(0);
                t.push(TraceEntry { slot, key: *k });
            }
            t.credit(&mut m, &TraceWeights::new(Fx::from_num(lambda)), ONE, ONE);
            let credit = |k: ContingencyKey| {
                m.slots()
                    .iter()
                    .find(|e| e.key == k)
                    .map(|e| e.credit())
                    .unwrap_or(ZERO)
            };
            assert!(
                credit(keys[2]) > Fx::from_num(0.99),
                "newest gets full credit"
            );
            assert_eq!(credit(keys[0]) > ZERO, expect_old_credited, "λ = {lambda}");
            if expect_old_credited {
                assert!(credit(keys[0]) < credit(keys[1]));
            }
        }
    }
}
