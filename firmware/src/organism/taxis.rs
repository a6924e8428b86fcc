//! Taxis that is learned, not wired: a small linear actor that steers by
//! the imbalance of mirrored senses.
//!
//! - Features: for each pair of sensor channels of one kind whose mounts
//!   mirror each other (`+θ` and `−θ`, θ ≠ 0: the body schema's data, never
//!   a name), the difference of their slow readings, left minus right.
//!   Pairs are ordered by descriptor, so a permuted body finds the same
//!   pairs in the same order.
//! - Actor: per context (the variable in charge, or none) and actuator, a
//!   weight per feature; the bias on actuator `a` is `Σ_k W[c][a][k]·f_k`,
//!   clamped to `±taxis_max`.
//! - Learning (REINFORCE with the critic's TD error): an eligibility trace
//!   `e[a][k] ← λ·e[a][k] + ε_a·f_k` of the noise `ε_a` actually applied,
//!   and `W[c] += rate·δ·e`. Noise that happened to turn toward a stronger
//!   lure and led somewhere better is kept; none of it is written in.
//! - Keeping what paid (off unless configured): while the need in charge
//!   is relieved, the actor stops learning and a second set of weights
//!   `K[c]` takes on what it knew when the feeding began,
//!   `K[c] += keep·relief·(W[c] − K[c])`; `W[c]` returns toward `K[c]` with
//!   a time constant of its own. What the noise taught between feedings
//!   and never paid drifts back to what did, so a life's skill need not go
//!   up and down with its recent luck.
//!
//! What it must not know: which channel is a lure, which actuator is a
//! wheel.
//!
//! Invariants: fixed size (`2 × CONTEXTS × A × MAX_PAIRS` weights); weights
//! stay within `±WEIGHT_LIMIT`; a tick touches one context's weights.

use super::coupling::VARIABLES;
use crate::fixed_point::{Fx, ONE, ZERO};
use crate::schema::SensorChannel;

/// Mirrored pairs used at most.
pub const MAX_PAIRS: usize = 4;
/// Actor contexts: no variable in charge, or one per variable.
pub const CONTEXTS: usize = VARIABLES + 1;
/// Bound on each weight.
pub const WEIGHT_LIMIT: Fx = Fx::lit("4");

/// The mirrored channel pairs of a body, found once at configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MirrorPairs {
    /// (left, right) channel indices; the first `len` are in use.
    pairs: [(u8, u8); MAX_PAIRS],
    len: u8,
}

impl MirrorPairs {
    /// No pairs.
    pub const NONE: Self = Self {
        pairs: [(0, 0); MAX_PAIRS],
        len: 0,
    };

    /// The pairs of `sensors` (with their descriptor hashes), ordered by
    /// the left channel's descriptor; at most [`MAX_PAIRS`].
    pub fn of(sensors: &[SensorChannel], descriptor: &[u32]) -> Self {
        let mut found = Self::NONE;
        for (l, left) in sensors.iter().enumerate() {
            if left.mount_deg <= 0 {
                continue;
            }
            let right = sensors.iter().enumerate().find(|(_, r)| {
                r.kind == left.kind && i32::from(r.mount_deg) == -i32::from(left.mount_deg)
            });
            let Some((r, _)) = right else { continue };
            // Insert in descriptor order, keeping the lowest MAX_PAIRS.
            let key = descriptor.get(l).copied().unwrap_or(0);
            let n = usize::from(found.len);
            let at = found.pairs[..n]
                .iter()
                .position(|(pl, _)| key < descriptor.get(usize::from(*pl)).copied().unwrap_or(0))
                .unwrap_or(n);
            if at >= MAX_PAIRS {
                continue;
            }
            let end = n.min(MAX_PAIRS - 1);
            found.pairs.copy_within(at..end, at + 1);
            found.pairs[at] = (l as u8, r as u8);
            found.len = (n + 1).min(MAX_PAIRS) as u8;
        }
        found
    }

    /// Pairs in use.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// The (left, right) channel indices of each pair in use.
    pub fn pairs(&self) -> &[(u8, u8)] {
        &self.pairs[..self.len()]
    }

    /// Whether the body has no mirrored pair.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The features: left minus right of each pair's reading in `slow`.
    pub fn features(&self, slow: &[Fx]) -> [Fx; MAX_PAIRS] {
        let mut f = [ZERO; MAX_PAIRS];
        for (x, (l, r)) in f.iter_mut().zip(&self.pairs[..self.len()]) {
            let at = |i: u8| slow.get(usize::from(i)).copied().unwrap_or(ZERO);
            *x = at(*l) - at(*r);
        }
        f
    }
}

