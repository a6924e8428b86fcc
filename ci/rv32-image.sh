#!/usr/bin/env bash
# Links the bare-metal RV32 images (no global allocator): the board
# (`emergent-qemu`, the lockstep agent on the UART, which `rig run --backend
# qemu` and hil/tests/qemu_board.rs boot) and the synthetic life
# (`emergent-qemu-life`). Prints the board's size and the organism's static,
# runs the synthetic life in QEMU `virt`, and checks that the host lives the
# same life bit for bit.
set -euo pipefail

cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf
dir="${CARGO_TARGET_DIR:-target}/riscv32imc-unknown-none-elf/release"
board="$dir/emergent-qemu"
life="$dir/emergent-qemu-life"

echo "::: RV32 board image size"
riscv64-unknown-elf-size "$board"
echo "::: organism static and snapshot buffer on RV32 (address, bytes)"
riscv64-unknown-elf-nm -S -C "$board" | grep -E 'ORGANISM$|SNAPSHOT$'

for elf in "$board" "$life"; do
  if riscv64-unknown-elf-nm -C "$elf" | grep -qi '__rust_alloc\|__rg_alloc'; then
    echo "$elf links an allocator" >&2
    exit 1
  fi
done

echo "::: RV32 synthetic life in QEMU virt"
out=$(timeout 120 qemu-system-riscv32 -machine virt -nographic -bios none -kernel "$life" \
  -icount shift=0 -monitor none -serial stdio)
echo "$out"
echo "$out" | grep -q "emergent-qemu: 2000 ticks, action checksum" || { echo "the image did not report its run" >&2; exit 1; }

echo "::: the same life on the host"
host=$(cargo run -q -p emergent-qemu --bin emergent-qemu-life --release)
echo "$host"
[ "$(echo "$out" | tr -d '\r')" = "$host" ] || { echo "RV32 and host actions differ" >&2; exit 1; }
