//! A virtual PWM output behind [`embedded_hal::pwm::SetDutyCycle`]: it
//! records the duty the firmware's motor and LED drivers set, for the
//! adapter to turn into what the twin applies.
//!
//! What it must not know: what the pin drives (H-bridge input or LED die),
//! or the twin.
//!
//! Invariants: a duty above the maximum is stored as the maximum (a timer
//! compare register cannot exceed its period); setting never fails; the
//! maximum is fixed at construction and never 0.

use super::Shared;
use embedded_hal::pwm::{ErrorType, SetDutyCycle};

/// The recorded state of one output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PwmState {
    /// The duty last set, `0..=max_duty`.
    pub duty: u16,
    /// Times the duty was set.
    pub writes: u64,
}

/// One PWM output as a driver sees it.
#[derive(Clone, Debug)]
pub struct VirtualPwm {
    max_duty: u16,
    state: Shared<PwmState>,
}

impl VirtualPwm {
    /// An output whose period is `max_duty` counts (at least 1), idle low.
    pub fn new(max_duty: u16) -> Self {
        Self {
            max_duty: max_duty.max(1),
            state: Shared::new(PwmState { duty: 0, writes: 0 }),
        }
    }

    /// What was last set.
    pub fn state(&self) -> PwmState {
        *self.state.lock()
    }

    /// The duty as a fraction of the period, `0..=1`.
    pub fn fraction(&self) -> f32 {
        f32::from(self.state().duty) / f32::from(self.max_duty)
    }
}

impl ErrorType for VirtualPwm {
    type Error = core::convert::Infallible;
}

impl SetDutyCycle for VirtualPwm {
    fn max_duty_cycle(&self) -> u16 {
        self.max_duty
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        let mut s = self.state.lock();
        s.duty = duty.min(self.max_duty);
        s.writes = s.writes.saturating_add(1);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use emergent_firmware::board::{Colour, Decay, HBridge, LedPolarity, RgbLed};

    #[test]
    fn an_h_bridge_driver_leaves_its_duties_on_the_pins() {
        let (a, b) = (VirtualPwm::new(4095), VirtualPwm::new(4095));
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Slow, false);
        m.set(500).expect("infallible");
        // Slow decay forward: IN1 held high, IN2 low for half the period.
        assert_eq!(a.state().duty, 4095);
        assert_eq!(b.state().duty, 2047);
        m.set(-250).expect("infallible");
        assert_eq!((a.state().duty, b.state().duty), (3071, 4095));
    }

    #[test]
    fn an_led_driver_sets_each_colours_duty() {
        let pins = [
            VirtualPwm::new(1000),
            VirtualPwm::new(1000),
            VirtualPwm::new(1000),
        ];
        let [r, g, b] = pins.clone();
        let mut led = RgbLed::new(r, g, b, LedPolarity::CommonCathode);
        led.set_rgb([1000, 250, 0]).expect("infallible");
        assert_eq!(pins.each_ref().map(|p| p.state().duty), [1000, 250, 0]);
        led.set(Colour::Blue, i16::MAX).expect("infallible");
        assert_eq!(pins[2].fraction(), 1.0);
    }

    #[test]
    fn a_duty_past_the_period_is_held_at_the_period() {
        let mut p = VirtualPwm::new(255);
        p.set_duty_cycle(u16::MAX).expect("infallible");
        assert_eq!(
            p.state(),
            PwmState {
                duty: 255,
                writes: 1
            }
        );
        assert_eq!(VirtualPwm::new(0).max_duty_cycle(), 1);
    }
}
