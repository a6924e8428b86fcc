//! The board: the firmware's lockstep agent serving the serial link on the
//! UART, forever.
//!
//! What it must not know: the host, the twin, what the frames mean.
//!
//! Invariants: the organism and the snapshot buffer are the image's
//! statics, borrowed once; the tick cost brackets the organism tick only
//! (the agent places the meter) and reads `mcycle` and `minstret`, so under
//! `qemu -icount shift=0` a tick's instruction count is deterministic;
//! the loop ([`defmt_log::serve`], shared with the ESP32-C3 image) never
//! ends, and a port fault (none can occur on this UART) or an encoding
//! fault only skips to the next poll; its defmt lines go to the host.

use emergent_firmware::agent::{Agent, CounterMeter, defmt_log};
use emergent_firmware::wire::Capabilities;

use crate::low_level::{take_organism, take_snapshot_buffer};
use crate::uart::Uart;

/// The free-running counters as `(cycles, instructions)`, low 32 bits:
/// the meter takes wrapping deltas, so the high halves are not needed.
fn counters() -> (u32, u32) {
    (
        riscv::register::mcycle::read() as u32,
        riscv::register::minstret::read() as u32,
    )
}

/// Announces the board and serves the link forever.
pub fn serve() -> ! {
    let (Some(organism), Some(snapshot)) = (take_organism(), take_snapshot_buffer()) else {
        crate::power_off()
    };
    let mut uart = Uart::new();
    let mut meter = CounterMeter::new(
        counters,
        Capabilities::CYCLE_COUNT.union(Capabilities::INSTRUCTION_COUNT),
    );
    let mut agent = Agent::new(organism, snapshot);
    defmt_log::serve(&mut agent, &mut uart, &mut meter)
}
