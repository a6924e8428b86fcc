//! A minimal driver for the 16550 UART of QEMU `virt`: 8N1, FIFOs on,
//! polled, no interrupts. Its own methods are the API; the embedded-io and
//! `core::fmt` impls in [`io`] only forward to them.
//!
//! What it must not know: frames, the agent, the address of the registers
//! (the low-level module owns the MMIO).
//!
//! Invariants: [`Uart::try_read_byte`] and [`Uart::data_ready`] never wait;
//! [`Uart::write_byte`] waits only for the transmitter to take the byte.
//! Nothing here is `unsafe`.

pub mod io;

use crate::low_level::{uart_read, uart_write};

/// Receive buffer / transmit holding register.
const RBR_THR: u8 = 0;
/// Interrupt enable.
const IER: u8 = 1;
/// FIFO control (write).
const FCR: u8 = 2;
/// Line control.
const LCR: u8 = 3;
/// Line status.
const LSR: u8 = 5;

/// LSR: a received byte is waiting.
const LSR_DATA_READY: u8 = 1 << 0;
/// LSR: the transmit holding register can take a byte.
const LSR_THR_EMPTY: u8 = 1 << 5;

/// FCR: enable the FIFOs and clear both.
const FCR_ENABLE_AND_CLEAR: u8 = 0b0000_0111;
/// LCR: 8 data bits, no parity, 1 stop bit, divisor latch off.
const LCR_8N1: u8 = 0b0000_0011;

/// The `virt` machine's UART. QEMU ignores the baud divisor, so none is
/// programmed: the emulated line runs as fast as the chardev drains it.
pub struct Uart {
    _owned: (),
}

impl Uart {
    /// Takes the UART and sets it to 8N1 with FIFOs, interrupts off.
    pub fn new() -> Self {
        uart_write(IER, 0);
        uart_write(LCR, LCR_8N1);
        uart_write(FCR, FCR_ENABLE_AND_CLEAR);
        Self { _owned: () }
    }

    /// Whether a received byte is waiting.
    pub fn data_ready(&self) -> bool {
        uart_read(LSR) & LSR_DATA_READY != 0
    }

    /// The next received byte, if one is waiting.
    pub fn try_read_byte(&mut self) -> Option<u8> {
        self.data_ready().then(|| uart_read(RBR_THR))
    }

    /// Sends `byte`, waiting for room in the transmitter first.
    pub fn write_byte(&mut self, byte: u8) {
        while uart_read(LSR) & LSR_THR_EMPTY == 0 {
            core::hint::spin_loop();
        }
        uart_write(RBR_THR, byte);
    }
}

impl Default for Uart {
    fn default() -> Self {
        Self::new()
    }
}
