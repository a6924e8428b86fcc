//! The contingency memory: a bounded, decaying record of "when I changed my
//! action like this, in this context, my senses changed like that", with a
//! record of how the drives moved afterwards.
//!
//! - Keys are (quantised action delta, quantised sensor delta, coarse
//!   context); the sensor part is an order-independent [`super::keys`] sum.
//! - Storage is set-associative by context: `C / WAYS` sets of [`WAYS`]
//!   entries. A tick touches one set to learn and one set to bias the
//!   action, never the whole table.
//! - Strength follows `s += LEARN·(1 − s)` on each observation and decays by
//!   `(1 − DECAY)` per tick of age, applied lazily from the age since the
//!   entry was last touched (a table of `(1 − DECAY)^(2^k)` makes that at
//!   most 20 multiplies).
//! - A full set evicts its weakest entry (oldest on ties), where an entry's
//!   weight for eviction is its strength plus its credit's magnitude: what
//!   proved to matter, for good or ill, outlives what was merely seen.
//!
//! Invariants: at most `C` entries, ever; an observation touches at most
//! `WAYS` entries; nothing here allocates or panics.

use crate::fixed_point::{Fx, ONE, ZERO};
use serde::{Deserialize, Serialize};

/// Entries per set.
pub const WAYS: usize = 16;

/// Ages at or beyond `2^DECAY_BITS` ticks (14.6 h at 20 Hz) have decayed
/// to nothing: at the slowest decay (one Q16.16 step a tick) a strength
/// is then below 1 %.
const DECAY_BITS: usize = 20;

/// What a contingency is about.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ContingencyKey {
    /// Quantised action delta code (base-3 digits per actuator).
    pub action: u16,
    /// Coarse context: place and the variable in charge, hashed.
    pub context: u16,
    /// Quantised sensor delta, as an order-independent key.
    pub sensor: u32,
}

/// One remembered contingency. `strength == 0` marks an empty slot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Contingency {
    /// What it is about.
    pub key: ContingencyKey,
    /// Strength in Q0.16 at `touched`.
    pub strength: u16,
    /// How drives moved after it: traced drive improvement, Q1.14 in −1..1.
    pub credit: i16,
    /// Organism age when last touched.
    pub touched: u32,
    /// Sensor channels whose change it saw (bit per index); not part of
    /// behaviour, only used to find channels a new body lacks.
    pub channels: u32,
    /// Decays faster: it was learnt on channels the current body lacks.
    pub fast_fade: bool,
}

impl Contingency {
    /// The drive record as a number in −1..1.
    pub fn credit(&self) -> Fx {
        Fx::from_bits(i32::from(self.credit) << 2)
    }
}

/// Powers `(1 − DECAY)^(2^k)` in Q0.32, computed once per configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecayTable {
    powers: [u32; DECAY_BITS],
    fast_factor: u32,
}

impl DecayTable {
    /// No decay at all; a placeholder until configured.
    pub const NONE: Self = Self {
        powers: [u32::MAX; DECAY_BITS],
        fast_factor: 1,
    };

    /// The table for a per-tick decay; fast-fading entries age
    /// `fast_factor` times faster.
    pub fn new(decay: Fx, fast_factor: u8) -> Self {
        let keep = (ONE - decay.clamp(ZERO, ONE)).to_bits() as u64; // Q16
        let mut p = (keep << 16).min(u64::from(u32::MAX)); // Q32
        let mut powers = [0u32; DECAY_BITS];
        for slot in &mut powers {
            *slot = p as u32;
            p = (p * p) >> 32;
        }
        Self {
            powers,
            fast_factor: u32::from(fast_factor.max(1)),
        }
    }

    /// `strength · (1 − DECAY)^age`.
    pub fn decayed(&self, strength: u16, age: u32, fast: bool) -> u16 {
        let age = if fast {
            age.saturating_mul(self.fast_factor)
        } else {
            age
        };
        if age >> DECAY_BITS != 0 {
            return 0;
        }
        let mut s = u64::from(strength) << 16; // Q0.32
        for (bit, power) in self.powers.iter().enumerate() {
            if age & (1 << bit) != 0 {
                s = (s * u64::from(*power)) >> 32;
            }
        }
        (s >> 16) as u16
    }
}

/// How the contingency table is doing (see [`ContingencyMemory::health`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ContingencyHealth {
    /// Entries whose decayed strength is at least the live floor.
    pub live: u16,
    /// Distinct contexts among the live entries.
    pub contexts: u16,
    /// Live entries whose drive record is positive.
    pub credited: u16,
    /// Live entries whose drive record is negative.
    pub discredited: u16,
}

/// What observing a contingency found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Observation {
    /// `1 − strength` before this observation (1 for a new contingency).
    pub novelty: Fx,
    /// The slot now holding it (`None` when the memory is frozen and it was
    /// unknown).
    pub slot: Option<u16>,
}

/// The bounded contingency table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ContingencyMemory<const C: usize> {
    slots: [Contingency; C],
}

