#!/usr/bin/env bash
# The ESP32-C3 board image (esp-hal, its own workspace in firmware/esp32c3):
# its host tests and target lints, proof that the firmware's dependencies
# resolve to the root lockfile's versions, the link, and a flashable image
# from espflash with its size.
set -euo pipefail

manifest=firmware/esp32c3/Cargo.toml
target=riscv32imc-unknown-none-elf

echo "::: ESP32-C3 image: the firmware resolves as in the root workspace"
tree() { cargo tree -q --locked "$@" -p emergent-firmware -e normal --target "$target" --prefix none | sed 's/ (\*)$//' | sort -u; }
# The image builds the firmware with its `defmt` feature; so does this side.
if ! diff <(tree --features defmt) <(tree --manifest-path "$manifest"); then
  echo "firmware/esp32c3/Cargo.lock resolves the firmware's dependencies differently from Cargo.lock;" >&2
  echo "hint: align them with 'cargo update --manifest-path $manifest -p <crate> --precise <root version>'" >&2
  exit 1
fi

echo "::: ESP32-C3 image: format, port tests on the host, lints for host and target"
cargo fmt --manifest-path "$manifest" -- --check
cargo test -q --locked --manifest-path "$manifest"
cargo clippy -q --locked --manifest-path "$manifest" --all-targets -- -D warnings
cargo clippy -q --locked --manifest-path "$manifest" --release --target "$target" -- -D warnings

echo "::: ESP32-C3 image: link"
cargo build --locked --manifest-path "$manifest" --release --target "$target"
dir=${CARGO_TARGET_DIR:-firmware/esp32c3/target}
elf=$dir/$target/release/emergent-esp32c3
riscv64-unknown-elf-size -A "$elf" | grep -E '^\.(text|rodata|data|bss) '
riscv64-unknown-elf-nm -S -C "$elf" | grep -E 'low_level::(ORGANISM|SNAPSHOT)$'

echo "::: ESP32-C3 image: espflash save-image"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
espflash save-image --chip esp32c3 "$elf" "$out/emergent-esp32c3.bin"
echo "ESP32-C3 app image: $(stat -c %s "$out/emergent-esp32c3.bin") bytes"
