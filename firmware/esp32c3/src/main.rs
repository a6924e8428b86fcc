//! # emergent-esp32c3
//!
//! The organism's board agent on an ESP32-C3: the firmware's lockstep
//! [`emergent_firmware::agent::Agent`] serving the serial link over the
//! chip's USB-Serial-JTAG controller, with each organism tick costed by the
//! C3's performance counter.
//!
//! USB-Serial-JTAG rather than UART0: on most C3 boards (DevKitM-1 rev. 1+,
//! ESP32-C3-Zero, XIAO, Super Mini) the USB connector is wired to the
//! chip's own USB pins, so the rig needs no USB-UART adapter and the port
//! that flashes the board is the port that runs it (`/dev/ttyACM*` on
//! Linux). The controller's CDC-ACM ignores baud rates and line coding.
//!
//! Layout: [`port`] adapts the driver to embedded-io 0.7 `Read + ReadReady
//! + Write` (esp-hal 1.2 has `Read` and `Write` for it, not `ReadReady`);
//! `board` is the entry point; `low_level` is the one marked module with
//! `unsafe` (the counter CSRs and the single borrows of the `static`s).
//!
//! What it must not know: the organism's behaviour, the host, the twin.
//! The host build is an empty stub so the crate and its port tests build
//! anywhere; only the bare-metal build links esp-hal.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

// The host build only tests the port; the board uses it.
#[cfg_attr(not(target_os = "none"), allow(dead_code))]
mod port;

#[cfg(target_os = "none")]
mod board;
#[cfg(target_os = "none")]
mod low_level;

/// The host build: nothing to run; the image is built for
/// `riscv32imc-unknown-none-elf` (see `ci/esp32c3-image.sh`).
#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!(
        "emergent-esp32c3 runs on the board: build it with \
         --target riscv32imc-unknown-none-elf and flash it with `rig flash --chip esp32c3`"
    );
}
