//! The board: brings up the chip, hands the agent its port, organism,
//! snapshot buffer and tick meter, and polls it for ever.
//!
//! What it must not know: the wire protocol (the agent's), the counter's
//! CSRs (`low_level`'s).
//!
//! Bring-up cannot fail at run time: esp-hal's `init` and the
//! USB-Serial-JTAG driver are infallible, and the statics are taken once.
//! A panic (none is expected: the agent and the organism never panic)
//! resets the chip, so the rig sees a fresh hello, as after a brownout,
//! rather than a silent board.

use core::panic::PanicInfo;

use emergent_firmware::agent::{Agent, AgentError, CounterMeter};
use emergent_firmware::wire::{Capabilities, LogLevel};
use esp_hal::Blocking;
use esp_hal::clock::CpuClock;
use esp_hal::system::software_reset;
use esp_hal::usb::usb_serial_jtag::UsbSerialJtag;

use crate::low_level;
use crate::port::{ByteLink, Port};

esp_bootloader_esp_idf::esp_app_desc!();

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    software_reset()
}

/// The C3's USB-Serial-JTAG controller as a [`ByteLink`].
///
/// Its writes wait for the host to take each 64-byte packet, so with no
/// host reading the port the board waits in its next answer; it ticks only
/// on the host's frames anyway.
struct SerialJtag(UsbSerialJtag<'static, Blocking>);

impl ByteLink for SerialJtag {
    fn try_read_byte(&mut self) -> Option<u8> {
        self.0.read_byte().ok()
    }

    fn send(&mut self, bytes: &[u8]) {
        let Ok(()) = self.0.write(bytes);
    }

    fn drain(&mut self) {
        let Ok(()) = self.0.flush_tx();
    }
}

#[esp_hal::main]
fn main() -> ! {
    // 160 MHz: the clock the host's tick budgets assume.
    let peripherals = esp_hal::init(esp_hal::Config::default().with_cpu_clock(CpuClock::max()));
    low_level::count_cycles();
    let mut port = Port::new(SerialJtag(UsbSerialJtag::new(peripherals.USB_DEVICE)));
    let Some((organism, snapshot)) = low_level::take_statics() else {
        // Unreachable: `main` runs once. Resetting is the honest answer.
        software_reset()
    };
    let mut agent = Agent::new(organism, snapshot);
    let mut meter = CounterMeter::new(|| (low_level::counter(), 0), Capabilities::CYCLE_COUNT);
    // A host that opens the port later asks for the hello; this one is for
    // a host already listening (a reset during a run).
    let _ = agent.announce(&mut port, &meter);
    loop {
        match agent.poll(&mut port, &mut meter) {
            Ok(_) => {}
            // The port is infallible and never ends; only an answer too
            // large for the wire gets here. Say so and keep serving.
            Err(AgentError::Encode(_)) => {
                let _ = agent.log(&mut port, LogLevel::Error, "answer did not encode");
            }
            Err(_) => {}
        }
    }
}
