//! A virtual digital input behind [`embedded_hal::digital::InputPin`]: the
//! level the adapter sets, read by the firmware's `Bumper` driver.
//!
//! The reference bump switch closes to ground against a pull-up, so the
//! part is modelled as what it is electrically: [`VirtualInputPin::set_closed`]
//! pulls the line low, open lets the pull-up hold it high. The firmware's
//! [`ContactPolarity`](emergent_firmware::board::ContactPolarity) then decides
//! what a level means, exactly as on the board.
//!
//! What it must not know: what the switch is for, or the twin.
//!
//! Invariant: reads never fail; the level is whatever was last set (high,
//! the pull-up, at construction).

use super::Shared;
use embedded_hal::digital::{ErrorType, InputPin};

/// The electrical state of one input line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PinLevel {
    /// Whether the line reads high.
    pub high: bool,
}

/// One input pin as a driver sees it.
#[derive(Clone, Debug)]
pub struct VirtualInputPin {
    level: Shared<PinLevel>,
}

impl VirtualInputPin {
    /// A pin pulled up (high) until told otherwise.
    pub fn pulled_up() -> Self {
        Self {
            level: Shared::new(PinLevel { high: true }),
        }
    }

    /// Drives the line directly.
    pub fn set_high(&self, high: bool) {
        self.level.lock().high = high;
    }

    /// A switch to ground against the pull-up: closed reads low.
    pub fn set_closed(&self, closed: bool) {
        self.set_high(!closed);
    }

    /// Whether the line is high now.
    pub fn level_high(&self) -> bool {
        self.level.lock().high
    }
}

impl ErrorType for VirtualInputPin {
    type Error = core::convert::Infallible;
}

impl InputPin for VirtualInputPin {
    fn is_high(&mut self) -> Result<bool, Self::Error> {
        Ok(self.level_high())
    }

    fn is_low(&mut self) -> Result<bool, Self::Error> {
        Ok(!self.level_high())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use emergent_firmware::board::{Bumper, ContactPolarity};

    #[test]
    fn a_closed_switch_reads_pressed_through_the_active_low_driver() {
        let pin = VirtualInputPin::pulled_up();
        let mut bumper = Bumper::new(pin.clone(), ContactPolarity::ActiveLow);
        assert_eq!(bumper.read_count(), Ok(0), "the pull-up holds it released");
        pin.set_closed(true);
        assert!(!pin.level_high(), "pressed pulls the line low");
        assert_eq!(bumper.read_count(), Ok(1));
        pin.set_closed(false);
        assert_eq!(bumper.read_count(), Ok(0));
    }
}
