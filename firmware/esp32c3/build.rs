//! Hands the linker esp-hal's `linkall.x` (memory map, ROM symbols, the
//! runtime's sections) and defmt's `defmt.x` (the log strings' table), for
//! the bare-metal target only: the host build of this crate is a stub and
//! links normally.

use std::env;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    println!("cargo:rustc-link-arg-bins=-Tlinkall.x");
    println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
}