/// The actor's weights and eligibility: life state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Taxis<const A: usize> {
    /// `W[context][actuator][feature]`.
    pub weights: [[[Fx; MAX_PAIRS]; A]; CONTEXTS],
    /// `K[context][actuator][feature]`: the weights as they were while
    /// the need in charge was being relieved; what paid.
    pub kept: [[[Fx; MAX_PAIRS]; A]; CONTEXTS],
    /// `e[actuator][feature]`.
    pub eligibility: [[Fx; MAX_PAIRS]; A],
}

impl<const A: usize> Default for Taxis<A> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const A: usize> Taxis<A> {
    /// Nothing learned.
    pub const fn new() -> Self {
        Self {
            weights: [[[ZERO; MAX_PAIRS]; A]; CONTEXTS],
            kept: [[[ZERO; MAX_PAIRS]; A]; CONTEXTS],
            eligibility: [[ZERO; MAX_PAIRS]; A],
        }
    }

    /// The bias on `actuator` in `context` for features `f`, within ±`max`.
    pub fn bias(&self, context: usize, f: &[Fx; MAX_PAIRS], actuator: usize, max: Fx) -> Fx {
        let Some(w) = self.weights.get(context).and_then(|c| c.get(actuator)) else {
            return ZERO;
        };
        let sum = w
            .iter()
            .zip(f)
            .fold(ZERO, |s, (w, x)| s.saturating_add(w.saturating_mul(*x)));
        // A negative largest bias (hostile configuration) is none at all.
        let max = max.max(ZERO);
        sum.clamp(-max, max)
    }

    /// Moves `context`'s weights by `rate · δ · e`.
    pub fn learn(&mut self, context: usize, td_error: Fx, rate: Fx) {
        let Some(ws) = self.weights.get_mut(context) else {
            return;
        };
        let step = rate.saturating_mul(td_error.clamp(-ONE, ONE));
        for (w, e) in ws.iter_mut().zip(&self.eligibility) {
            for (w, e) in w.iter_mut().zip(e) {
                *w = w
                    .saturating_add(step.saturating_mul(*e))
                    .clamp(-WEIGHT_LIMIT, WEIGHT_LIMIT);
            }
        }
    }

    /// Keeps what paid in `context`: `K += keep·relief·(W − K)` for a
    /// relief of the need in charge (0..1), then, if `back` is not zero,
    /// `W += back·(K − W)`.
    pub fn keep(&mut self, context: usize, relief: Fx, keep: Fx, back: Fx) {
        let (Some(ws), Some(ks)) = (self.weights.get_mut(context), self.kept.get_mut(context))
        else {
            return;
        };
        let follow = keep.saturating_mul(relief.clamp(ZERO, ONE));
        for (w, k) in ws.iter_mut().flatten().zip(ks.iter_mut().flatten()) {
            *k = k.saturating_add(follow.saturating_mul(w.saturating_sub(*k)));
            *w = w.saturating_add(back.saturating_mul(k.saturating_sub(*w)));
        }
    }

