#!/usr/bin/env bash
# Installs what the checks need on a fresh Debian machine with rustup.
set -euo pipefail

rustup component add rustfmt clippy
rustup target add riscv32imc-unknown-none-elf

need=()
command -v riscv64-unknown-elf-size >/dev/null || need+=(binutils-riscv64-unknown-elf)
command -v qemu-system-riscv32 >/dev/null || need+=(qemu-system-misc)
command -v socat >/dev/null || need+=(socat)
# A one-node Slurm cluster for ci/sweep/slurm-test.sh, without the dozens
# of plugins Slurm recommends.
lean=()
command -v sbatch >/dev/null && command -v slurmctld >/dev/null && command -v slurmd >/dev/null || lean+=(slurm-wlm)
command -v munged >/dev/null || lean+=(munge)
# Headless Chromium for hil/tests/report_in_browser.rs, without what it
# recommends for a desktop (the setuid sandbox, which the test turns off,
# Mesa, UPower, a notification daemon).
command -v chromium >/dev/null || lean+=(chromium)
if [ $((${#need[@]} + ${#lean[@]})) -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  [ ${#need[@]} -eq 0 ] || apt-get install -y -qq "${need[@]}"
  [ ${#lean[@]} -eq 0 ] || apt-get install -y -qq --no-install-recommends "${lean[@]}"
fi
# The lean Chromium must still load a page headless, as the test runs it.
dom=$(chromium --headless --no-sandbox --disable-gpu --user-data-dir="$(mktemp -d)" \
  --dump-dom 'data:text/html,<p>headless-ok</p>' 2>/dev/null) || true
[[ $dom == *headless-ok* ]] || { echo "ci/install.sh: chromium does not run headless" >&2; exit 1; }

# espflash turns the ESP32-C3 ELF into a flashable image (ci/esp32c3-image.sh)
# and flashes boards (`rig flash`). Pinned to the release of esp-hal 1.2's
# era; serial support without libudev (serialport's default off), so no
# libudev-dev is needed. Skipped when the pinned version is present.
espflash_version=4.7.0
if [ "$(espflash --version 2>/dev/null)" != "espflash $espflash_version" ]; then
  cargo install espflash --version "$espflash_version" --locked --no-default-features --features cli
fi
