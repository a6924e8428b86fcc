# A sweep as a CI matrix: copy to .github/workflows/sweep.yml. Each matrix
# job runs one shard and uploads its rows; the merge job downloads them all
# and publishes the table and report as an artifact.
name: sweep
on:
  workflow_dispatch:
    inputs:
      sweep: { description: sweep file, default: sweeps/emergence.toml }
env:
  SHARDS: 8
jobs:
  shard:
    runs-on: ubuntu-latest
    timeout-minutes: 360
    strategy:
      fail-fast: false
      matrix:
        index: [1, 2, 3, 4, 5, 6, 7, 8]   # 1..=SHARDS
    steps:
      - uses: actions/checkout@v4
      - uses: Swatinem/rust-cache@v2
      - run: cargo build --release -p emergent-hil --bin rig
      - run: >
          target/release/rig sweep ${{ inputs.sweep }}
          --out out/shard-${{ matrix.index }}
          --shard ${{ matrix.index }}/${{ env.SHARDS }} --quiet
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.index }}
          path: out/shard-${{ matrix.index }}/rows
  merge:
    needs: shard
    if: always()
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: Swatinem/rust-cache@v2
      - run: cargo build --release -p emergent-hil --bin rig
      - uses: actions/download-artifact@v4
        with: { path: shards }
      # Each artifact holds one shard's rows/; give each its sweep folder.
      - run: for d in shards/*; do mkdir -p "out/$(basename "$d")" && mv "$d" "out/$(basename "$d")/rows"; done
      - run: target/release/rig merge out/shard-* --out report
      - uses: actions/upload-artifact@v4
        with: { name: sweep-report, path: report }
