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
//! - `FuelGauge`: `o` = the stored charge as a fuel gauge chip estimates it:
//!   at its first reading the level is read off the cell's open-circuit
//!   voltage (the terminal voltage plus `I·R`, through the cell's OCV
//!   table), then each tick counts coulombs (`q −= I·Δt / capacity`), and
//!   while the current is below `rest_ma` the count is pulled toward the
//!   voltage reading (`q += (q_ocv − q)·k_rest`), which resyncs it at rest
//!   and when a charge tapers off. The estimate is life state: a snapshot
//!   carries it across a brownout, and charge taken while the power was off
//!   is counted wrong until the next rest resyncs it, as on a real board.
//!   Its other errors are a real gauge's: the assumed `R` and the table.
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
    /// The stored charge as a fuel gauge estimates it, 0..1.
    FuelGauge(FuelGauge),
}

/// A modelled fuel gauge over a voltage and a current channel (see the
/// module doc). Counts are the channels' raw counts: millivolts and
/// milliamperes, current positive while discharging.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FuelGauge {
    /// The cell voltage channel, mV.
    pub voltage: u8,
    /// The cell current channel, mA, positive discharging.
    pub current: u8,
    /// Rated capacity in mA·ticks (mAh × 3600 × tick rate).
    pub capacity_ma_ticks: i32,
    /// Internal resistance the gauge assumes, mΩ.
    pub internal_milliohm: u16,
    /// Open-circuit voltage at 0 %, 10 %, … 100 % charge, mV, never falling.
    pub ocv_mv: [i16; OCV_POINTS],
    /// Below this current the cell counts as resting, mA.
    pub rest_ma: i16,
    /// Share of the gap to the voltage reading closed per resting tick.
    pub rest_gain: Fx,
}

/// Points of a [`FuelGauge`]'s OCV table, 10 % apart.
pub const OCV_POINTS: usize = 11;

/// A gauge's state slot before its first reading: it reads the voltage then.
const GAUGE_UNREAD: i32 = i32::MIN;

/// The gauge's charge estimate is kept as Q2.30 in its state slot's bits:
/// a tick's coulombs are far below one Q16.16 step.
const GAUGE_ONE: i64 = 1 << 30;

impl FuelGauge {
    /// Charge fraction 0..1 (Q2.30) that the OCV table gives for `ocv_mv`.
    fn level_at(&self, ocv_mv: i32) -> i64 {
        let t = &self.ocv_mv;
        if ocv_mv <= i32::from(t[0]) {
            return 0;
        }
        for k in 1..OCV_POINTS {
            let (lo, hi) = (i32::from(t[k - 1]), i32::from(t[k]));
            if ocv_mv <= hi {
                let within = if hi > lo {
                    (i64::from(ocv_mv - lo) * GAUGE_ONE) / i64::from(hi - lo)
                } else {
                    GAUGE_ONE
                };
                return ((k as i64 - 1) * GAUGE_ONE + within) / (OCV_POINTS as i64 - 1);
            }
        }
        GAUGE_ONE
    }

