//! The target side: entry point, the organism's static, and the one marked
//! low-level spot (the UART and test-device register writes and the
//! static's single borrow).

use core::fmt::Write;
use emergent_firmware::board::couplings::reference_config;
use emergent_firmware::board::reference::{ACTUATORS, SENSORS};
use emergent_firmware::frame::SensorFrame;
use emergent_firmware::organism::Organism;
use panic_halt as _;

/// Ticks of the synthetic life.
const TICKS: u32 = 2000;

type Body = Organism<SENSORS, ACTUATORS, 1024>;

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
    match reference_config::<SENSORS, ACTUATORS>(1) {
        Ok(cfg) if organism.configure(&cfg).is_ok() => {
            let mut checksum: i32 = 0;
            for t in 0..TICKS {
                let mut frame = SensorFrame::zeroed(t);
                for (i, c) in frame.counts.iter_mut().enumerate() {
                    *c = ((t as i32 * (7 + i as i32)) % 1000) as i16;
                }
                let action = organism.tick(&frame);
                for c in action.counts {
                    checksum = checksum.wrapping_mul(31).wrapping_add(i32::from(c));
                }
            }
            let _ = writeln!(
                out,
                "emergent-qemu: {TICKS} ticks, action checksum {checksum:08x}"
            );
        }
        _ => {
            let _ = writeln!(
                out,
                "emergent-qemu: the reference configuration was refused"
            );
        }
    }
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
