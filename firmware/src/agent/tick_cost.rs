//! How a board measures what one organism tick costs.
//!
//! What it must not know: the organism, the link. A meter only brackets a
//! stretch of code the agent chooses: the organism tick and nothing else,
//! so decoding, encoding and I/O never inflate the figure.
//!
//! Invariant: [`CounterMeter`] reports wrapping deltas, so a counter that
//! rolls over between `start` and `stop` still gives the true cost.

use crate::frame::TickCost;
use crate::wire::Capabilities;

/// Brackets the organism tick with a board's counters.
pub trait TickCostMeter {
    /// What the meter measures: [`Capabilities::CYCLE_COUNT`] and/or
    /// [`Capabilities::INSTRUCTION_COUNT`]; the hello reports it.
    fn capabilities(&self) -> Capabilities {
        Capabilities::NONE
    }

    /// Called immediately before the organism tick.
    fn start(&mut self);

    /// Called immediately after it; the cost since [`Self::start`].
    fn stop(&mut self) -> TickCost;
}

/// A meter that measures nothing (a host process): every cost is 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoTickCost;

impl TickCostMeter for NoTickCost {
    fn start(&mut self) {}

    fn stop(&mut self) -> TickCost {
        TickCost::default()
    }
}

/// A meter over two free-running counters read by `read` as `(cycles,
/// instructions)`: RV32 `mcycle`/`minstret`, or an ESP32-C3 performance
/// counter. The board supplies the reading, so this file needs no `unsafe`
/// or assembly.
#[derive(Clone, Copy, Debug)]
pub struct CounterMeter<F> {
    read: F,
    capabilities: Capabilities,
    at_start: (u32, u32),
}

impl<F: FnMut() -> (u32, u32)> CounterMeter<F> {
    /// A meter that reads `read`, claiming `capabilities` (say which of the
    /// two counters are real; a missing one should read 0).
    pub const fn new(read: F, capabilities: Capabilities) -> Self {
        Self {
            read,
            capabilities,
            at_start: (0, 0),
        }
    }
}

impl<F: FnMut() -> (u32, u32)> TickCostMeter for CounterMeter<F> {
    fn capabilities(&self) -> Capabilities {
        self.capabilities
    }

    fn start(&mut self) {
        self.at_start = (self.read)();
    }

    fn stop(&mut self) -> TickCost {
        let (cycles, instructions) = (self.read)();
        TickCost {
            cycles: cycles.wrapping_sub(self.at_start.0),
            instructions: instructions.wrapping_sub(self.at_start.1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_counter_meter_reports_wrapping_deltas() {
        let mut now = u32::MAX - 1;
        let mut meter = CounterMeter::new(
            move || {
                let r = (now, now / 2);
                now = now.wrapping_add(5);
                r
            },
            Capabilities::CYCLE_COUNT,
        );
        meter.start();
        let cost = meter.stop();
        assert_eq!(cost.cycles, 5);
        assert_eq!(meter.capabilities(), Capabilities::CYCLE_COUNT);
        assert_eq!(NoTickCost.stop(), TickCost::default());
    }
}
