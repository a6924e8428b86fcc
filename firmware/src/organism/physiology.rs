//! Physiology: seven slow internal variables in [0, 1], integrating coupled
//! channels, decaying and coupling to the organism's own activity.
//!
//! With `L_v` the sum of level contributions to `v` (present only if some
//! level coupling targets `v`), `I_v` the sum of impulse contributions,
//! `k_v = 1 − e^(−1/τ_v)`, every update clamped to [0, 1]:
//!
//! ```text
//! energy    e  += k_e(L_e − e) + I_e − Σ_i cost_e,i·|a_i|
//! fatigue   f  += Σ_i cost_f,i·|a_i| − r_f·f + k_f(L_f − f) + I_f
//! safety    s  += r_s(1 − s) + k_s(L_s − s) + I_s          (a bump onset is I_s = −0.25)
//! arousal   ar += k_ar(min(Δ/Δ_full, 1) − ar) + I_ar
//! curiosity c  += k_c(novelty − c) + I_c                  (novelty = 1 − contingency strength)
//! boredom   b  += b_rate if Δ < Δ_mean/2 else −b_relief·b, + I_b
//! social    so += −d_so + k_so(L_so − so) + I_so
//! ```
//! where `Δ` is this tick's mean absolute normalised sensor change and
//! `Δ_mean` its running mean.
//!
//! Invariant: every variable stays in [0, 1] whatever the inputs.

use super::coupling::{VARIABLES, Variable};
use crate::fixed_point::{Fx, ONE, ZERO, unit};
use serde::{Deserialize, Serialize};

/// The physiology state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Physiology {
    /// Values in [`Variable`] order.
    pub values: [Fx; VARIABLES],
}

impl Physiology {
    /// A newborn: half fed, rested, safe, calm, curious, not bored.
    pub const NEWBORN: Self = Self {
        values: [
            Fx::lit("0.5"),
            ZERO,
            ONE,
            Fx::lit("0.2"),
            ONE,
            ZERO,
            Fx::lit("0.5"),
        ],
    };
}

impl Default for Physiology {
    fn default() -> Self {
        Self::NEWBORN
    }
}

/// What one tick feeds into physiology.
#[derive(Clone, Copy, Debug, Default)]
pub struct PhysiologyInputs {
    /// Sum of level contributions per variable.
    pub level: [Fx; VARIABLES],
    /// Whether any level coupling targets the variable.
    pub has_level: [bool; VARIABLES],
    /// Sum of impulse contributions per variable.
    pub impulse: [Fx; VARIABLES],
    /// Energy cost of last tick's action.
    pub effort_energy: Fx,
    /// Fatigue cost of last tick's action.
    pub effort_fatigue: Fx,
    /// Mean absolute normalised sensor change this tick.
    pub change: Fx,
    /// Running mean of `change`.
    pub change_mean: Fx,
    /// Novelty of the contingency just observed.
    pub novelty: Fx,
}

/// The per-variable gains the update needs, precomputed at configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhysiologyGains {
    /// `k_v` toward level couplings.
    pub level: [Fx; VARIABLES],
    /// Arousal toward change.
    pub arousal: Fx,
    /// Curiosity toward novelty.
    pub curiosity: Fx,
}

/// The parts of [`super::params::OrganismParams`] the update reads.
#[derive(Clone, Copy, Debug)]
pub struct PhysiologyRates {
    /// Safety recovery.
    pub safety_recovery: Fx,
    /// Fatigue recovery.
    pub fatigue_recovery: Fx,
    /// Boredom growth.
    pub boredom_rate: Fx,
    /// Boredom relief.
    pub boredom_relief: Fx,
    /// Social decay.
    pub social_decay: Fx,
    /// Change meaning full arousal.
    pub arousal_full_change: Fx,
}

impl Physiology {
    /// One tick of the equations in the module doc.
    pub fn update(
        &mut self,
        input: &PhysiologyInputs,
        gains: &PhysiologyGains,
        rates: &PhysiologyRates,
    ) {
        use Variable::*;
        let v = &mut self.values;
        let relax = |x: Fx, i: usize| {
            if input.has_level[i] {
                (input.level[i] - x) * gains.level[i]
            } else {
                ZERO
            }
        };
        let mut next = [ZERO; VARIABLES];
        for var in Variable::ALL {
            let i = var.index();
            let x = v[i];
            let intrinsic = match var {
                Energy => -input.effort_energy,
                Fatigue => input.effort_fatigue - rates.fatigue_recovery * x,
                Safety => rates.safety_recovery * (ONE - x),
                Arousal => {
                    let full = rates.arousal_full_change.max(Fx::DELTA);
                    let felt = unit(input.change.saturating_div(full));
                    gains.arousal * (felt - x)
                }
                Curiosity => gains.curiosity * (input.novelty - x),
                Boredom => {
                    if input.change < input.change_mean / 2 {
                        rates.boredom_rate
                    } else {
                        -rates.boredom_relief * x
                    }
                }
                Social => -rates.social_decay,
            };
            next[i] = unit(
                x.saturating_add(relax(x, i))
                    .saturating_add(input.impulse[i])
                    .saturating_add(intrinsic),
            );
        }
        *v = next;
    }

    /// The value of one variable.
    pub fn get(&self, var: Variable) -> Fx {
        self.values[var.index()]
    }
}
