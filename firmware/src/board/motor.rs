//! Brushed DC drive motors on DRV8833-style H-bridges: two PWM inputs per
//! motor, driven through [`embedded_hal::pwm::SetDutyCycle`].
//!
//! Command: a count in `−1000..=1000` (values outside are clamped). The
//! sign is the direction: positive drives OUT1 high against OUT2, which the
//! reference harness wires so that positive moves the robot **forward** on
//! both sides; a motor mounted mirrored sets `reversed`. Magnitude is the
//! fraction of full drive in per mille.
//!
//! Decay mode, from the DRV8833 datasheet's PWM control table:
//!
//! | xIN1 | xIN2 | function                    |
//! |------|------|-----------------------------|
//! | PWM  | 0    | forward, fast decay (coast) |
//! | 1    | PWM  | forward, slow decay (brake) |
//! | 0    | PWM  | reverse, fast decay         |
//! | PWM  | 1    | reverse, slow decay         |
//!
//! In slow decay the PWM input is held high for the *off* part of the
//! cycle, so its duty is `1 − |command|`. The reference choice is
//! [`Decay::Slow`]: speed is close to linear in duty and stays controllable
//! at the small commands persistence and noise produce, which fast decay
//! loses to coasting. Command 0 brakes in slow decay and coasts in fast.
//!
//! What it must not know: wheel size, speed in m/s, or which actuator
//! channel drives it.
//!
//! Invariants:
//! - the PWM maximum is read once at construction (a bounded, fixed set of
//!   bus calls per command afterwards: exactly two `set_duty_cycle`);
//! - every `i16` command is accepted and clamped; duties never exceed the
//!   PWM's maximum.

use embedded_hal::pwm::{ErrorKind, SetDutyCycle};

/// Largest command magnitude.
pub const COMMAND_MAX: i16 = 1000;

/// What the bridge does while the PWM is off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decay {
    /// Windings shorted (brake): linear speed control. Reference.
    Slow,
    /// Bridge open (coast): smoother, but a dead zone at small duties.
    Fast,
}

/// Why a motor command failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorError<E> {
    /// A PWM channel failed.
    Pwm(E),
}

impl<E: embedded_hal::pwm::Error> MotorError<E> {
    /// The embedded-hal error kind behind this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Pwm(e) => e.kind(),
        }
    }
}

/// `per_mille` of `max`, rounded down; `per_mille` is at most 1000.
fn duty(per_mille: u16, max: u16) -> u16 {
    let d = u32::from(per_mille.min(1000)) * u32::from(max) / 1000;
    d.min(u32::from(max)) as u16
}

/// One motor on one H-bridge.
#[derive(Debug)]
pub struct HBridge<P1, P2> {
    in1: P1,
    in2: P2,
    max1: u16,
    max2: u16,
    decay: Decay,
    reversed: bool,
    command: i16,
}

