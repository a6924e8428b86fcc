//! The synthetic life: the reference body, seed 1, lives
//! [`emergent_qemu::synthetic_life::TICKS`] ticks and prints a checksum of
//! its actions on the `virt` UART, then powers QEMU off. The host build
//! lives the same life and prints the same line, so CI can compare them.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

use emergent_qemu::synthetic_life::{self, TICKS};

#[cfg(target_os = "none")]
use panic_halt as _;

/// The report line, the same on both targets.
fn report(out: &mut impl core::fmt::Write, organism: &mut synthetic_life::Body) {
    let _ = match synthetic_life::live(organism) {
        Some(sum) => writeln!(
            out,
            "emergent-qemu: {TICKS} ticks, action checksum {sum:08x}"
        ),
        None => writeln!(
            out,
            "emergent-qemu: the reference configuration was refused"
        ),
    };
}

#[cfg(target_os = "none")]
#[riscv_rt::entry]
fn main() -> ! {
    if let Some(organism) = emergent_qemu::take_organism() {
        report(&mut emergent_qemu::uart::Uart::new(), organism);
    }
    emergent_qemu::power_off()
}

#[cfg(not(target_os = "none"))]
fn main() {
    let mut organism = Box::new(synthetic_life::Body::new());
    let mut line = String::new();
    report(&mut line, &mut organism);
    print!("{line}");
}