impl<const C: usize> Default for ContingencyMemory<C> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const C: usize> ContingencyMemory<C> {
    const SETS: usize = {
        assert!(
            C >= WAYS && C.is_multiple_of(WAYS),
            "capacity must be a multiple of WAYS"
        );
        assert!(C <= u16::MAX as usize, "slot indices are u16");
        C / WAYS
    };

    /// An empty memory.
    pub const fn new() -> Self {
        let _ = Self::SETS;
        Self {
            slots: [Contingency {
                key: ContingencyKey {
                    action: 0,
                    context: 0,
                    sensor: 0,
                },
                strength: 0,
                credit: 0,
                touched: 0,
                channels: 0,
                fast_fade: false,
            }; C],
        }
    }

    fn set(context: u16) -> core::ops::Range<usize> {
        let set = (super::keys::mix32(u32::from(context)) as usize) % Self::SETS;
        set * WAYS..(set + 1) * WAYS
    }

    /// Strength of slot `i` at age `now`.
    pub fn strength_at(&self, i: usize, now: u32, decay: &DecayTable) -> u16 {
        let e = &self.slots[i];
        decay.decayed(e.strength, now.wrapping_sub(e.touched), e.fast_fade)
    }

    /// Records one observation of `key` at age `now`: strengthens it, or
    /// stores it over the weakest entry of its set. `frozen` reads only.
    /// `channels` marks the channels that moved.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        key: ContingencyKey,
        channels: u32,
        now: u32,
        learn: Fx,
        decay: &DecayTable,
        frozen: bool,
    ) -> Observation {
        let learn = learn.clamp(ZERO, ONE).to_bits() as u32; // Q16
        let mut victim: Option<(usize, u16, u32)> = None;
        for i in Self::set(key.context) {
            let s = self.strength_at(i, now, decay);
            let e = &mut self.slots[i];
            if s > 0 && e.key == key {
                let novelty = ONE - Fx::from_bits(i32::from(s));
                if !frozen {
                    let gain = ((u32::from(u16::MAX - s) * learn) >> 16) as u16;
                    e.strength = s.saturating_add(gain).max(1);
                    e.touched = now;
                }
                return Observation {
                    novelty,
                    slot: Some(i as u16),
                };
            }
            let keep = if s == 0 {
                0
            } else {
                s.saturating_add(e.credit.unsigned_abs().saturating_mul(2))
            };
            let weaker =
                victim.is_none_or(|(_, vs, vt)| keep < vs || (keep == vs && e.touched < vt));
            if weaker {
                victim = Some((i, keep, e.touched));
            }
        }
        let slot = match victim {
            Some((i, _, _)) if !frozen => {
                self.slots[i] = Contingency {
                    key,
                    strength: (learn.min(u32::from(u16::MAX)) as u16).max(1),
                    credit: 0,
                    touched: now,
                    channels,
                    fast_fade: false,
                };
                Some(i as u16)
            }
            _ => None,
        };
        Observation { novelty: ONE, slot }
    }

    /// Moves the drive record of the entry in `slot` (if it still holds
    /// `key`) toward `target` by `rate · weight`.
    pub fn credit(&mut self, slot: u16, key: ContingencyKey, weight: Fx, target: Fx, rate: Fx) {
        let Some(e) = self.slots.get_mut(usize::from(slot)) else {
            return;
        };
        if e.key != key || e.strength == 0 {
            return;
        }
        let current = e.credit();
        let next = (current + (target.clamp(-ONE, ONE) - current) * rate * weight).clamp(-ONE, ONE);
        e.credit = (next.to_bits() >> 2).clamp(i32::from(i16::MIN), i32::from(i16::MAX)) as i16;
    }

    /// The action delta code whose contingency in `context` carries the
    /// largest strength-weighted credit, with that signed score: positive
    /// credit draws the action, negative credit pushes it away. `None` when
    /// no entry of the context carries credit.
    pub fn best_action(&self, context: u16, now: u32, decay: &DecayTable) -> Option<(u16, Fx)> {
        let mut best: Option<(u16, Fx)> = None;
        for i in Self::set(context) {
            let e = &self.slots[i];
            if e.key.context != context || e.credit == 0 {
                continue;
            }
            let s = self.strength_at(i, now, decay);
            let score = Fx::from_bits(i32::from(s)) * e.credit();
            if score != ZERO && best.is_none_or(|(_, b)| score.abs() > b.abs()) {
                best = Some((e.key.action, score));
            }
        }
        best
    }

    /// Figures of the table's health at age `now` (walks the whole table:
    /// for reports and the board's statistics, never inside a tick).
    pub fn health(&self, now: u32, decay: &DecayTable, live_floor: u16) -> ContingencyHealth {
        let mut h = ContingencyHealth::default();
        for set in self.slots.chunks(WAYS) {
            let mut live = [false; WAYS];
            for (k, e) in set.iter().enumerate() {
                let s = decay.decayed(e.strength, now.wrapping_sub(e.touched), e.fast_fade);
                live[k] = s >= live_floor && s > 0;
                if !live[k] {
                    continue;
                }
                h.live += 1;
                h.credited += u16::from(e.credit > 0);
                h.discredited += u16::from(e.credit < 0);
                let seen_before = set[..k]
                    .iter()
                    .zip(&live)
                    .any(|(o, l)| *l && o.key.context == e.key.context);
                h.contexts += u16::from(!seen_before);
            }
        }
        h
    }

    /// Entries with non-zero stored strength (walks the whole table: for
    /// reports, not for ticks).
    pub fn occupied(&self) -> usize {
        self.slots.iter().filter(|e| e.strength > 0).count()
    }

    /// Capacity `C`.
    pub const fn capacity(&self) -> usize {
        C
    }

    /// The raw slots, for snapshots and inspection.
    pub fn slots(&self) -> &[Contingency; C] {
        &self.slots
    }

    /// Overwrites one slot while restoring a life; out-of-range is ignored.
    pub fn restore_slot(&mut self, i: usize, entry: Contingency) {
        if let Some(slot) = self.slots.get_mut(i) {
            *slot = entry;
        }
    }

    /// Stores an entry from a memory of another capacity into its set here,
    /// over the weakest way if the set is full. Returns the slot used.
    pub fn reinsert(&mut self, entry: Contingency, now: u32, decay: &DecayTable) -> Option<u16> {
        if entry.strength == 0 {
            return None;
        }
        let mut victim: Option<(usize, u16)> = None;
        for i in Self::set(entry.key.context) {
            let s = self.strength_at(i, now, decay);
            if victim.is_none_or(|(_, vs)| s < vs) {
                victim = Some((i, s));
            }
        }
        let (i, _) = victim?;
        self.slots[i] = entry;
        Some(i as u16)
    }

    /// Mutable slots, for remapping channels after a restore.
    pub fn slots_mut(&mut self) -> &mut [Contingency; C] {
        &mut self.slots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(action: u16, sensor: u32) -> ContingencyKey {
        ContingencyKey {
            action,
            context: 7,
            sensor,
        }
    }

    fn table() -> DecayTable {
        DecayTable::new(Fx::from_num(0.005), 4)
    }

    #[test]
    fn strength_follows_learn_times_one_minus_s() {
        let mut m = ContingencyMemory::<64>::new();
        let d = table();
        let k = key(1, 2);
        assert_eq!(
            m.observe(k, 0, 0, Fx::from_num(0.1), &d, false).novelty,
            ONE
        );
        let second = m.observe(k, 0, 0, Fx::from_num(0.1), &d, false);
        // Before the second observation s = 0.1, so novelty = 0.9.
        assert!((second.novelty.to_num::<f64>() - 0.9).abs() < 1e-3);
        let s = m.strength_at(usize::from(second.slot.unwrap_or(0)), 0, &d);
        assert!((f64::from(s) / 65536.0 - 0.19).abs() < 1e-3);
    }

    #[test]
    fn lazy_decay_matches_per_tick_decay() {
        let d = table();
        let s = d.decayed(60000, 100, false);
        let expected = 60000.0 * 0.995f64.powi(100);
        assert!((f64::from(s) - expected).abs() < 60.0, "{s} vs {expected}");
        assert!(d.decayed(60000, 100, true) < d.decayed(60000, 400, false) + 60);
        assert_eq!(d.decayed(60000, 1 << 13, false), 0);
    }

    #[test]
    fn a_full_set_evicts_the_weakest_and_never_grows() {
        let mut m = ContingencyMemory::<32>::new();
        let d = table();
        let strong = key(0, 0);
        for _ in 0..5 {
            m.observe(strong, 0, 0, Fx::from_num(0.1), &d, false);
        }
        for sensor in 1..100 {
            m.observe(key(0, sensor), 0, 0, Fx::from_num(0.1), &d, false);
        }
        assert!(m.occupied() <= 32);
        let hit = m.observe(strong, 0, 0, Fx::from_num(0.1), &d, false);
        assert!(hit.novelty < ONE, "the strong entry survived");
    }

    #[test]
    fn frozen_memory_reads_but_never_writes() {
        let mut m = ContingencyMemory::<32>::new();
        let d = table();
        let obs = m.observe(key(1, 1), 0, 0, Fx::from_num(0.1), &d, true);
        assert_eq!(obs.slot, None);
        assert_eq!(m.occupied(), 0);
    }

    #[test]
    fn best_action_prefers_credited_strength() {
        let mut m = ContingencyMemory::<32>::new();
        let d = table();
        let good = key(5, 1);
        let bad = key(6, 2);
        let gs = m
            .observe(good, 0, 0, Fx::from_num(0.1), &d, false)
            .slot
            .unwrap_or(0);
        let bs = m
            .observe(bad, 0, 0, Fx::from_num(0.1), &d, false)
            .slot
            .unwrap_or(0);
        m.credit(gs, good, ONE, ONE, Fx::from_num(0.5));
        m.credit(bs, bad, ONE, -ONE, Fx::from_num(0.5));
        assert_eq!(m.best_action(7, 0, &d).map(|b| b.0), Some(5));
        assert_eq!(m.best_action(8, 0, &d), None);
    }
}
