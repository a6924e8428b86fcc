//! Virtual peripherals: the reference board's parts as plain state behind
//! the same embedded-hal 1.0 traits (and the firmware's own
//! [`Adc`](emergent_firmware::board::Adc) trait) the real parts sit behind,
//! so the firmware's drivers cannot tell where they run.
//!
//! One file per part:
//! - [`i2c_bus`]: a bus that routes transactions by 7-bit address and NACKs
//!   addresses nobody answers;
//! - [`ina219`], [`mpu6050`], [`tof`]: register maps built from the
//!   firmware drivers' public `regs` modules (same indices, same big-endian
//!   encodings, same status bits);
//! - [`adc`]: analogue inputs quantised to the converter's bits;
//! - [`pin`]: digital inputs (the bump switch);
//! - [`pwm`]: PWM outputs that record the duty the firmware set;
//! - [`onchip`]: MCU-internal sources the firmware reads without a driver of
//!   its own (radio RSSI, die temperature).
//!
//! What it must not know: the twin, channel indices, the body schema or the
//! organism. A device is told a physical value in SI-ish units and answers
//! register reads; which twin channel that value came from is the body
//! adapter's business.
//!
//! Invariants, each defended by the tests at the bottom of its file:
//! - every `present_*` method accepts any `f32` (NaN included), never
//!   panics, and returns whether the value lay outside the part's span (and
//!   was therefore saturated), so the adapter can count it;
//! - no register ever holds a value derived from a non-finite input: NaN
//!   reads as the part's rest value;
//! - no bus, pin or PWM operation panics on any byte pattern or duty;
//! - nothing reads a clock or draws a random number.
//!
//! Sharing: the adapter presents values and the drivers read them, so each
//! part is a [`Shared`] handle: one clone inside the driver, one kept by the
//! adapter. A poisoned lock (only after a panic elsewhere) is recovered,
//! never propagated as a second panic.

pub mod adc;
pub mod i2c_bus;
pub mod ina219;
pub mod mpu6050;
pub mod onchip;
pub mod pin;
pub mod pwm;
pub mod tof;

pub use adc::{AdcInput, VirtualAdc};
pub use i2c_bus::{I2cTarget, VirtualI2c, VirtualI2cError};
pub use ina219::VirtualIna219;
pub use mpu6050::VirtualMpu6050;
pub use onchip::{VirtualDieSensor, VirtualRadio};
pub use pin::VirtualInputPin;
pub use pwm::VirtualPwm;
pub use tof::VirtualTof;

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// One part's state, shared between the adapter and a driver.
///
/// `Arc<Mutex<_>>` rather than `Rc<RefCell<_>>` so a body adapter can move
/// to the thread that runs a link.
#[derive(Debug, Default)]
pub struct Shared<T>(Arc<Mutex<T>>);

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Self(Arc::clone(&self.0))
    }
}

impl<T> Shared<T> {
    /// Wraps `value`.
    pub fn new(value: T) -> Self {
        Self(Arc::new(Mutex::new(value)))
    }

    /// Locks the state. A poisoned lock is recovered: the state is plain
    /// data, valid after any partial update.
    pub fn lock(&self) -> MutexGuard<'_, T> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// `value` clamped to `lo..=hi` (NaN → `rest`), and whether it had to move.
pub(crate) fn clamp_span(value: f32, lo: f32, hi: f32, rest: f32) -> (f32, bool) {
    if value.is_nan() {
        return (rest, true);
    }
    if value < lo {
        (lo, true)
    } else if value > hi {
        (hi, true)
    } else {
        (value, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamping_reports_every_value_that_had_to_move() {
        assert_eq!(clamp_span(0.5, 0.0, 1.0, 0.0), (0.5, false));
        assert_eq!(clamp_span(f32::NAN, 0.0, 1.0, 0.25), (0.25, true));
        assert_eq!(clamp_span(f32::INFINITY, 0.0, 1.0, 0.0), (1.0, true));
        assert_eq!(clamp_span(f32::NEG_INFINITY, 0.0, 1.0, 0.0), (0.0, true));
    }

    #[test]
    fn a_shared_handle_sees_what_its_clone_wrote() {
        let a = Shared::new(1u8);
        let b = a.clone();
        *b.lock() = 7;
        assert_eq!(*a.lock(), 7);
    }
}
