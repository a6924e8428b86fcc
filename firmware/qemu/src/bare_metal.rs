//! The target side: entry point, the organism's static, and the one marked
//! low-level spot (the UART and test-device register writes and the
//! static's single borrow).

use core::fmt::Write;
use panic_halt as _;

use crate::synthetic_life::{self, Body, TICKS};

/// The organism, placed by the linker: never moved through the stack.
static mut ORGANISM: Body = Body::new();

/// The `virt` machine's 16550 UART transmit register.
struct Uart;

impl Write for Uart {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for b in s.bytes() {
            // SAFETY: 0x1000_0000 is the UART THR on QEMU `virt`; a byte
            // store is the whole protocol for an emulated 16550.
            #[allow(unsafe_code)]
            unsafe {
                core::ptr::write_volatile(0x1000_0000 as *mut u8, b)
            };
        }
        Ok(())
    }
}

#[riscv_rt::entry]
fn main() -> ! {
    // SAFETY: `main` runs once, on one hart, before anything else could
    // reach the static; this is its only borrow.
    #[allow(unsafe_code)]
    let organism: &mut Body = unsafe { &mut *core::ptr::addr_of_mut!(ORGANISM) };
    let mut out = Uart;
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
    power_off()
}

/// Ends the QEMU run through the `virt` machine's test device.
fn power_off() -> ! {
    // SAFETY: 0x10_0000 is the sifive_test device on QEMU `virt`; writing
    // 0x5555 asks QEMU to exit with status 0.
    #[allow(unsafe_code)]
    unsafe {
        core::ptr::write_volatile(0x10_0000 as *mut u32, 0x5555)
    };
    loop {
        riscv::asm::wfi();
    }
}
