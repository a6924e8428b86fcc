//! The board image: the firmware agent serving the serial link on the
//! `virt` UART (see the library's docs). `rig run --backend qemu` boots it.
//!
//! The host build only says where the real one is built.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
use panic_halt as _;

#[cfg(target_os = "none")]
#[riscv_rt::entry]
fn main() -> ! {
    emergent_qemu::board::serve()
}

#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!(
        "emergent-qemu is a bare-metal image: cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf"
    );
    std::process::exit(2);
}
