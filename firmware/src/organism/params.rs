//! The organism's numeric parameters and ablation switches: data, handed in
//! at configuration, identical on every backend.
//!
//! The defaults are the starting point from an earlier study of this loop in
//! a simple 2-D world at a 50 ms tick; they are a start, not the answer.
//! Every time constant counts organism ticks (time alive).

use super::coupling::VARIABLES;
use crate::fixed_point::{Fx, ONE, ZERO};
use serde::{Deserialize, Serialize};

/// A target band `[lo, hi]`; the drive is the distance outside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Band {
    /// Lower edge.
    pub lo: Fx,
    /// Upper edge.
    pub hi: Fx,
}

impl Band {
    /// `[lo, hi]` from decimal literals, usable in constants.
    pub const fn lit(lo: &str, hi: &str) -> Self {
        Self {
            lo: Fx::lit(lo),
            hi: Fx::lit(hi),
        }
    }

    /// Which way `value` must move to be relieved: +1 up, −1 down, 0 when
    /// no way is better. Outside the band, back toward it. Inside a band
    /// that reaches an end of the range (energy's `[lo, 1]`), still away
    /// from the open edge, so a need being fed is relieved until it is
    /// full, not only until it re-enters the band.
    pub fn need(&self, value: Fx) -> i32 {
        if value < self.lo || (self.hi >= ONE && self.lo > ZERO) {
            1
        } else if value > self.hi || (self.lo <= ZERO && self.hi < ONE) {
            -1
        } else {
            0
        }
    }
}

/// Every tunable number of the loop.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct OrganismParams {
    /// Target band per physiology variable, in [`super::coupling::Variable`] order.
    pub bands: [Band; VARIABLES],
    /// Relaxation time constant per variable toward its level couplings.
    pub level_tau_ticks: [Fx; VARIABLES],
    /// Persistence ρ of the AR(1) action baseline.
    pub persistence: Fx,
    /// Lower clamp of the fuzz (noise) scale.
    pub noise_floor: Fx,
    /// Upper clamp of the fuzz scale.
    pub noise_ceiling: Fx,
    /// Safety recovered per tick, as a fraction of the gap to 1.
    pub safety_recovery: Fx,
    /// Fatigue recovered per tick, as a fraction of its value.
    pub fatigue_recovery: Fx,
    /// Boredom added per tick while sensor change stays below half its mean.
    pub boredom_rate: Fx,
    /// Boredom relieved per tick (fraction) otherwise.
    pub boredom_relief: Fx,
    /// Time constant of the running mean of sensor change.
    pub change_mean_tau_ticks: Fx,
    /// Time constant of arousal toward overall change.
    pub arousal_tau_ticks: Fx,
    /// Mean normalised change per channel that counts as full arousal.
    pub arousal_full_change: Fx,
    /// Time constant of curiosity toward contingency novelty.
    pub curiosity_tau_ticks: Fx,
    /// Social decay per tick when nothing feeds it.
    pub social_decay: Fx,
    /// Normalised change below which a channel's delta quantises to 0.
    pub delta_deadband: Fx,
    /// Contingency strength learning rate (LEARN).
    pub learn: Fx,
    /// Contingency strength decay per tick (DECAY).
    pub decay: Fx,
    /// Decay multiplier for contingencies on channels a new body lacks.
    pub unmatched_decay_factor: u8,
    /// Rate at which a contingency's drive record follows traced credit.
    pub credit_rate: Fx,
    /// Drive improvement per tick that counts as full credit.
    pub credit_full_scale: Fx,
    /// Eligibility trace decay λ (0 = one-step credit).
    pub trace_lambda: Fx,
    /// Largest contingency bias per tick.
    pub contingency_bias: Fx,
    /// Time constant of the slow readings that key place cells.
    pub place_tau_ticks: Fx,
    /// TD learning rate α of place values.
    pub td_alpha: Fx,
    /// TD discount γ of place values.
    pub td_gamma: Fx,
    /// Largest spatial bias per tick, at full total drive.
    pub spatial_bias: Fx,
    /// Mean normalised command below which a dwell's action quantises to 0.
    pub action_deadband: Fx,
    /// Time constant of each drive's trend (its improvement per tick).
    pub trend_tau_ticks: Fx,
    /// Trend, in drive per tick × [`super::TREND_SCALE`], that counts as
    /// fully improving (or, negated, fully worsening).
    pub trend_full_scale: Fx,
    /// Share of the noise a fully improving drive takes away: the robot
    /// grows quiet and its baseline holds it on course (run-and-tumble).
    pub stay_quieting: Fx,
    /// Extra noise, as a share, when every drive is worsening (tumble).
    pub tumble_gain: Fx,
    /// Channels updating faster than this are left out of contingency
    /// keys, so fast noisy channels do not make every observation new
    /// (0 keys every channel).
    pub key_max_rate_hz: u8,
    /// Weight of the critic's value change in the TD error that credits
    /// contingencies, per unit of place value.
    pub critic_weight: Fx,
    /// Share of the reward taken from the relief of the variable in charge
    /// (its trend over [`OrganismParams::trend_full_scale`], times
    /// [`OrganismParams::credit_full_scale`]) instead of the change of the
    /// total drive. The total's change carries feeding at about 1/500 of
    /// the per-tick noise of bumps, boredom and novelty; the filtered
    /// relief of the need in charge carries nothing else. 0 (the default)
    /// is the total's change alone.
    pub relief_reward: Fx,
    /// Learning rate of the taxis actor.
    pub taxis_rate: Fx,
    /// Decay λ of the taxis actor's eligibility trace.
    pub taxis_trace: Fx,
    /// Largest taxis bias per actuator, as a share of its range.
    pub taxis_max: Fx,
    /// Time constant of the running mean of the TD error in each context
    /// (the variable in charge). Contingency credit and the taxis actor
    /// learn from the TD error less that mean, the advantage: an hour on
    /// the charger is a long run of steady reward, and credited raw it
    /// pushed whatever action the noise happened to take there. 0: no
    /// baseline, the raw TD error.
    pub advantage_tau_ticks: Fx,
    /// Keeping what paid: how fast the taxis actor's kept weights follow
    /// its weights while the need in charge is relieved (per tick, at full
    /// relief). While fed, the actor's learning pauses in the same share.
    /// 0: nothing kept, no pause, no return.
    pub taxis_keep: Fx,
    /// Time constant, in ticks, of the taxis weights' return toward the
    /// kept ones while [`OrganismParams::taxis_keep`] is on: what never
    /// paid fades over it. 0: no return.
    pub taxis_return_tau_ticks: Fx,
}

