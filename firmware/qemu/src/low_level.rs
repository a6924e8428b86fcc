//! The one marked low-level module: every `unsafe` block of the image.
//! It holds the `virt` machine's MMIO (the 16550 UART's eight byte
//! registers and the sifive_test exit device) and the single borrows of
//! the image's `static`s.
//!
//! What it must not know: the 16550's protocol (see [`crate::uart`]), the
//! organism's behaviour, the link.
//!
//! Invariants: every function here is safe to call from anywhere. Register
//! access is limited to the UART's register window, which has side effects
//! but no memory effects; each `static` is handed out at most once (the
//! image runs on one hart with interrupts off, so a plain flag suffices and
//! no atomics are needed, which RV32IMC lacks).

#![allow(unsafe_code)]

use emergent_firmware::life_state;

use crate::synthetic_life::{Body, CAPACITY};
use emergent_firmware::board::reference::{ACTUATORS, SENSORS};

/// Base of the `virt` machine's 16550 UART.
const UART_BASE: usize = 0x1000_0000;
/// Byte registers of a 16550.
const UART_REGISTERS: u8 = 8;
/// The `virt` machine's sifive_test device.
const TEST_DEVICE: usize = 0x10_0000;
/// Written to the test device: QEMU exits with status 0.
const TEST_PASS: u32 = 0x5555;

/// Bytes of the snapshot buffer: one whole life-state blob of the image's
/// organism.
pub const SNAPSHOT_LEN: usize = life_state::max_blob_len(SENSORS, ACTUATORS, CAPACITY);

/// The organism, placed by the linker: never moved through the stack.
static mut ORGANISM: Body = Body::new();
static mut ORGANISM_TAKEN: bool = false;

/// The agent's snapshot buffer.
static mut SNAPSHOT: [u8; SNAPSHOT_LEN] = [0; SNAPSHOT_LEN];
static mut SNAPSHOT_TAKEN: bool = false;

/// Reads UART register `offset` (0..8); an offset past the window reads 0.
pub fn uart_read(offset: u8) -> u8 {
    if offset >= UART_REGISTERS {
        return 0;
    }
    // SAFETY: UART_BASE..UART_BASE+8 is the 16550's byte-wide register
    // window on QEMU `virt`, always mapped; a volatile byte load there
    // touches no Rust-visible memory.
    unsafe { core::ptr::read_volatile((UART_BASE + usize::from(offset)) as *const u8) }
}

/// Writes UART register `offset` (0..8); an offset past the window is
/// ignored.
pub fn uart_write(offset: u8, value: u8) {
    if offset >= UART_REGISTERS {
        return;
    }
    // SAFETY: as in `uart_read`: a volatile byte store into the 16550's
    // register window, which aliases no Rust-visible memory.
    unsafe { core::ptr::write_volatile((UART_BASE + usize::from(offset)) as *mut u8, value) }
}

/// The organism, once; `None` on any later call.
pub fn take_organism() -> Option<&'static mut Body> {
    // SAFETY: one hart, no interrupts: nothing can run between the flag's
    // test and its set, so the `&mut` below is handed out at most once and
    // is the static's only borrow.
    unsafe {
        if ORGANISM_TAKEN {
            return None;
        }
        ORGANISM_TAKEN = true;
        Some(&mut *core::ptr::addr_of_mut!(ORGANISM))
    }
}

/// The snapshot buffer, once; `None` on any later call.
pub fn take_snapshot_buffer() -> Option<&'static mut [u8]> {
    // SAFETY: as in `take_organism`, for the snapshot buffer's flag.
    unsafe {
        if SNAPSHOT_TAKEN {
            return None;
        }
        SNAPSHOT_TAKEN = true;
        Some(&mut *core::ptr::addr_of_mut!(SNAPSHOT))
    }
}

/// Ends the QEMU run with status 0 through the `virt` test device.
pub fn power_off() -> ! {
    // SAFETY: TEST_DEVICE is the sifive_test device on QEMU `virt`; the
    // store asks QEMU to exit and touches no Rust-visible memory.
    unsafe { core::ptr::write_volatile(TEST_DEVICE as *mut u32, TEST_PASS) };
    loop {
        riscv::asm::wfi();
    }
}
