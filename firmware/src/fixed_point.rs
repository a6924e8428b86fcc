//! Fixed-point arithmetic for the organism: one Q16.16 type and the few
//! functions the loop needs that `fixed` lacks (arc tangent, exponential).
//!
//! The ESP32-C3 has no FPU, so nothing on the tick path touches `f32`.
//! Transcendentals come from CORDIC ([`cordic`]); `exp` is only ever used
//! while configuring (to precompute filter coefficients), never in a tick.

use fixed::types::I16F16;

/// The organism's number: Q16.16, range ±32768 with a resolution of 1/65536.
pub type Fx = I16F16;

/// 0.
pub const ZERO: Fx = Fx::ZERO;
/// 1.
pub const ONE: Fx = Fx::ONE;

/// `num / den` as [`Fx`], saturating; `den == 0` gives 0.
pub fn ratio(num: i32, den: i32) -> Fx {
    if den == 0 {
        return ZERO;
    }
    let q = (i64::from(num) << 16) / i64::from(den);
    Fx::from_bits(q.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32)
}

/// Clamps to `[0, 1]`.
pub fn unit(x: Fx) -> Fx {
    x.clamp(ZERO, ONE)
}

/// Four-quadrant arc tangent in radians, by CORDIC.
pub fn atan2(y: Fx, x: Fx) -> Fx {
    if y == ZERO && x == ZERO {
        return ZERO;
    }
    cordic::atan2(y, x)
}

/// `1 − e^(−dt/τ)`, the per-tick gain of a first-order filter with time
/// constant `tau_ticks`. Computed once per coupling at configuration time.
pub fn filter_gain(tau_ticks: Fx) -> Fx {
    if tau_ticks <= ZERO {
        return ONE;
    }
    // e^(−x) = 1 / e^x keeps CORDIC's exp inside its convergent range for
    // x ≥ 0; a τ under 1/8 tick (1/τ past Q16.16's range for the smallest)
    // is a gain of 1 all the same.
    let x = ONE
        .checked_div(tau_ticks)
        .map_or(Fx::from_num(8), |x| x.min(Fx::from_num(8)));
    unit(ONE - ONE / cordic::exp(x))
}

/// Square root of a non-negative value (0 for negatives).
pub fn sqrt(x: Fx) -> Fx {
    if x <= ZERO {
        return ZERO;
    }
    // Q16.16: sqrt(bits << 16) gives the result's bits exactly.
    let bits = (u64::from(x.to_bits() as u32) << 16).isqrt();
    Fx::from_bits(bits as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Fx, b: f64, tol: f64) -> bool {
        (a.to_num::<f64>() - b).abs() < tol
    }

    #[test]
    fn atan2_covers_all_quadrants() {
        assert!(close(atan2(ONE, ONE), core::f64::consts::FRAC_PI_4, 1e-3));
        assert!(close(
            atan2(ONE, -ONE),
            3.0 * core::f64::consts::FRAC_PI_4,
            1e-3
        ));
        assert!(close(atan2(-ONE, ONE), -core::f64::consts::FRAC_PI_4, 1e-3));
        assert!(close(atan2(ONE, ZERO), core::f64::consts::FRAC_PI_2, 1e-3));
        assert_eq!(atan2(ZERO, ZERO), ZERO);
    }

    #[test]
    fn filter_gain_matches_one_minus_exp() {
        for tau in [1.0f64, 2.0, 10.0, 40.0, 200.0] {
            let k = filter_gain(Fx::from_num(tau));
            assert!(close(k, 1.0 - (-1.0 / tau).exp(), 2e-3), "tau {tau}: {k}");
        }
        assert_eq!(filter_gain(ZERO), ONE);
        // Found by fuzzing the configuration: 1/τ overflowed Q16.16.
        assert!(close(filter_gain(Fx::DELTA), 1.0 - (-8.0f64).exp(), 2e-3));
    }

    #[test]
    fn sqrt_is_exact_on_squares_and_close_elsewhere() {
        assert_eq!(sqrt(Fx::from_num(4)), Fx::from_num(2));
        assert!(close(sqrt(Fx::from_num(0.0591)), 0.2431, 1e-3));
        assert_eq!(sqrt(-ONE), ZERO);
    }

    #[test]
    fn ratio_saturates_and_survives_zero() {
        assert_eq!(ratio(1, 2), Fx::from_num(0.5));
        assert_eq!(ratio(7, 0), ZERO);
        assert_eq!(ratio(i32::MAX, 1), Fx::MAX);
    }
}
