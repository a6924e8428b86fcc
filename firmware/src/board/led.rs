//! An RGB status LED on three PWM channels, driven through
//! [`embedded_hal::pwm::SetDutyCycle`].
//!
//! Command: a level per colour in `0..=1000` (per mille of full brightness;
//! values outside are clamped). For a common-cathode LED the PWM duty is the
//! level; for a common-anode LED (each colour's cathode on a GPIO, on while
//! the pin is low) the duty is inverted, so the level still means light.
//!
//! What it must not know: what a colour means to the organism, or which
//! actuator channel sets it.
//!
//! Invariant: every `i16` level is accepted and clamped; duties never exceed
//! the PWM's maximum, which is read once at construction.

use embedded_hal::pwm::{ErrorKind, SetDutyCycle};

/// Largest level per colour.
pub const LEVEL_MAX: i16 = 1000;

/// One colour of the LED.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Colour {
    /// Red.
    Red,
    /// Green.
    Green,
    /// Blue.
    Blue,
}

impl Colour {
    /// All three, in index order.
    pub const ALL: [Colour; 3] = [Colour::Red, Colour::Green, Colour::Blue];

    /// 0, 1, 2 for red, green, blue.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// How the LED package is wired.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LedPolarity {
    /// Shared cathode to ground; a high pin lights. Reference.
    CommonCathode,
    /// Shared anode to supply; a low pin lights.
    CommonAnode,
}

/// Why an LED command failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LedError<E> {
    /// A PWM channel failed.
    Pwm(E),
}

impl<E: embedded_hal::pwm::Error> LedError<E> {
    /// The embedded-hal error kind behind this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Pwm(e) => e.kind(),
        }
    }
}

/// An RGB LED.
#[derive(Debug)]
pub struct RgbLed<R, G, B> {
    red: R,
    green: G,
    blue: B,
    max: [u16; 3],
    polarity: LedPolarity,
    levels: [i16; 3],
}

impl<R, G, B> RgbLed<R, G, B>
where
    R: SetDutyCycle,
    G: SetDutyCycle<Error = R::Error>,
    B: SetDutyCycle<Error = R::Error>,
{
    /// An LED on three PWM channels. Touches nothing but the PWM maxima.
    pub fn new(red: R, green: G, blue: B, polarity: LedPolarity) -> Self {
        let max = [
            red.max_duty_cycle(),
            green.max_duty_cycle(),
            blue.max_duty_cycle(),
        ];
        Self {
            red,
            green,
            blue,
            max,
            polarity,
            levels: [0; 3],
        }
    }

    /// The last level applied to `colour`, after clamping.
    pub fn level(&self, colour: Colour) -> i16 {
        self.levels[colour.index()]
    }

    /// Sets one colour to `level` (`0..=1000`, clamped).
    pub fn set(&mut self, colour: Colour, level: i16) -> Result<(), LedError<R::Error>> {
        let level = level.clamp(0, LEVEL_MAX);
        let max = self.max[colour.index()];
        let on =
            (u32::from(level.unsigned_abs()) * u32::from(max) / 1000).min(u32::from(max)) as u16;
        let duty = match self.polarity {
            LedPolarity::CommonCathode => on,
            LedPolarity::CommonAnode => max - on,
        };
        match colour {
            Colour::Red => self.red.set_duty_cycle(duty),
            Colour::Green => self.green.set_duty_cycle(duty),
            Colour::Blue => self.blue.set_duty_cycle(duty),
        }
        .map_err(LedError::Pwm)?;
        self.levels[colour.index()] = level;
        Ok(())
    }

    /// Sets all three colours, red first.
    pub fn set_rgb(&mut self, levels: [i16; 3]) -> Result<(), LedError<R::Error>> {
        for colour in Colour::ALL {
            self.set(colour, levels[colour.index()])?;
        }
        Ok(())
    }

    /// Gives the PWM channels back.
    pub fn release(self) -> (R, G, B) {
        (self.red, self.green, self.blue)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use embedded_hal_mock::eh1::MockError;
    use embedded_hal_mock::eh1::pwm::{Mock, Transaction as T};
    use std::vec::Vec;

    fn pin(max: u16, duties: &[u16]) -> Mock {
        let mut t = Vec::from([T::max_duty_cycle(max)]);
        t.extend(duties.iter().map(|&d| T::set_duty_cycle(d)));
        Mock::new(&t)
    }

    #[test]
    fn common_cathode_duty_is_the_level() {
        let (mut r, mut g, mut b) = (pin(1000, &[1000]), pin(4095, &[2047]), pin(255, &[0]));
        let mut led = RgbLed::new(r.clone(), g.clone(), b.clone(), LedPolarity::CommonCathode);
        assert_eq!(led.set_rgb([1000, 500, 0]), Ok(()));
        assert_eq!(led.level(Colour::Green), 500);
        r.done();
        g.done();
        b.done();
    }

    #[test]
    fn common_anode_duty_is_inverted() {
        let (mut r, mut g, mut b) = (pin(1000, &[750]), pin(1000, &[]), pin(1000, &[1000]));
        let mut led = RgbLed::new(r.clone(), g.clone(), b.clone(), LedPolarity::CommonAnode);
        assert_eq!(led.set(Colour::Red, 250), Ok(()));
        assert_eq!(led.set(Colour::Blue, 0), Ok(()));
        r.done();
        g.done();
        b.done();
    }

    #[test]
    fn levels_outside_the_range_saturate() {
        let (mut r, mut g, mut b) = (pin(1000, &[0, 1000]), pin(1000, &[]), pin(1000, &[]));
        let mut led = RgbLed::new(r.clone(), g.clone(), b.clone(), LedPolarity::CommonCathode);
        assert_eq!(led.set(Colour::Red, i16::MIN), Ok(()));
        assert_eq!(led.level(Colour::Red), 0);
        assert_eq!(led.set(Colour::Red, i16::MAX), Ok(()));
        assert_eq!(led.level(Colour::Red), 1000);
        r.done();
        g.done();
        b.done();
    }

    #[test]
    fn a_pwm_error_stops_the_update_and_propagates() {
        let err = MockError::Io(std::io::ErrorKind::TimedOut);
        let mut r = pin(1000, &[100]);
        let mut g = Mock::new(&[
            T::max_duty_cycle(1000),
            T::set_duty_cycle(200).with_error(err.clone()),
        ]);
        let mut b = pin(1000, &[]);
        let mut led = RgbLed::new(r.clone(), g.clone(), b.clone(), LedPolarity::CommonCathode);
        assert_eq!(led.set_rgb([100, 200, 300]), Err(LedError::Pwm(err)));
        assert_eq!(led.level(Colour::Green), 0);
        r.done();
        g.done();
        b.done();
    }
}
