#!/usr/bin/env bash
# Links the bare-metal RV32 organism image (no global allocator), prints its
# size and the organism's static, runs it in QEMU `virt`, and checks that
# the host lives the same life bit for bit.
set -euo pipefail

cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf
elf=target/riscv32imc-unknown-none-elf/release/emergent-qemu

echo "::: RV32 image size"
riscv64-unknown-elf-size "$elf"
echo "::: organism static on RV32 (address, bytes)"
riscv64-unknown-elf-nm -S -C "$elf" | grep ORGANISM

if riscv64-unknown-elf-nm -C "$elf" | grep -qi '__rust_alloc\|__rg_alloc'; then
  echo "the RV32 image links an allocator" >&2
  exit 1
fi

echo "::: RV32 image in QEMU virt"
out=$(timeout 120 qemu-system-riscv32 -machine virt -nographic -bios none -kernel "$elf" \
  -icount shift=0 -monitor none -serial stdio)
echo "$out"
echo "$out" | grep -q "emergent-qemu: 2000 ticks, action checksum" || { echo "the image did not report its run" >&2; exit 1; }

echo "::: the same life on the host"
host=$(cargo run -q -p emergent-qemu --release)
echo "$host"
[ "$(echo "$out" | tr -d '\r')" = "$host" ] || { echo "RV32 and host actions differ" >&2; exit 1; }
