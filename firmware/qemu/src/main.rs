//! # emergent-qemu
//!
//! A bare-metal RV32IMC image of the organism for QEMU `virt`. Today it
//! proves that the firmware core links for the target with no global
//! allocator: the organism lives in a `static`, is configured with the
//! reference body in place, lives a synthetic life, and reports a checksum
//! of its actions on the `virt` UART.
//!
//! The host build lives the same life and prints the same line, so the two
//! can be compared. It must not know the twin or the rig.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

mod synthetic_life;

#[cfg(target_os = "none")]
mod bare_metal;

#[cfg(not(target_os = "none"))]
fn main() {
    let mut organism = Box::new(synthetic_life::Body::new());
    match synthetic_life::live(&mut organism) {
        Some(sum) => println!(
            "emergent-qemu: {} ticks, action checksum {sum:08x}",
            synthetic_life::TICKS
        ),
        None => println!("emergent-qemu: the reference configuration was refused"),
    }
}
