//! What the tests that need an external tool share: the tool's absence
//! skips them loudly, or fails them under `RIG_REQUIRE_TOOLS=1` (as CI
//! runs); and the RV32 board image that the QEMU tests boot.

// Each test crate uses only some of these.
#![allow(dead_code)]

use std::io::Write as _;
use std::path::{Path, PathBuf};

use emergent_hil::link::qemu;

/// The image, or `None` after saying loudly why the test is skipped (a
/// panic instead when `RIG_REQUIRE_TOOLS=1`).
pub fn image_or_skip(test: &str) -> Option<PathBuf> {
    // Tests run in the package folder, so `target/` would be looked up
    // there; the test's own target folder is the parent of its tmp folder.
    let target_dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("the target tmp folder has a parent");
    let image = target_dir.join(qemu::IMAGE_IN_TARGET_DIR);
    let missing = if !qemu::qemu_installed() {
        format!(
            "{} is not installed (apt-get install {})",
            qemu::QEMU,
            qemu::QEMU_PACKAGE
        )
    } else if !image.is_file() {
        format!(
            "no board image at {}; build it with `cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf`",
            image.display()
        )
    } else {
        return Some(image);
    };
    skip(test, &missing);
    None
}

/// Says loudly on stderr (not captured by the test harness) that `test`
/// is skipped because of `missing`; panics instead when
/// `RIG_REQUIRE_TOOLS=1`, so CI cannot pass by skipping.
pub fn skip(test: &str, missing: &str) {
    let require = std::env::var_os("RIG_REQUIRE_TOOLS").is_some_and(|v| v == "1");
    assert!(!require, "{test}: {missing} (RIG_REQUIRE_TOOLS=1)");
    let _ = writeln!(
        std::io::stderr(),
        "\n!!! SKIPPED {test}: {missing}\n!!! set RIG_REQUIRE_TOOLS=1 to make this a failure\n"
    );
}