    /// One tick: updates the estimate in `state` and returns it as 0..1.
    fn step(&self, counts: &[i16], state: &mut Fx) -> Fx {
        let v = i32::from(counts[usize::from(self.voltage)]);
        let i = i32::from(counts[usize::from(self.current)]);
        let ocv = v + i * i32::from(self.internal_milliohm) / 1000;
        let reading = self.level_at(ocv);
        let mut q = if state.to_bits() == GAUGE_UNREAD {
            reading
        } else {
            i64::from(state.to_bits())
        };
        q -= i64::from(i) * GAUGE_ONE / i64::from(self.capacity_ma_ticks.max(1));
        if i.abs() < i32::from(self.rest_ma) {
            q += ((reading - q) * i64::from(self.rest_gain.clamp(ZERO, ONE).to_bits())) >> 16;
        }
        let q = q.clamp(0, GAUGE_ONE);
        *state = Fx::from_bits(q as i32);
        Fx::from_bits((q >> 14) as i32)
    }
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
    /// A fuel gauge has no capacity, a falling OCV table or a negative
    /// rest current.
    BadGauge {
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
            Transform::FuelGauge(g) => (g.voltage, Some(g.current)),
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
        if let Transform::FuelGauge(g) = &self.transform {
            let falls = g.ocv_mv.windows(2).any(|w| w[1] < w[0]);
            if g.capacity_ma_ticks <= 0 || falls || g.rest_ma < 0 {
                return Err(CouplingError::BadGauge { row });
            }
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
            Transform::FuelGauge(_) => Fx::from_bits(GAUGE_UNREAD),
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
            Transform::FuelGauge(g) => g.step(counts, state),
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

    /// A 100 mAh cell counted at 20 Hz, 100 mΩ, a linear 3.0–4.0 V table.
    fn gauge() -> Coupling {
        let mut ocv_mv = [0i16; OCV_POINTS];
        for (k, v) in ocv_mv.iter_mut().enumerate() {
            *v = 3000 + 100 * k as i16;
        }
        Coupling::level(
            Variable::Energy,
            Transform::FuelGauge(FuelGauge {
                voltage: 0,
                current: 1,
                capacity_ma_ticks: 100 * 3600 * 20,
                internal_milliohm: 100,
                ocv_mv,
                rest_ma: 50,
                rest_gain: Fx::from_num(0.01),
            }),
        )
    }

    fn gauge_tick(c: &Coupling, state: &mut Fx, mv: i16, ma: i16) -> f64 {
        eval(c, &[ZERO; 2], &[ZERO; 2], &[mv, ma], state).to_num::<f64>()
    }

    #[test]
    fn a_fuel_gauge_first_reads_the_open_circuit_voltage() {
        // OCV = V + I·R: 3550 mV at 500 mA through 100 mΩ reads as 3600 mV.
        let c = gauge();
        let mut s = c.initial_state();
        let level = gauge_tick(&c, &mut s, 3550, 500);
        assert!((level - 0.6).abs() < 0.001, "{level}");
    }

    #[test]
    fn a_fuel_gauge_counts_coulombs_under_load_whatever_the_voltage_says() {
        // 100 mA for half an hour drains half of a 100 mAh cell; under load
        // the voltage reading is not trusted, so a sagging voltage leaves
        // the count alone.
        let c = gauge();
        let mut s = c.initial_state();
        gauge_tick(&c, &mut s, 3800, 0); // 80 % at rest
        let mut level = 0.0;
        for _ in 0..(1800 * 20 - 1) {
            level = gauge_tick(&c, &mut s, 3100, 100);
        }
        assert!((level - 0.3).abs() < 0.002, "{level}");
    }

    #[test]
    fn a_fuel_gauge_resyncs_to_the_voltage_at_rest() {
        // A count that drifted to 30 % meets a resting cell at 70 %: the gap
        // closes by the rest gain each tick (1 − 0.99^500 ≈ 99 %).
        let c = gauge();
        let mut s = c.initial_state();
        gauge_tick(&c, &mut s, 3300, 0);
        let mut level = 0.0;
        for _ in 0..500 {
            level = gauge_tick(&c, &mut s, 3700, 0);
        }
        assert!((level - 0.7).abs() < 0.01, "{level}");
    }

    #[test]
    fn charging_raises_the_gauge_as_long_as_charge_flows_not_in_one_step() {
        // −200 mA into a 100 mAh cell adds 0.2 % per 3.6 s.
        let c = gauge();
        let mut s = c.initial_state();
        let start = gauge_tick(&c, &mut s, 3300, 0);
        let after_1_s = (0..20)
            .map(|_| gauge_tick(&c, &mut s, 3500, -200))
            .last()
            .unwrap_or(0.0);
        let after_10_min = (0..12_000)
            .map(|_| gauge_tick(&c, &mut s, 3500, -200))
            .last()
            .unwrap_or(0.0);
        assert!(after_1_s - start < 0.001, "{start} → {after_1_s}");
        let expected = start + 200.0 * 600.0 / 360_000.0;
        assert!(
            (after_10_min - expected).abs() < 0.003,
            "{after_10_min} vs {expected}"
        );
    }

    #[test]
    fn a_fuel_gauge_with_a_falling_table_or_no_capacity_is_refused() {
        let mut c = gauge();
        if let Transform::FuelGauge(g) = &mut c.transform {
            g.ocv_mv[5] = 2000;
        }
        assert_eq!(c.validate(0, 2), Err(CouplingError::BadGauge { row: 0 }));
        let mut c = gauge();
        if let Transform::FuelGauge(g) = &mut c.transform {
            g.capacity_ma_ticks = 0;
        }
        assert_eq!(c.validate(3, 2), Err(CouplingError::BadGauge { row: 3 }));
        assert_eq!(gauge().validate(0, 2), Ok(()));
    }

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
