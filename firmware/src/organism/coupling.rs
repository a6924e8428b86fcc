//! The coupling table: which sensor channels feed which physiology variable,
//! through which plain numeric transform. It is data; the core holds no
//! opinion on what a channel is.
//!
//! Each coupling produces an output `o`, turned into a contribution
//! `c = offset + gain · o`, scaled by `modulation` (0..1) and silenced by
//! `inhibited`. Contributions to a variable add up, either as the *level* the
//! variable relaxes toward or as a per-tick *impulse* (see
//! [`super::physiology`]).
//!
//! Transforms, on normalised channel values `x ∈ [0, 1]`:
//! - `Linear`: `o = x`;
//! - `Onset`: `o = 1` on the tick `x` rises through `threshold`, else 0;
//! - `Pain` (RC charge and discharge): `P += (target − P)·k`, target 1 while
//!   `x > threshold`, `k = 1 − e^(−1/τ)` precomputed when configured; `o = P`;
//! - `ArcTangentEnergy`: `o = (2/π)·atan2(I/I_max, Q/Q_max)` clamped to
//!   [0, 1], with the current `I` in signed counts (positive while
//!   discharging) and the charge `Q` from a channel or a coulomb counter.
//!   Charging drives `o` to 0 with no "plugged" flag.
//!
//! Invariant: evaluation reads only the channels a coupling names and its own
//! state slot; it never panics on any counts (indices are checked when the
//! table is configured).

use crate::fixed_point::{Fx, ONE, ZERO, atan2, filter_gain, ratio, unit};
use serde::{Deserialize, Serialize};

/// Most couplings a table holds.
pub const MAX_COUPLINGS: usize = 16;

/// The seven slow physiology variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum Variable {
    /// Stored energy as felt (1 = sated).
    Energy = 0,
    /// Accumulated effort (1 = exhausted).
    Fatigue = 1,
    /// Felt safety (1 = safe).
    Safety = 2,
    /// Overall activation by change.
    Arousal = 3,
    /// Pull toward the novel.
    Curiosity = 4,
    /// Weariness of a monotonous world.
    Boredom = 5,
    /// Company felt.
    Social = 6,
}

/// Number of [`Variable`]s.
pub const VARIABLES: usize = 7;

impl Variable {
    /// All variables, in index order.
    pub const ALL: [Variable; VARIABLES] = [
        Variable::Energy,
        Variable::Fatigue,
        Variable::Safety,
        Variable::Arousal,
        Variable::Curiosity,
        Variable::Boredom,
        Variable::Social,
    ];

    /// Index into per-variable arrays.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// Where the arc-tangent energy map takes its charge estimate from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ChargeSource {
    /// A channel read as charge: `empty` counts mean 0, `full` counts mean 1
    /// (e.g. a battery voltage estimate).
    Channel {
        /// Channel index.
        channel: u8,
        /// Counts at empty.
        empty: i16,
        /// Counts at full.
        full: i16,
    },
    /// A coulomb-counting soft sensor over the current channel: each tick
    /// `Q −= I / capacity`, with `capacity` in current-counts × ticks.
    CoulombCount {
        /// Current-counts × ticks that empty a full charge.
        capacity: i32,
    },
}

/// A plain numeric map from channels to one output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Transform {
    /// The normalised channel value.
    Linear {
        /// Channel index.
        channel: u8,
    },
    /// 1 on the tick the normalised value rises through `threshold`.
    Onset {
        /// Channel index.
        channel: u8,
        /// Normalised threshold.
        threshold: Fx,
    },
    /// RC charge toward 1 while the value exceeds `threshold`, discharge
    /// toward 0 otherwise, with time constant `tau_ticks`.
    Pain {
        /// Channel index.
        channel: u8,
        /// Normalised threshold.
        threshold: Fx,
        /// Time constant in organism ticks.
        tau_ticks: Fx,
    },
    /// `(2/π)·atan2(I/I_max, Q/Q_max)` clamped to [0, 1].
    ArcTangentEnergy {
        /// Channel carrying signed current counts, positive = discharging.
        current: u8,
        /// Current counts meaning `I_max`.
        current_full_scale: i16,
        /// The charge estimate.
        charge: ChargeSource,
    },
}

/// How a coupling's contribution enters its variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// The variable relaxes toward the sum of level contributions.
    Level,
    /// The contribution is added every tick.
    Impulse,
}