    /// Folds this tick's applied noise into the eligibility:
    /// `e ← λ·e + ε·f`.
    pub fn trace(&mut self, noise: &[Fx; A], f: &[Fx; MAX_PAIRS], lambda: Fx) {
        for (e, n) in self.eligibility.iter_mut().zip(noise) {
            for (e, x) in e.iter_mut().zip(f) {
                *e = (lambda.saturating_mul(*e)).saturating_add(n.saturating_mul(*x));
                *e = (*e).clamp(-ONE, ONE);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::{ChannelKind, ChannelName};

    fn channel(kind: u16, mount_deg: i16) -> SensorChannel {
        SensorChannel {
            name: ChannelName::new(),
            kind: ChannelKind(kind),
            min: 0,
            max: 1000,
            rate_hz: 10,
            mount_deg,
            place_bins: 4,
        }
    }

    #[test]
    fn a_negative_largest_bias_is_none_rather_than_a_panic() {
        // Found by fuzzing the configuration: clamp(-max, max) panicked.
        let mut t = Taxis::<2>::new();
        t.weights[0][0] = [ONE; MAX_PAIRS];
        let f = [ONE; MAX_PAIRS];
        assert_eq!(t.bias(0, &f, 0, -ONE), ZERO);
        assert_eq!(t.bias(0, &f, 0, Fx::lit("0.5")), Fx::lit("0.5"));
    }

    #[test]
    fn mirrored_channels_of_one_kind_pair_and_others_do_not() {
        // Two light sensors at ±45°, a lone range sensor at 30°, a centred
        // sensor, and an infrared pair at ±30°.
        let s = [
            channel(1, 45),
            channel(2, 30),
            channel(1, -45),
            channel(3, 0),
            channel(4, -30),
            channel(4, 30),
        ];
        let d: [u32; 6] = core::array::from_fn(|i| s[i].descriptor_hash());
        let pairs = MirrorPairs::of(&s, &d);
        assert_eq!(pairs.len(), 2);
        let mut found: [(u8, u8); 2] = [pairs.pairs[0], pairs.pairs[1]];
        found.sort();
        assert_eq!(found, [(0, 2), (5, 4)]);
    }

    #[test]
    fn permuted_channels_find_the_same_pairs_in_the_same_order() {
        let s = [
            channel(1, 45),
            channel(1, -45),
            channel(4, 30),
            channel(4, -30),
        ];
        let permuted = [s[2].clone(), s[0].clone(), s[3].clone(), s[1].clone()];
        let hash = |c: &[SensorChannel; 4]| -> [u32; 4] {
            core::array::from_fn(|i| c[i].descriptor_hash())
        };
        let a = MirrorPairs::of(&s, &hash(&s));
        let b = MirrorPairs::of(&permuted, &hash(&permuted));
        let slow = [
            Fx::lit("0.9"),
            Fx::lit("0.1"),
            Fx::lit("0.6"),
            Fx::lit("0.2"),
        ];
        let slow_permuted = [slow[2], slow[0], slow[3], slow[1]];
        assert_eq!(a.features(&slow), b.features(&slow_permuted));
    }

    #[test]
    fn rewarded_noise_toward_the_stronger_side_is_learned_and_punished_noise_unlearned() {
        // The lure is stronger on the left (f > 0); noise that drove the
        // right wheel faster (a left turn) was followed by a positive TD
        // error, so the right wheel's weight on that feature grows.
        let mut t = Taxis::<2>::new();
        let f = [Fx::lit("0.5"), ZERO, ZERO, ZERO];
        for _ in 0..50 {
            t.trace(&[Fx::lit("-0.2"), Fx::lit("0.2")], &f, Fx::lit("0.8"));
            t.learn(3, ONE, Fx::lit("0.05"));
        }
        let max = Fx::lit("0.3");
        assert!(t.bias(3, &f, 1, max) > ZERO && t.bias(3, &f, 0, max) < ZERO);
        assert_eq!(
            t.bias(0, &f, 1, max),
            ZERO,
            "another context learned nothing"
        );
        let before = t.bias(3, &f, 1, max);
        for _ in 0..50 {
            t.trace(&[Fx::lit("-0.2"), Fx::lit("0.2")], &f, Fx::lit("0.8"));
            t.learn(3, -ONE, Fx::lit("0.05"));
        }
        assert!(t.bias(3, &f, 1, max) < before);
    }

    #[test]
    fn what_paid_is_kept_and_what_did_not_returns_to_it() {
        let mut t = Taxis::<2>::new();
        let paid = [Fx::lit("0.5"), ZERO, ZERO, ZERO];
        t.weights[1][0] = paid;
        // Fed for a while: the kept weights take the weights on.
        for _ in 0..2000 {
            t.keep(1, ONE, Fx::lit("0.01"), ZERO);
        }
        assert!((t.kept[1][0][0] - Fx::lit("0.5")).abs() < Fx::lit("0.01"));
        // Then the noise teaches something that never pays: it returns.
        t.weights[1][0] = [-Fx::lit("0.5"), Fx::lit("0.3"), ZERO, ZERO];
        for _ in 0..2000 {
            t.keep(1, ZERO, Fx::lit("0.01"), Fx::lit("0.01"));
        }
        let w = t.weights[1][0];
        assert!((w[0] - Fx::lit("0.5")).abs() < Fx::lit("0.02"), "{w:?}");
        assert!(w[1].abs() < Fx::lit("0.02"), "{w:?}");
        assert_eq!(
            t.kept[0], [[ZERO; MAX_PAIRS]; 2],
            "another context kept nothing"
        );
        // Off (keep and back zero), nothing moves.
        let before = t.clone();
        t.keep(1, ONE, ZERO, ZERO);
        assert_eq!(t, before);
    }

    #[test]
    fn weights_and_biases_stay_bounded() {
        let mut t = Taxis::<1>::new();
        let f = [ONE; MAX_PAIRS];
        for _ in 0..10_000 {
            t.trace(&[ONE], &f, ONE);
            t.learn(0, ONE, ONE);
        }
        assert!(t.weights[0][0].iter().all(|w| *w <= WEIGHT_LIMIT));
        assert_eq!(t.bias(0, &f, 0, Fx::lit("0.3")), Fx::lit("0.3"));
    }
}
