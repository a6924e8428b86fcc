//! What the tests that boot the RV32 board image in QEMU share.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use emergent_hil::link::qemu;

/// The image, or `None` after saying loudly why the test is skipped (a
/// panic instead when `RIG_REQUIRE_TOOLS=1`).
pub fn image_or_skip(test: &str) -> Option<PathBuf> {
    let require = std::env::var_os("RIG_REQUIRE_TOOLS").is_some_and(|v| v == "1");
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
    assert!(!require, "{test}: {missing} (RIG_REQUIRE_TOOLS=1)");
    let _ = writeln!(
        std::io::stderr(),
        "\n!!! SKIPPED {test}: {missing}\n!!! set RIG_REQUIRE_TOOLS=1 to make this a failure\n"
    );
    None
}
