//! # emergent-qemu
//!
//! A bare-metal RV32IMC image of the organism for QEMU `virt`. Today it
//! proves that the firmware core links for the target with no global
//! allocator: the organism lives in a `static`, is configured with the
//! reference body in place, ticks over a synthetic sensor stream, and
//! reports a checksum of its actions on the `virt` UART.
//!
//! It must not know the twin or the rig. Host builds compile to an empty
//! stub so the workspace builds, lints and tests on any machine.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
mod bare_metal;

#[cfg(not(target_os = "none"))]
fn main() {}
