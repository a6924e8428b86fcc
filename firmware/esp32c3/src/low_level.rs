//! The one marked low-level module: every `unsafe` of the image. It holds
//! the ESP32-C3's performance-counter CSRs and the single borrows of the
//! image's `static`s.
//!
//! The counter. The C3's core (an Espressif RV32IMC) has no standard
//! `mcycle`/`minstret` (reading them traps); the ESP32-C3 Technical
//! Reference Manual, chapter "ESP-RISC-V CPU", section "Performance
//! Counter", documents one 32-bit machine-mode counter instead:
//! - `mpcer` (CSR 0x7E0), event select: bit 0 counts clock cycles, bit 1
//!   retired instructions (further bits count hazards, loads, stores,
//!   jumps, branches and compressed instructions); the counter advances
//!   when any selected event happens, so selecting both would count their
//!   sum, not either;
//! - `mpcmr` (CSR 0x7E1), mode: bit 0 enables counting, bit 1 makes the
//!   count saturate rather than wrap;
//! - `mpccr` (CSR 0x7E2), the count, readable and writable.
//!
//! With one counter the image measures cycles (the figure the host's
//! budgets are in) and reports instructions as 0; the hello says so with
//! `CYCLE_COUNT` alone. It selects cycles and wrapping explicitly rather
//! than trusting the bootloader's setting (ESP-IDF's startup writes the
//! same values), because the agent's `CounterMeter` takes wrapping deltas
//! and a saturated count would freeze them. esp-hal's RNG reads `mpccr` as
//! a cycle count too, so selecting cycles keeps its timing as designed.
//!
//! What it must not know: the agent, the organism's behaviour, esp-hal.
//!
//! Invariants: every function here is safe to call from anywhere; the CSR
//! accesses touch no memory; each `static` is handed out at most once
//! (only `main` calls [`take_statics`], and no interrupt handler touches
//! them).

#![allow(unsafe_code)]

use emergent_firmware::board::reference::{ACTUATORS, SENSORS};
use emergent_firmware::life_state;
use emergent_firmware::organism::Organism;

/// Capacity of the image's organism: the firmware's default, as in the QEMU
/// image and the rig's native build.
pub const CAPACITY: usize = emergent_firmware::organism::DEFAULT_CAPACITY;

/// The image's organism.
pub type Body = Organism<SENSORS, ACTUATORS, CAPACITY>;

/// Bytes of the snapshot buffer: one whole life-state blob of [`Body`].
pub const SNAPSHOT_LEN: usize = life_state::max_blob_len(SENSORS, ACTUATORS, CAPACITY);

/// `mpcer` value: count clock cycles only.
const EVENT_CYCLES: u32 = 1 << 0;
/// `mpcmr` value: counting on, wrapping (saturation bit clear).
const MODE_COUNT_WRAPPING: u32 = 1 << 0;

/// The organism, placed by the linker: never moved through the stack.
static mut ORGANISM: Body = Body::new();
/// The agent's snapshot buffer.
static mut SNAPSHOT: [u8; SNAPSHOT_LEN] = [0; SNAPSHOT_LEN];
/// Whether [`take_statics`] has handed them out.
static mut TAKEN: bool = false;

/// Makes the performance counter count cycles, wrapping.
pub fn count_cycles() {
    // SAFETY: 0x7E0 and 0x7E1 are the C3's machine-mode performance
    // counter event and mode CSRs (TRM, "Performance Counter"); the image
    // runs in machine mode, the writes only configure the counter and
    // touch no memory.
    unsafe {
        core::arch::asm!("csrw 0x7e0, {0}", in(reg) EVENT_CYCLES, options(nomem, nostack));
        core::arch::asm!("csrw 0x7e1, {0}", in(reg) MODE_COUNT_WRAPPING, options(nomem, nostack));
    }
}

/// The performance counter's count (cycles after [`count_cycles`]).
pub fn counter() -> u32 {
    let count: u32;
    // SAFETY: 0x7E2 is the C3's machine-mode performance counter count
    // CSR; reading it has no side effects and touches no memory.
    unsafe {
        core::arch::asm!("csrr {0}, 0x7e2", out(reg) count, options(nomem, nostack));
    }
    count
}

/// The organism and the snapshot buffer, once; `None` on any later call.
pub fn take_statics() -> Option<(&'static mut Body, &'static mut [u8])> {
    // SAFETY: one core, and only `main` calls this (no interrupt handler
    // does): nothing runs between the flag's test and its set, so the
    // `&mut`s below are handed out at most once and are the statics' only
    // borrows.
    unsafe {
        if TAKEN {
            return None;
        }
        TAKEN = true;
        Some((
            &mut *core::ptr::addr_of_mut!(ORGANISM),
            &mut *core::ptr::addr_of_mut!(SNAPSHOT),
        ))
    }
}
