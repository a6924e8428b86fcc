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

use emergent_firmware::agent::{Agent, CounterMeter, defmt_log};
use emergent_firmware::wire::Capabilities;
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
    // The loop shared with the QEMU image: its defmt lines, an answer that
    // did not encode among them, go to the host.
    defmt_log::serve(&mut agent, &mut port, &mut meter)
}
