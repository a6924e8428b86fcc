//! Drives: how far each physiology variable sits outside its target band,
//! and the fuzz scale that turns drive magnitudes into action noise.
//!
//! `d_v = lo − v` below the band, `v − hi` above it, 0 inside.
//! `fuzz = clamp(0.6 d_curiosity + 0.4 d_boredom − 0.4 d_energy − 0.3 d_safety,
//! floor, ceiling)`: hunger and fear make the organism more deliberate.
//!
//! Invariant: drives are ≥ 0; fuzz lies in `[floor, ceiling]`.

use super::coupling::{VARIABLES, Variable};
use super::params::Band;
use super::physiology::Physiology;
use crate::fixed_point::{Fx, ZERO};
use serde::{Deserialize, Serialize};

/// Drive magnitudes in [`Variable`] order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Drives {
    /// One per variable, ≥ 0.
    pub values: [Fx; VARIABLES],
}

/// Distance of `value` outside `band`.
pub fn deviation(value: Fx, band: Band) -> Fx {
    if value < band.lo {
        band.lo - value
    } else if value > band.hi {
        value - band.hi
    } else {
        ZERO
    }
}

impl Drives {
    /// Drives of a physiology state against its bands; `flat` zeroes them all.
    pub fn of(physiology: &Physiology, bands: &[Band; VARIABLES], flat: bool) -> Self {
        let mut values = [ZERO; VARIABLES];
        if !flat {
            for (d, (v, b)) in values.iter_mut().zip(physiology.values.iter().zip(bands)) {
                *d = deviation(*v, *b);
            }
        }
        Self { values }
    }

    /// One drive.
    pub fn get(&self, var: Variable) -> Fx {
        self.values[var.index()]
    }

    /// Sum of all drives.
    pub fn total(&self) -> Fx {
        self.values.iter().fold(ZERO, |a, d| a.saturating_add(*d))
    }

    /// The variable with the largest drive (lowest index on ties), or `None`
    /// when every drive is 0.
    pub fn dominant(&self) -> Option<Variable> {
        let mut best: Option<(Variable, Fx)> = None;
        for var in Variable::ALL {
            let d = self.get(var);
            if d > ZERO && best.is_none_or(|(_, b)| d > b) {
                best = Some((var, d));
            }
        }
        best.map(|(v, _)| v)
    }

    /// The noise scale of DESIGN's fuzz formula.
    pub fn fuzz(&self, floor: Fx, ceiling: Fx) -> Fx {
        use Variable::*;
        let f = Fx::from_num::<f32>;
        let raw = f(0.6) * self.get(Curiosity) + f(0.4) * self.get(Boredom)
            - f(0.4) * self.get(Energy)
            - f(0.3) * self.get(Safety);
        raw.clamp(floor, ceiling.max(floor))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drive_is_zero_inside_the_band_and_the_gap_outside() {
        let band = Band::lit("0.5", "0.8");
        assert_eq!(deviation(Fx::from_num(0.6), band), ZERO);
        assert_eq!(deviation(Fx::from_num(0.25), band), Fx::from_num(0.25));
        assert_eq!(deviation(Fx::from_num(1), band), Fx::from_num(0.2));
    }

    #[test]
    fn hunger_lowers_fuzz_and_curiosity_raises_it() {
        let mut d = Drives::default();
        let (lo, hi) = (Fx::from_num(0.03), Fx::from_num(0.8));
        d.values[Variable::Curiosity.index()] = Fx::from_num(0.5);
        let curious = d.fuzz(lo, hi);
        assert!((curious.to_num::<f64>() - 0.3).abs() < 1e-3);
        d.values[Variable::Energy.index()] = Fx::from_num(0.5);
        let hungry = d.fuzz(lo, hi);
        assert!(hungry < curious);
        d.values[Variable::Curiosity.index()] = ZERO;
        assert_eq!(d.fuzz(lo, hi), lo, "clamped to the floor");
    }

    #[test]
    fn dominant_is_none_when_content() {
        let d = Drives::default();
        assert_eq!(d.dominant(), None);
    }
}