impl OrganismParams {
    /// The starting parameters (see the module doc).
    pub const DEFAULT: Self = Self {
        bands: [
            // Energy: hunger below 45 % of the gauge. At 0.6 the robot was
            // hungry 97 % of its life: a seating rarely charged past the edge.
            Band::lit("0.45", "1.0"),
            Band::lit("0.0", "0.6"), // fatigue
            Band::lit("0.7", "1.0"), // safety
            Band::lit("0.1", "0.8"), // arousal
            // Curiosity: novelty (1 − strength of the contingency just seen)
            // sits near 1 in a room of many contexts, so at [0, 0.3] its drive
            // stood at 0.7, above any hunger, and ruled run-and-tumble for
            // life. Here it is a small standing drive that yields to need.
            Band::lit("0.0", "0.95"),
            Band::lit("0.0", "0.3"), // boredom
            Band::lit("0.2", "1.0"), // social
        ],
        // Energy filtered over ~2 s at 20 Hz; the others over ~1 s.
        level_tau_ticks: [
            Fx::lit("40"),
            Fx::lit("20"),
            Fx::lit("20"),
            Fx::lit("20"),
            Fx::lit("20"),
            Fx::lit("20"),
            Fx::lit("20"),
        ],
        persistence: Fx::lit("0.97"),
        // Enough wander that a robot pressed on by its drift still turns,
        // and that a sated one crosses the room: at 0.12 it stalled 85 % of
        // its time off the dock and never found the dock itself; with the
        // smooth shell and a 0.55 drift, 0.2 / 0.3 / 0.4 / 0.5 stalled
        // 0.63 / 0.28 / 0.19 / 0.17 of it (tuning seeds 1–3, four hours).
        noise_floor: Fx::lit("0.5"),
        noise_ceiling: Fx::lit("0.8"),
        safety_recovery: Fx::lit("0.01"),
        fatigue_recovery: Fx::lit("0.002"),
        boredom_rate: Fx::lit("0.0015"),
        boredom_relief: Fx::lit("0.01"),
        // Two minutes: a robot wedged against a wall for a minute or more sees
        // less change than it is used to, and grows bored enough to tumble.
        change_mean_tau_ticks: Fx::lit("2400"),
        arousal_tau_ticks: Fx::lit("20"),
        arousal_full_change: Fx::lit("0.05"),
        curiosity_tau_ticks: Fx::lit("40"),
        social_decay: Fx::lit("0.0005"),
        delta_deadband: Fx::lit("0.01"),
        learn: Fx::lit("0.1"),
        // One Q16.16 step: strength halves in about 38 minutes alive, so
        // what a life learns lasts hours (the study's 0.005 forgot in 7 s).
        decay: Fx::lit("0.0000153"),
        unmatched_decay_factor: 4,
        credit_rate: Fx::lit("0.1"),
        credit_full_scale: Fx::lit("0.01"),
        trace_lambda: Fx::lit("0.95"),
        contingency_bias: Fx::lit("0.0015"),
        place_tau_ticks: Fx::lit("20"),
        td_alpha: Fx::lit("0.2"),
        td_gamma: Fx::lit("0.9"),
        spatial_bias: Fx::lit("0.004"),
        action_deadband: Fx::lit("0.05"),
        trend_tau_ticks: Fx::lit("100"),
        trend_full_scale: Fx::lit("0.02"),
        stay_quieting: Fx::lit("0.9"),
        tumble_gain: Fx::lit("3"),
        key_max_rate_hz: 20,
        critic_weight: Fx::lit("0.1"),
        relief_reward: Fx::ZERO,
        taxis_rate: Fx::lit("0.02"),
        taxis_trace: Fx::lit("0.9"),
        // Biases add up in the AR(1) baseline to bias / (1 − ρ): 0.006 can
        // move a wheel by a fifth of its range.
        taxis_max: Fx::lit("0.006"),
        // Off: with 600 (thirty seconds) the taxis actor learned to turn
        // toward the beacon while hungry in 3 of 4 lives (without, it
        // turned away), but self-docks did not rise: −0.08 per alive-hour
        // [−0.27, +0.10] against none (tuning seeds 1–5, 12 h); nor did
        // homing from far after a life (held-out seeds 6–20, 60 trials:
        // +0.05 [−0.14, +0.24], sweeps/homing-more-seeds.toml).
        advantage_tau_ticks: Fx::ZERO,
        // On: an hour on the charger is a long run of reward that credited
        // whatever the noise did there. Paused while fed, the organism docks
        // itself more: +0.14 per alive-hour [+0.06, +0.22], 2.1 fewer
        // rescues a day [0.2, 4.0] and a stall fraction of 0.191 against
        // 0.201 (held-out seeds 6–25, 12 h, sweeps/emergence-more-seeds.toml;
        // +0.28 [+0.10, +0.46] on seeds 21–25, first run after the choice).
        taxis_keep: Fx::lit("0.002"),
        // Off: with a return over twenty minutes a life homed no better
        // (sweeps/homing-kept.toml).
        taxis_return_tau_ticks: Fx::ZERO,
    };
}

