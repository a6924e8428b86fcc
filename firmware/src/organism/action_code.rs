//! Quantised action codes: one base-3 digit per actuator (−, 0, +). They
//! name an action *delta* in the contingency memory and a dwell's mean
//! action in the spatial transition memory, and turn back into a direction
//! for the biases.
//!
//! Invariant: codes fit a `u16` for up to [`MAX_CODED_ACTUATORS`] actuators.

use crate::fixed_point::{Fx, ZERO};

/// 3^10 < 2^16.
pub const MAX_CODED_ACTUATORS: usize = 10;

/// −1, 0 or +1: the sign of `x` outside a deadband.
pub fn quantise(x: Fx, deadband: Fx) -> i8 {
    if x > deadband {
        1
    } else if x < -deadband {
        -1
    } else {
        0
    }
}

/// Packs per-actuator signs into a code (actuators past the tenth are
/// ignored).
pub fn encode(signs: impl Iterator<Item = i8>) -> u16 {
    let mut code = 0u16;
    let mut place = 1u16;
    for s in signs.take(MAX_CODED_ACTUATORS) {
        code = code.wrapping_add(place.wrapping_mul((s.clamp(-1, 1) + 1) as u16));
        place = place.wrapping_mul(3);
    }
    code
}

/// The sign a code holds for one actuator, as −1, 0 or +1 in [`Fx`].
pub fn direction(code: u16, actuator: usize) -> Fx {
    if actuator >= MAX_CODED_ACTUATORS {
        return ZERO;
    }
    let digit = (code / 3u16.pow(actuator as u32)) % 3;
    Fx::from_num(i32::from(digit) - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_through_directions() {
        let signs = [1i8, -1, 0, 1];
        let code = encode(signs.iter().copied());
        for (i, s) in signs.iter().enumerate() {
            assert_eq!(direction(code, i), Fx::from_num(*s));
        }
        assert_eq!(encode([0i8; 4].iter().copied()), 1 + 3 + 9 + 27);
    }

    #[test]
    fn quantise_has_a_deadband() {
        let d = Fx::from_num(0.1);
        assert_eq!(quantise(Fx::from_num(0.05), d), 0);
        assert_eq!(quantise(Fx::from_num(0.2), d), 1);
        assert_eq!(quantise(Fx::from_num(-0.2), d), -1);
    }
}
