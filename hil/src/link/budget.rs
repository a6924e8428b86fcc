//! The link budget: whether a serial line is fast enough for a body at a
//! tick rate, from the worst-case frame sizes of the wire format.
//!
//! What it must not know: the port or the board. It is arithmetic over
//! [`emergent_firmware::wire::sizes`], checked before a run starts.
//!
//! Invariant: the bytes counted per tick bound what a tick can put on the
//! line in both directions (one sensor frame out, one action frame back),
//! at 10 bits per byte (8N1 framing).

use emergent_firmware::wire::sizes::{
    action_frame_msg_max_len, frame_max_len, sensor_frame_msg_max_len,
};

/// Bits on the line per byte: start, 8 data, stop.
pub const BITS_PER_BYTE: u64 = 10;

/// The most of a line's capacity a run may plan to use: the rest is
/// headroom for retransmissions, snapshots and logs.
pub const MAX_UTILISATION: f64 = 0.5;

/// What a body at a tick rate asks of a line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkBudget {
    /// Worst-case bytes of one tick's sensor and action frames together.
    pub bytes_per_tick: u64,
    /// Ticks per second.
    pub tick_hz: u32,
    /// The line's rate, bits per second.
    pub baud: u32,
}

impl std::fmt::Display for LinkBudget {
    /// The arithmetic, as a run reports it before it starts.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} bytes per tick x {} Hz x {BITS_PER_BYTE} bits = {} bit/s of {} baud ({:.1} %)",
            self.bytes_per_tick,
            self.tick_hz,
            self.bits_per_s(),
            self.baud,
            self.utilisation() * 100.0
        )
    }
}

impl LinkBudget {
    /// The budget of a body of `sensors` and `actuators` channels.
    #[must_use]
    pub fn new(sensors: usize, actuators: usize, tick_hz: u32, baud: u32) -> Self {
        // One byte of enum tag in front of each message.
        let sensor = frame_max_len(1 + sensor_frame_msg_max_len(sensors));
        let action = frame_max_len(1 + action_frame_msg_max_len(actuators));
        Self {
            bytes_per_tick: (sensor + action) as u64,
            tick_hz,
            baud,
        }
    }

    /// Bits per second the lockstep needs.
    pub fn bits_per_s(&self) -> u64 {
        self.bytes_per_tick * u64::from(self.tick_hz) * BITS_PER_BYTE
    }

    /// The share of the line the lockstep needs (1.0 is all of it).
    pub fn utilisation(&self) -> f64 {
        self.bits_per_s() as f64 / f64::from(self.baud.max(1))
    }

    /// Whether the run leaves the line enough headroom.
    pub fn fits(&self) -> bool {
        self.utilisation() <= MAX_UTILISATION
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_body_fits_115200_baud_at_20_hz_but_not_9600_at_30_hz() {
        use crate::body_adapter::{ACTUATORS, SENSORS};
        assert!(LinkBudget::new(SENSORS, ACTUATORS, 20, 115_200).fits());
        let slow = LinkBudget::new(SENSORS, ACTUATORS, 30, 9_600);
        assert!(!slow.fits(), "{:.0} % fits", slow.utilisation() * 100.0);
    }
}
