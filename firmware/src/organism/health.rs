//! Memory health: how much the organism remembers and how differentiated
//! its places are, as a few numbers a report or a statistics message can
//! carry (a few dozen bytes, never the tables themselves).
//!
//! What it must not know: what a context or a place means.
//!
//! Invariants: computing it changes nothing; it walks each table once
//! (bounded by the capacities), so it belongs between ticks.

use super::Life;
use super::contingency_memory::{ContingencyHealth, DecayTable};
use super::spatial_memory::PLACE_CELLS;
use crate::fixed_point::{Fx, ZERO};
use serde::{Deserialize, Serialize};

/// A contingency counts as live at this decayed strength or above (Q0.16):
/// 1/64, a sixth of one observation's strength.
pub const LIVE_FLOOR: u16 = 1024;

/// The organism's memory, summarised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MemoryHealth {
    /// Ticks alive.
    pub age: u32,
    /// The contingency table.
    pub contingencies: ContingencyHealth,
    /// Place cells in use.
    pub places: u8,
    /// Shannon entropy of the visits over the cells in use, over the log of
    /// the cell count, 0..1 (Q16.16 bits).
    pub place_entropy: Fx,
    /// Highest minus lowest place value among the cells in use.
    pub place_value_spread: Fx,
}

impl MemoryHealth {
    /// The figures of `life` with decay table `decay`.
    pub fn of<const S: usize, const A: usize, const C: usize>(
        life: &Life<S, A, C>,
        decay: &DecayTable,
    ) -> Self {
        let used = life.spatial.cells.iter().filter(|c| c.visits > 0);
        let total: u32 = used.clone().map(|c| u32::from(c.visits)).sum();
        let (mut lo, mut hi) = (Fx::MAX, Fx::MIN);
        let mut places = 0u8;
        let mut entropy = ZERO;
        for c in used {
            places += 1;
            lo = lo.min(c.value);
            hi = hi.max(c.value);
            // −p·log2(p) with log2 from the fixed-point crate's integer part
            // and a linear fraction: accurate to about 0.09 bit, enough to
            // tell two busy cells from sixty.
            let p = crate::fixed_point::ratio(i32::from(c.visits), total.max(1) as i32);
            entropy += p * log2_approx(p).saturating_neg();
        }
        let max_bits = log2_approx(Fx::from_num(PLACE_CELLS as i32));
        Self {
            age: life.age,
            contingencies: life.memory.health(life.age, decay, LIVE_FLOOR),
            places,
            place_entropy: if places > 1 {
                (entropy / max_bits).clamp(ZERO, Fx::ONE)
            } else {
                ZERO
            },
            place_value_spread: if places > 0 { hi - lo } else { ZERO },
        }
    }
}

/// log2 of a positive number: the exponent plus the mantissa's linear
/// fraction (exact at powers of two). 0 for non-positive input.
fn log2_approx(x: Fx) -> Fx {
    let bits = x.to_bits();
    if bits <= 0 {
        return ZERO;
    }
    let msb = 31 - bits.leading_zeros() as i32; // bit index; 16 is 1.0
    let exponent = msb - 16;
    let mantissa = if msb >= 16 {
        bits >> (msb - 16)
    } else {
        bits << (16 - msb)
    }; // 1.0 ..< 2.0 in Q16
    Fx::from_num(exponent) + Fx::from_bits(mantissa - (1 << 16))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log2_is_exact_at_powers_of_two_and_close_between() {
        assert_eq!(log2_approx(Fx::from_num(8)), Fx::from_num(3));
        assert_eq!(log2_approx(Fx::from_num(0.25)), Fx::from_num(-2));
        let three = log2_approx(Fx::from_num(3)).to_num::<f64>();
        assert!((three - 3f64.log2()).abs() < 0.09, "{three}");
    }

    #[test]
    fn a_newborn_remembers_nothing() {
        let o = crate::organism::tests::small(1);
        let h = o.memory_health();
        assert_eq!(h.contingencies, ContingencyHealth::default());
        assert_eq!(
            (h.places, h.place_entropy, h.place_value_spread),
            (0, ZERO, ZERO)
        );
    }

    #[test]
    fn a_lived_life_has_live_entries_and_places() {
        let mut o = crate::organism::tests::small(2);
        for t in 0..3000 {
            o.tick(&crate::organism::tests::frame(t));
        }
        let h = o.memory_health();
        assert_eq!(h.age, 3000);
        assert!(
            h.contingencies.live > 0 && h.contingencies.contexts > 0,
            "{h:?}"
        );
        assert!(h.contingencies.contexts <= h.contingencies.live);
        assert!(h.places > 0, "{h:?}");
    }
}