/// One row of the coupling table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Coupling {
    /// The variable fed.
    pub target: Variable,
    /// How the contribution enters it.
    pub mode: Mode,
    /// The map from channels to an output.
    pub transform: Transform,
    /// `c = offset + gain·o`.
    pub gain: Fx,
    /// See `gain`.
    pub offset: Fx,
    /// Silences the coupling (0/1 inhibition).
    pub inhibited: bool,
    /// Scales the contribution, 0..1.
    pub modulation: Fx,
}

/// Why a coupling table was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CouplingError {
    /// A coupling names a channel the schema does not have.
    ChannelOutOfRange {
        /// Row of the table.
        row: u8,
    },
    /// Modulation outside 0..1.
    BadModulation {
        /// Row of the table.
        row: u8,
    },
}

impl Coupling {
    /// A level coupling with gain 1, offset 0, full modulation.
    pub const fn level(target: Variable, transform: Transform) -> Self {
        Self {
            target,
            mode: Mode::Level,
            transform,
            gain: ONE,
            offset: ZERO,
            inhibited: false,
            modulation: ONE,
        }
    }

    /// An impulse coupling adding `gain · o` per tick.
    pub const fn impulse(target: Variable, transform: Transform, gain: Fx) -> Self {
        Self {
            target,
            mode: Mode::Impulse,
            transform,
            gain,
            offset: ZERO,
            inhibited: false,
            modulation: ONE,
        }
    }

    /// The same coupling with `c = offset + gain·o`.
    pub const fn scaled(mut self, gain: Fx, offset: Fx) -> Self {
        self.gain = gain;
        self.offset = offset;
        self
    }

    /// Channels this coupling reads.
    pub fn channels(&self) -> impl Iterator<Item = u8> {
        let (a, b) = match self.transform {
            Transform::Linear { channel }
            | Transform::Onset { channel, .. }
            | Transform::Pain { channel, .. } => (channel, None),
            Transform::ArcTangentEnergy {
                current, charge, ..
            } => match charge {
                ChargeSource::Channel { channel, .. } => (current, Some(channel)),
                ChargeSource::CoulombCount { .. } => (current, None),
            },
        };
        core::iter::once(a).chain(b)
    }

    /// Checks indices against a body with `sensors` channels.
    pub fn validate(&self, row: usize, sensors: usize) -> Result<(), CouplingError> {
        let row = row as u8;
        if self.channels().any(|c| usize::from(c) >= sensors) {
            return Err(CouplingError::ChannelOutOfRange { row });
        }
        if self.modulation < ZERO || self.modulation > ONE {
            return Err(CouplingError::BadModulation { row });
        }
        Ok(())
    }

    /// The per-tick gain a stateful transform needs, computed once.
    pub fn precomputed_gain(&self) -> Fx {
        match self.transform {
            Transform::Pain { tau_ticks, .. } => filter_gain(tau_ticks),
            _ => ZERO,
        }
    }

    /// Initial value of the coupling's state slot.
    pub fn initial_state(&self) -> Fx {
        match self.transform {
            Transform::ArcTangentEnergy {
                charge: ChargeSource::CoulombCount { .. },
                ..
            } => Fx::from_num(0.5),
            _ => ZERO,
        }
    }