impl<P1, P2> HBridge<P1, P2>
where
    P1: SetDutyCycle,
    P2: SetDutyCycle<Error = P1::Error>,
{
    /// A motor on `in1`/`in2`. Touches nothing but the PWM maxima: the
    /// bridge keeps whatever duty it had until the first command.
    pub fn new(in1: P1, in2: P2, decay: Decay, reversed: bool) -> Self {
        let (max1, max2) = (in1.max_duty_cycle(), in2.max_duty_cycle());
        Self {
            in1,
            in2,
            max1,
            max2,
            decay,
            reversed,
            command: 0,
        }
    }

    /// The last command applied, after clamping (before `reversed`).
    pub fn command(&self) -> i16 {
        self.command
    }

    /// Drives the motor at `command` (`−1000..=1000`, clamped).
    pub fn set(&mut self, command: i16) -> Result<(), MotorError<P1::Error>> {
        let command = command.clamp(-COMMAND_MAX, COMMAND_MAX);
        let signed = if self.reversed { -command } else { command };
        let speed = signed.unsigned_abs();
        let (d1, d2) = match (self.decay, signed >= 0) {
            (Decay::Fast, true) => (duty(speed, self.max1), 0),
            (Decay::Fast, false) => (0, duty(speed, self.max2)),
            (Decay::Slow, true) => (self.max1, duty(1000 - speed, self.max2)),
            (Decay::Slow, false) => (duty(1000 - speed, self.max1), self.max2),
        };
        self.in1.set_duty_cycle(d1).map_err(MotorError::Pwm)?;
        self.in2.set_duty_cycle(d2).map_err(MotorError::Pwm)?;
        self.command = command;
        Ok(())
    }

    /// Both inputs low: the bridge opens and the motor coasts.
    pub fn coast(&mut self) -> Result<(), MotorError<P1::Error>> {
        self.in1.set_duty_cycle(0).map_err(MotorError::Pwm)?;
        self.in2.set_duty_cycle(0).map_err(MotorError::Pwm)?;
        self.command = 0;
        Ok(())
    }

    /// Both inputs high: the windings are shorted and the motor brakes.
    pub fn brake(&mut self) -> Result<(), MotorError<P1::Error>> {
        self.in1
            .set_duty_cycle(self.max1)
            .map_err(MotorError::Pwm)?;
        self.in2
            .set_duty_cycle(self.max2)
            .map_err(MotorError::Pwm)?;
        self.command = 0;
        Ok(())
    }

    /// Gives the PWM channels back.
    pub fn release(self) -> (P1, P2) {
        (self.in1, self.in2)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use embedded_hal_mock::eh1::MockError;
    use embedded_hal_mock::eh1::pwm::{Mock, Transaction as T};
    use std::vec::Vec;

    /// Two mocks that first report `max`, then expect `duties`.
    fn pins(max: u16, in1: &[u16], in2: &[u16]) -> (Mock, Mock) {
        let script = |duties: &[u16]| {
            let mut t = Vec::from([T::max_duty_cycle(max)]);
            t.extend(duties.iter().map(|&d| T::set_duty_cycle(d)));
            Mock::new(&t)
        };
        (script(in1), script(in2))
    }

    #[test]
    fn slow_decay_forward_holds_in1_high_and_pwms_in2_low_time() {
        // Forward slow decay: xIN1 = 1, xIN2 = PWM with duty 1 − speed.
        let (mut a, mut b) = pins(1000, &[1000, 1000], &[750, 0]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Slow, false);
        assert_eq!(m.set(250), Ok(()));
        assert_eq!(m.set(1000), Ok(()));
        a.done();
        b.done();
    }

    #[test]
    fn slow_decay_reverse_pwms_in1_and_holds_in2_high() {
        let (mut a, mut b) = pins(2047, &[1535], &[2047]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Slow, false);
        // 25 % reverse: IN1 duty 75 % of 2047 = 1535.25 → 1535.
        assert_eq!(m.set(-250), Ok(()));
        a.done();
        b.done();
    }

    #[test]
    fn fast_decay_pwms_one_input_and_grounds_the_other() {
        let (mut a, mut b) = pins(1000, &[400, 0, 0], &[0, 400, 0]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Fast, false);
        assert_eq!(m.set(400), Ok(()));
        assert_eq!(m.set(-400), Ok(()));
        // Zero in fast decay coasts: both low.
        assert_eq!(m.set(0), Ok(()));
        a.done();
        b.done();
    }

    #[test]
    fn zero_in_slow_decay_brakes() {
        let (mut a, mut b) = pins(1000, &[1000], &[1000]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Slow, false);
        assert_eq!(m.set(0), Ok(()));
        a.done();
        b.done();
    }

    #[test]
    fn commands_beyond_full_scale_saturate() {
        let (mut a, mut b) = pins(1000, &[1000, 0], &[0, 1000]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Fast, false);
        assert_eq!(m.set(i16::MAX), Ok(()));
        assert_eq!(m.command(), 1000);
        assert_eq!(m.set(i16::MIN), Ok(()));
        assert_eq!(m.command(), -1000);
        a.done();
        b.done();
    }

    #[test]
    fn a_reversed_motor_swaps_direction() {
        let (mut a, mut b) = pins(1000, &[0], &[300]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Fast, true);
        assert_eq!(m.set(300), Ok(()));
        assert_eq!(m.command(), 300);
        a.done();
        b.done();
    }

    #[test]
    fn a_pwm_error_propagates_and_keeps_the_old_command() {
        let err = MockError::Io(std::io::ErrorKind::BrokenPipe);
        let mut a = Mock::new(&[
            T::max_duty_cycle(1000),
            T::set_duty_cycle(500).with_error(err.clone()),
        ]);
        let mut b = Mock::new(&[T::max_duty_cycle(1000)]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Fast, false);
        let got = m.set(500);
        assert_eq!(got, Err(MotorError::Pwm(err)));
        if let Err(e) = got {
            assert_eq!(e.kind(), ErrorKind::Other);
        }
        assert_eq!(m.command(), 0);
        a.done();
        b.done();
    }

    #[test]
    fn coast_and_brake_set_both_inputs() {
        let (mut a, mut b) = pins(255, &[0, 255], &[0, 255]);
        let mut m = HBridge::new(a.clone(), b.clone(), Decay::Slow, false);
        assert_eq!(m.coast(), Ok(()));
        assert_eq!(m.brake(), Ok(()));
        a.done();
        b.done();
    }
}
