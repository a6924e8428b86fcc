//! Transcendental functions that give the same bits on every host.
//!
//! Why: `f32::sin` and friends call the platform's libm, whose last-bit results
//! differ between systems, so a replay recorded on one machine would drift on
//! another. These forward to the portable libm implementation that rapier's
//! `enhanced-determinism` already selects (through simba's `libm_force`).
//!
//! Must not know: anything else. Invariant: pure functions of their arguments.

use rapier3d::math::{ComplexField, RealField};

/// Sine.
pub fn sin(x: f32) -> f32 {
    ComplexField::sin(x)
}
/// Cosine.
pub fn cos(x: f32) -> f32 {
    ComplexField::cos(x)
}
/// Tangent.
pub fn tan(x: f32) -> f32 {
    ComplexField::tan(x)
}
/// Arc tangent.
pub fn atan(x: f32) -> f32 {
    ComplexField::atan(x)
}
/// Four-quadrant arc tangent of `y / x`.
pub fn atan2(y: f32, x: f32) -> f32 {
    RealField::atan2(y, x)
}
/// Natural logarithm.
pub fn ln(x: f32) -> f32 {
    ComplexField::ln(x)
}
/// Base-10 logarithm.
pub fn log10(x: f32) -> f32 {
    ComplexField::log10(x)
}
/// e^x.
pub fn exp(x: f32) -> f32 {
    ComplexField::exp(x)
}
/// x^y.
pub fn powf(x: f32, y: f32) -> f32 {
    ComplexField::powf(x, y)
}
