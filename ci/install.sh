#!/usr/bin/env bash
# Installs what the checks need on a fresh Debian machine with rustup.
set -euo pipefail

rustup component add rustfmt clippy
rustup target add riscv32imc-unknown-none-elf

need=()
command -v riscv64-unknown-elf-size >/dev/null || need+=(binutils-riscv64-unknown-elf)
command -v qemu-system-riscv32 >/dev/null || need+=(qemu-system-misc)
command -v socat >/dev/null || need+=(socat)
if [ ${#need[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need[@]}"
fi
