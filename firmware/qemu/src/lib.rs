//! # emergent-qemu
//!
//! The organism's board image for QEMU `virt` (RV32IMC, bare metal, no
//! allocator), in two binaries:
//! - `emergent-qemu`, the board: the firmware's lockstep [`Agent`] serving
//!   the serial link on the `virt` 16550 UART forever, with a tick cost
//!   meter over `mcycle`/`minstret`. Under `qemu -icount shift=0` the
//!   instruction count of a tick is deterministic, so the rig can hold it
//!   against a baseline.
//! - `emergent-qemu-life`, the synthetic life: the reference body lives
//!   [`synthetic_life::TICKS`] ticks and prints a checksum of its actions;
//!   its host build prints the same line, so CI proves the core is
//!   bit-identical across targets.
//!
//! What it must not know: the twin, the rig, the host end of the link.
//!
//! Invariants: all `unsafe` (MMIO, the statics' single borrows) lives in
//! the target-only `low_level` module; the organism and the snapshot buffer
//! live in `static`s and never move through the stack.
//!
//! [`Agent`]: emergent_firmware::agent::Agent
#![no_std]

pub mod synthetic_life;

#[cfg(target_os = "none")]
pub mod board;
#[cfg(target_os = "none")]
mod low_level;
#[cfg(target_os = "none")]
pub mod uart;

#[cfg(target_os = "none")]
pub use low_level::{power_off, take_organism};
