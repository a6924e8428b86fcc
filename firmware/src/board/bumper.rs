//! Bump switches read through [`embedded_hal::digital::InputPin`].
//!
//! Reference wiring: a normally-open microswitch from the GPIO to ground,
//! with the MCU's internal pull-up enabled, so the pin reads **low while the
//! bumper is pressed** ([`ContactPolarity::ActiveLow`]). Active-low is the
//! usual choice because a broken wire then reads "not pressed" instead of
//! pinning the robot in a permanent collision, and the pull-up costs nothing.
//!
//! What it must not know: where the switch is on the chassis, or debounce
//! timing in wall-clock units. The body samples once per tick (15–30 Hz),
//! far slower than switch bounce (a few ms), so one read per tick is
//! already debounced to within one tick.
//!
//! Invariant: a pressed switch reads as count 1, a released one as 0,
//! whatever the polarity; a pin error is returned, never read as released.

use embedded_hal::digital::{ErrorKind, InputPin};

/// Which pin level means "pressed".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactPolarity {
    /// Pressed pulls the pin low (switch to ground, pull-up). Reference.
    ActiveLow,
    /// Pressed drives the pin high (switch to supply, pull-down).
    ActiveHigh,
}

/// Why a bumper could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BumperError<E> {
    /// The input pin failed.
    Pin(E),
}

impl<E: embedded_hal::digital::Error> BumperError<E> {
    /// The embedded-hal error kind behind this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Pin(e) => e.kind(),
        }
    }
}

/// One bump switch.
#[derive(Debug)]
pub struct Bumper<P> {
    pin: P,
    polarity: ContactPolarity,
}

impl<P: InputPin> Bumper<P> {
    /// A switch on `pin` wired as `polarity` says.
    pub fn new(pin: P, polarity: ContactPolarity) -> Self {
        Self { pin, polarity }
    }

    /// True while the switch is pressed.
    pub fn is_pressed(&mut self) -> Result<bool, BumperError<P::Error>> {
        match self.polarity {
            ContactPolarity::ActiveLow => self.pin.is_low(),
            ContactPolarity::ActiveHigh => self.pin.is_high(),
        }
        .map_err(BumperError::Pin)
    }

    /// The contact as a count: 1 pressed, 0 released.
    pub fn read_count(&mut self) -> Result<u8, BumperError<P::Error>> {
        self.is_pressed().map(u8::from)
    }

    /// Gives the pin back.
    pub fn release(self) -> P {
        self.pin
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use embedded_hal_mock::eh1::MockError;
    use embedded_hal_mock::eh1::digital::{Mock, State, Transaction as T};

    #[test]
    fn an_active_low_switch_reads_pressed_when_the_pin_is_low() {
        let mut pin = Mock::new(&[T::get(State::Low), T::get(State::High)]);
        let mut bumper = Bumper::new(pin.clone(), ContactPolarity::ActiveLow);
        assert_eq!(bumper.read_count(), Ok(1));
        assert_eq!(bumper.read_count(), Ok(0));
        pin.done();
    }

    #[test]
    fn an_active_high_switch_reads_pressed_when_the_pin_is_high() {
        let mut pin = Mock::new(&[T::get(State::High), T::get(State::Low)]);
        let mut bumper = Bumper::new(pin.clone(), ContactPolarity::ActiveHigh);
        assert_eq!(bumper.is_pressed(), Ok(true));
        assert_eq!(bumper.is_pressed(), Ok(false));
        pin.done();
    }

    #[test]
    fn a_pin_error_is_returned_not_read_as_released() {
        let err = MockError::Io(std::io::ErrorKind::NotConnected);
        let mut pin = Mock::new(&[T::get(State::High).with_error(err.clone())]);
        let mut bumper = Bumper::new(pin.clone(), ContactPolarity::ActiveLow);
        let got = bumper.read_count();
        assert_eq!(got, Err(BumperError::Pin(err)));
        if let Err(e) = got {
            assert_eq!(e.kind(), ErrorKind::Other);
        }
        pin.done();
    }
}