    /// Evaluates the transform and returns the contribution
    /// `modulation · (offset + gain·o)`, or 0 when inhibited.
    ///
    /// `now`/`before` are normalised channel values this tick and last tick,
    /// `counts` the raw counts; `state` and `k` are this row's state slot and
    /// precomputed gain.
    pub fn contribution(
        &self,
        now: &[Fx],
        before: &[Fx],
        counts: &[i16],
        state: &mut Fx,
        k: Fx,
    ) -> Fx {
        let at = |c: u8| usize::from(c);
        let output = match self.transform {
            Transform::Linear { channel } => now[at(channel)],
            Transform::Onset { channel, threshold } => {
                let rose = now[at(channel)] >= threshold && before[at(channel)] < threshold;
                if rose { ONE } else { ZERO }
            }
            Transform::Pain {
                channel, threshold, ..
            } => {
                let target = if now[at(channel)] > threshold {
                    ONE
                } else {
                    ZERO
                };
                *state = unit(*state + (target - *state) * k);
                *state
            }
            Transform::ArcTangentEnergy {
                current,
                current_full_scale,
                charge,
            } => {
                let i_raw = i32::from(counts[at(current)]);
                let i = ratio(i_raw, i32::from(current_full_scale).max(1)).clamp(-ONE, ONE);
                let q = match charge {
                    ChargeSource::Channel {
                        channel,
                        empty,
                        full,
                    } => {
                        let span = i32::from(full) - i32::from(empty);
                        unit(ratio(
                            i32::from(counts[at(channel)]) - i32::from(empty),
                            span,
                        ))
                    }
                    ChargeSource::CoulombCount { capacity } => {
                        *state = unit(*state - ratio(i_raw, capacity.max(1)));
                        *state
                    }
                };
                unit(atan2(i, q) * Fx::FRAC_2_PI)
            }
        };
        if self.inhibited {
            return ZERO;
        }
        (self.offset + self.gain * output) * self.modulation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(c: &Coupling, now: &[Fx], before: &[Fx], counts: &[i16], state: &mut Fx) -> Fx {
        c.contribution(now, before, counts, state, c.precomputed_gain())
    }

    #[test]
    fn arc_tangent_energy_is_zero_while_charging_and_high_when_draining_empty() {
        let c = Coupling::level(
            Variable::Energy,
            Transform::ArcTangentEnergy {
                current: 0,
                current_full_scale: 1000,
                charge: ChargeSource::Channel {
                    channel: 1,
                    empty: 3300,
                    full: 4200,
                },
            },
        );
        let mut s = ZERO;
        let charging = eval(&c, &[ZERO; 2], &[ZERO; 2], &[-500, 3600], &mut s);
        assert_eq!(charging, ZERO);
        let draining_empty = eval(&c, &[ZERO; 2], &[ZERO; 2], &[400, 3300], &mut s);
        assert!(draining_empty > Fx::from_num(0.99), "{draining_empty}");
        let draining_full = eval(&c, &[ZERO; 2], &[ZERO; 2], &[100, 4200], &mut s);
        let expected = (2.0 / core::f64::consts::PI) * (0.1f64).atan2(1.0);
        assert!((draining_full.to_num::<f64>() - expected).abs() < 2e-3);
    }

    #[test]
    fn pain_charges_toward_one_above_threshold_and_discharges_below() {
        let c = Coupling::level(
            Variable::Safety,
            Transform::Pain {
                channel: 0,
                threshold: Fx::from_num(0.5),
                tau_ticks: Fx::from_num(10),
            },
        );
        let mut p = ZERO;
        for _ in 0..10 {
            eval(&c, &[Fx::from_num(0.9)], &[ZERO], &[0], &mut p);
        }
        // After one time constant an RC charge reaches 1 − 1/e.
        assert!((p.to_num::<f64>() - 0.632).abs() < 0.02, "{p}");
        for _ in 0..10 {
            eval(&c, &[Fx::from_num(0.1)], &[ZERO], &[0], &mut p);
        }
        assert!((p.to_num::<f64>() - 0.632 * 0.368).abs() < 0.02, "{p}");
    }

    #[test]
    fn onset_fires_once_per_rising_edge() {
        let c = Coupling::impulse(
            Variable::Safety,
            Transform::Onset {
                channel: 0,
                threshold: Fx::from_num(0.5),
            },
            Fx::from_num(-0.25),
        );
        let mut s = ZERO;
        assert_eq!(eval(&c, &[ONE], &[ZERO], &[0], &mut s), Fx::from_num(-0.25));
        assert_eq!(eval(&c, &[ONE], &[ONE], &[0], &mut s), ZERO);
    }

    #[test]
    fn inhibited_coupling_contributes_nothing_but_keeps_its_state_moving() {
        let mut c = Coupling::level(
            Variable::Safety,
            Transform::Pain {
                channel: 0,
                threshold: ZERO,
                tau_ticks: ONE,
            },
        );
        c.inhibited = true;
        let mut p = ZERO;
        assert_eq!(eval(&c, &[ONE], &[ZERO], &[0], &mut p), ZERO);
        assert!(p > ZERO);
    }

    #[test]
    fn validation_rejects_unknown_channels() {
        let c = Coupling::level(Variable::Energy, Transform::Linear { channel: 3 });
        assert_eq!(
            c.validate(2, 3),
            Err(CouplingError::ChannelOutOfRange { row: 2 })
        );
        assert_eq!(c.validate(0, 4), Ok(()));
    }
}
