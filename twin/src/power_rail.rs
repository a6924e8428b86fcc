//! The robot's electronics rail and its brownouts: under-voltage hysteresis
//! on the cell's terminal voltage.
//!
//! The rail browns out when the terminal voltage falls below `brownout_v`
//! and comes back only above `recovery_v` (> `brownout_v`). When the load
//! vanishes at brownout the voltage rebounds by `i·r`; the gap keeps that
//! rebound from rebooting the robot, so the firmware cannot boot-loop on a
//! flat cell.
//!
//! What it must not know: the cell's chemistry (it is handed a terminal
//! voltage), the firmware, the clock.
//!
//! Invariant: the rail changes state only by crossing `brownout_v` downward
//! or `recovery_v` upward, and each change is counted once.

/// Whether the robot's electronics have power.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rail {
    /// Powered: the firmware runs.
    On,
    /// Browned out: the firmware is off, RAM is lost.
    BrownedOut,
}

/// A rail transition during a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RailEvent {
    /// The terminal voltage fell below `brownout_v`.
    BrownedOut,
    /// The terminal voltage rose above `recovery_v`: the robot boots.
    Recovered,
}

/// The rail's state and its history of brownouts and recoveries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PowerRail {
    state: Rail,
    brownouts: u32,
    recoveries: u32,
}

impl PowerRail {
    /// A rail in `state` with no history.
    pub const fn new(state: Rail) -> Self {
        Self {
            state,
            brownouts: 0,
            recoveries: 0,
        }
    }

    /// Follows the terminal voltage `terminal_v` through the hysteresis
    /// between `brownout_v` and `recovery_v`; returns the transition, if any.
    pub fn follow(
        &mut self,
        terminal_v: f64,
        brownout_v: f64,
        recovery_v: f64,
    ) -> Option<RailEvent> {
        match self.state {
            Rail::On if terminal_v < brownout_v => {
                self.state = Rail::BrownedOut;
                self.brownouts += 1;
                Some(RailEvent::BrownedOut)
            }
            Rail::BrownedOut if terminal_v > recovery_v => {
                self.state = Rail::On;
                self.recoveries += 1;
                Some(RailEvent::Recovered)
            }
            _ => None,
        }
    }

    /// The rail's state.
    pub const fn state(&self) -> Rail {
        self.state
    }

    /// Brownouts so far.
    pub const fn brownouts(&self) -> u32 {
        self.brownouts
    }

    /// Recoveries (boots after a brownout) so far.
    pub const fn recoveries(&self) -> u32 {
        self.recoveries
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rebound_inside_the_hysteresis_gap_does_not_reboot_the_robot() {
        // Law: the rail is a comparator with hysteresis; between its two
        // thresholds it keeps whatever state it had.
        let mut rail = PowerRail::new(Rail::On);
        assert_eq!(rail.follow(3.2, 3.0, 3.4), None);
        assert_eq!(rail.follow(2.9, 3.0, 3.4), Some(RailEvent::BrownedOut));
        assert_eq!(rail.follow(3.3, 3.0, 3.4), None);
        assert_eq!(rail.state(), Rail::BrownedOut);
        assert_eq!(rail.follow(3.5, 3.0, 3.4), Some(RailEvent::Recovered));
        assert_eq!((rail.brownouts(), rail.recoveries()), (1, 1));
    }
}