/// A scalar parameter: its name, the range configuration accepts, and its
/// place in [`OrganismParams`]. The ranges keep the tick's fixed-point
/// arithmetic in range: a host (or a damaged configuration) that sends a
/// value outside is refused, never run.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    /// Its field name, as `[organism.params]` spells it.
    pub key: &'static str,
    /// Smallest accepted value.
    pub min: Fx,
    /// Largest accepted value.
    pub max: Fx,
    /// The field itself.
    pub field: fn(&mut OrganismParams) -> &mut Fx,
}

/// The range of a share, a rate or a probability.
pub const FRACTION: (Fx, Fx) = (Fx::ZERO, Fx::ONE);
/// The range of a time constant in ticks.
pub const TAU: (Fx, Fx) = (Fx::lit("1"), Fx::lit("32767"));
/// The range of a time constant that 0 switches off.
const TAU_OR_OFF: (Fx, Fx) = (Fx::ZERO, Fx::lit("32767"));
/// The range of a full scale that divides: never 0.
const SCALE: (Fx, Fx) = (Fx::lit("0.0001"), Fx::ONE);

macro_rules! specs {
    ($( $field:ident : $range:expr ),* $(,)?) => {
        [$( ParamSpec {
            key: stringify!($field),
            min: $range.0,
            max: $range.1,
            field: |p: &mut OrganismParams| &mut p.$field,
        } ),*]
    };
}

/// Every scalar parameter, with its range.
pub const PARAMS: [ParamSpec; 36] = specs![
    persistence: FRACTION,
    noise_floor: FRACTION,
    noise_ceiling: FRACTION,
    safety_recovery: FRACTION,
    fatigue_recovery: FRACTION,
    boredom_rate: FRACTION,
    boredom_relief: FRACTION,
    change_mean_tau_ticks: TAU,
    arousal_tau_ticks: TAU,
    arousal_full_change: SCALE,
    curiosity_tau_ticks: TAU,
    social_decay: FRACTION,
    delta_deadband: FRACTION,
    learn: FRACTION,
    decay: FRACTION,
    credit_rate: FRACTION,
    credit_full_scale: SCALE,
    trace_lambda: FRACTION,
    contingency_bias: FRACTION,
    place_tau_ticks: TAU,
    td_alpha: FRACTION,
    td_gamma: FRACTION,
    spatial_bias: FRACTION,
    action_deadband: FRACTION,
    trend_tau_ticks: TAU,
    trend_full_scale: (Fx::lit("0.0001"), Fx::lit("100")),
    stay_quieting: FRACTION,
    tumble_gain: (Fx::ZERO, Fx::lit("4")),
    critic_weight: (Fx::ZERO, Fx::lit("100")),
    relief_reward: FRACTION,
    taxis_rate: FRACTION,
    taxis_trace: FRACTION,
    taxis_max: FRACTION,
    advantage_tau_ticks: TAU_OR_OFF,
    taxis_keep: FRACTION,
    taxis_return_tau_ticks: TAU_OR_OFF,
];

