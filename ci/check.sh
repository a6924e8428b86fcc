#!/usr/bin/env bash
# Formatting, lints, the README's test command, and the bare-metal images.
set -euo pipefail

echo "::: fmt"
cargo fmt --all -- --check

echo "::: clippy"
cargo clippy --workspace --all-targets -- -D warnings

echo "::: the rig without its live view (the \`live\` feature off still builds)"
cargo clippy -p emergent-hil --no-default-features --all-targets -- -D warnings

echo "::: API docs (broken links and stale argument names are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

echo "::: the RV32 board image, which hil/tests/qemu_board.rs boots in QEMU"
cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf

echo "::: tests (the README's test command, with every external tool required)"
RIG_REQUIRE_TOOLS=1 cargo test --workspace --release

echo "::: ci/sweep/slurm.sh on a one-node Slurm cluster (with the rig the tests built)"
RIG_REQUIRE_TOOLS=1 RIG=target/release/rig ci/sweep/slurm-test.sh

echo "::: firmware for the ESP32-C3 target (no std may leak in)"
cargo build -p emergent-firmware -p emergent-station --release --target riscv32imc-unknown-none-elf

ci/rv32-image.sh

ci/esp32c3-image.sh