/// Why parameters were refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamError {
    /// A scalar outside its [`PARAMS`] range.
    OutOfRange {
        /// The parameter.
        key: &'static str,
    },
    /// A band reversed or outside 0..=1 (the variable's index).
    Band(u8),
    /// A level time constant outside [`TAU`] (the variable's index).
    LevelTau(u8),
    /// The noise floor above its ceiling.
    NoiseFloorAboveCeiling,
}

impl OrganismParams {
    /// Checks every parameter against its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let mut p = self.clone();
        for spec in &PARAMS {
            if !(spec.min..=spec.max).contains((spec.field)(&mut p)) {
                return Err(ParamError::OutOfRange { key: spec.key });
            }
        }
        for (i, b) in self.bands.iter().enumerate() {
            if !(Fx::ZERO <= b.lo && b.lo <= b.hi && b.hi <= Fx::ONE) {
                return Err(ParamError::Band(i as u8));
            }
        }
        for (i, tau) in self.level_tau_ticks.iter().enumerate() {
            if !(TAU.0..=TAU.1).contains(tau) {
                return Err(ParamError::LevelTau(i as u8));
            }
        }
        if self.noise_floor > self.noise_ceiling {
            return Err(ParamError::NoiseFloorAboveCeiling);
        }
        Ok(())
    }
}

impl Default for OrganismParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Ablations are switches, not forks: each removes one mechanism.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Ablations {
    /// No action noise at all.
    pub no_noise: bool,
    /// The contingency memory is read but never written.
    pub frozen_contingencies: bool,
    /// Spatial memory is cleared every tick.
    pub cleared_spatial: bool,
    /// Every drive reads 0.
    pub flat_drives: bool,
    /// Bit i set: sensor channel i reads its mid-range value.
    pub masked_channels: u32,
    /// Bit i set: sensor channel i reads uniform noise.
    pub randomised_channels: u32,
    /// Couplings into energy are ignored.
    pub energy_decoupled: bool,
    /// Noise ignores the drives' trends: no staying while it gets better.
    pub no_trend_stay: bool,
    /// Contingencies are credited by the raw drive change alone, with no
    /// critic (place values) in the TD error.
    pub no_critic: bool,
    /// No learned taxis: the actor neither steers nor learns.
    pub no_taxis: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_need_points_back_into_its_band_and_on_to_the_closed_end() {
        let energy = Band::lit("0.45", "1.0");
        let fatigue = Band::lit("0.0", "0.6");
        let arousal = Band::lit("0.1", "0.8");
        let f = Fx::lit;
        assert_eq!(energy.need(f("0.2")), 1);
        assert_eq!(energy.need(f("0.7")), 1, "fed on until full");
        assert_eq!(fatigue.need(f("0.3")), -1);
        assert_eq!(arousal.need(f("0.05")), 1);
        assert_eq!(arousal.need(f("0.9")), -1);
        assert_eq!(arousal.need(f("0.5")), 0, "two-sided: content inside");
        assert_eq!(Band::lit("0.0", "1.0").need(f("0.5")), 0);
    }

    #[test]
    fn each_spec_names_its_own_field() {
        for (i, spec) in PARAMS.iter().enumerate() {
            let mut p = OrganismParams::DEFAULT;
            let mut reads = PARAMS.map(|s| *(s.field)(&mut p));
            let written = if reads[i] == spec.min {
                spec.max
            } else {
                spec.min
            };
            *(spec.field)(&mut p) = written;
            reads[i] = written;
            assert_eq!(PARAMS.map(|s| *(s.field)(&mut p)), reads, "{}", spec.key);
            assert_ne!(p, OrganismParams::DEFAULT, "{} changed nothing", spec.key);
        }
    }

    #[test]
    fn the_defaults_are_valid_and_each_range_is_enforced() {
        assert_eq!(OrganismParams::DEFAULT.validate(), Ok(()));
        for spec in &PARAMS {
            let mut p = OrganismParams::DEFAULT;
            *(spec.field)(&mut p) = spec.max + Fx::DELTA;
            assert_eq!(p.validate(), Err(ParamError::OutOfRange { key: spec.key }));
        }
        let mut p = OrganismParams::DEFAULT;
        p.bands[2] = Band::lit("0.8", "0.2");
        assert_eq!(p.validate(), Err(ParamError::Band(2)));
        let mut p = OrganismParams::DEFAULT;
        p.level_tau_ticks[1] = Fx::ZERO;
        assert_eq!(p.validate(), Err(ParamError::LevelTau(1)));
    }
}
