//! The three-day soak: one organism lives 72 simulated hours of the
//! emergence table's room (six-hour runs, its life carried from each to the
//! next through the life-state file, and through flash inside each run at
//! every snapshot and brownout), and nothing grows:
//! - the rig's heap: bytes still allocated after each run (a counting
//!   global allocator) and resident memory (`/proc/self/statm`), flat after
//!   the first run;
//! - the organism's work per tick: its life after each run, restored into
//!   the RV32 image in QEMU, ticks 200 frames, counted in retired
//!   instructions, within 10 % of the first run's and under the gate;
//! - its memory: within capacity (the life restores).
//!
//! It takes about a quarter of an hour, so it is ignored by the test
//! command; run it with
//! `cargo test --release -p emergent-hil --test soak -- --ignored --nocapture`
//! (the QEMU image built first, as for `qemu_board`); `RIG_SOAK_HOURS`
//! shortens it (a multiple of six).

use std::alloc::System;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use emergent_firmware::frame::SensorFrame;
use emergent_hil::backend::native_link;
use emergent_hil::body_adapter::{ACTUATORS, SENSORS};
use emergent_hil::link::Link;
use emergent_hil::link::qemu::QemuLink;
use emergent_hil::link::serial::SerialOptions;
use emergent_hil::lockstep::{self, Outputs, RunOptions, Watch};
use emergent_hil::progress::Progress;
use emergent_hil::scenario::Scenario;
use emergent_hil::sweep::plan::set_path;
use emergent_properties::restless_frame;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

mod common;

#[global_allocator]
static HEAP: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Six-hour runs: twelve make three days.
const RUN_S: f64 = 6.0 * 3600.0;
const DEFAULT_HOURS: u32 = 72;
/// Largest instructions a tick may take on the board (the RV32 gate).
const GATE_INSTRUCTIONS: u32 = 50_000;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// first-life's room as the emergence table runs it, run `k` of the soak.
fn segment(k: u32) -> Scenario {
    let path = root().join("scenarios/first-life.toml");
    let text = std::fs::read_to_string(&path).expect("first-life.toml");
    let mut table: toml::Table = text.parse().expect("TOML");
    for (key, value) in [
        ("run.duration_s", RUN_S.into()),
        ("run.seed", i64::from(6 + k).into()),
        ("world.power.capacity_ah", 0.25.into()),
        ("world.power.initial_soc", 0.6.into()),
    ] {
        set_path(&mut table, key, &value).expect("a scenario key");
    }
    table.insert("expectations".into(), toml::Value::Array(Vec::new()));
    Scenario::parse(&toml::to_string(&table).expect("writes"), "soak").expect("the soak scenario")
}

/// Resident memory of this process, bytes.
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

/// Worst and median retired instructions of 200 ticks of `life` in QEMU.
fn board_cost(image: &Path, scenario: &Scenario, life: &Path) -> (u32, u32) {
    let config = scenario.config::<SENSORS, ACTUATORS>().expect("config");
    let mut board = QemuLink::start(image, SerialOptions::default()).expect("QEMU boots");
    board.configure(&config).expect("configures");
    board
        .restore_life(&std::fs::read(life).expect("life"))
        .expect("the life restores on the board");
    let mut costs: Vec<u32> = (0..200)
        .map(|t| {
            let frame: SensorFrame<SENSORS> = restless_frame(&config, t);
            let answer = board.tick(&frame).expect("a board tick");
            answer.action.cost.instructions
        })
        .collect();
    costs.sort_unstable();
    (costs[costs.len() - 1], costs[costs.len() / 2])
}

#[test]
#[ignore = "a quarter of an hour: cargo test --release -p emergent-hil --test soak -- --ignored"]
fn three_days_of_life_grow_neither_the_heap_nor_the_work_per_tick() {
    let image =
        common::image_or_skip("three_days_of_life_grow_neither_the_heap_nor_the_work_per_tick");
    let dir = std::env::temp_dir().join(format!("emergent-soak-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let life = dir.join("life.bin");
    let mut err = std::io::stderr();
    let _ = writeln!(
        err,
        "| run | hours lived | wall (s) | real time × | heap held after (bytes) | allocations in the run | resident after the run / after QEMU (MiB) | brownouts | RV32 instructions worst / median |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut held = Vec::new();
    let mut resident = Vec::new();
    let mut costs = Vec::new();
    let hours = std::env::var("RIG_SOAK_HOURS")
        .ok()
        .and_then(|h| h.parse::<u32>().ok())
        .unwrap_or(DEFAULT_HOURS);
    for k in 0..(hours / 6).max(1) {
        let scenario = segment(k);
        let region = Region::new(HEAP);
        let wall = Instant::now();
        let mut link = native_link(&scenario).expect("native link");
        let outcome = lockstep::run(
            &scenario,
            &mut *link,
            &RunOptions {
                out_dir: dir.join(format!("{k}")),
                outputs: Outputs::SummaryOnly,
                life: Some(life.clone()),
                progress: Progress::Hidden,
                backend: "native".into(),
                watch: Watch::default(),
            },
        )
        .expect("a soak run");
        drop(link);
        let wall_s = wall.elapsed().as_secs_f64();
        let stats = region.change();
        let held_now = HEAP.stats().bytes_allocated as i64 - HEAP.stats().bytes_deallocated as i64;
        held.push(held_now);
        let resident_after_run = resident_bytes();
        resident.push(resident_after_run);
        let cost = image.as_deref().map(|i| board_cost(i, &scenario, &life));
        if let Some(c) = cost {
            costs.push(c);
        }
        let _ = writeln!(
            err,
            "| {} | {:.0} | {wall_s:.0} | {:.0} | {held_now} | {} | {:.1} / {:.1} | {} | {} |",
            k + 1,
            f64::from(k + 1) * RUN_S / 3600.0,
            RUN_S / wall_s,
            stats.allocations,
            resident_after_run as f64 / (1024.0 * 1024.0),
            resident_bytes() as f64 / (1024.0 * 1024.0),
            outcome.summary.brownouts,
            cost.map_or("(no QEMU)".into(), |(w, m)| format!("{w} / {m}")),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    // Flat after the first run: what the first run left held is the
    // ceiling (caches warmed, the life file's buffers), within 64 KiB.
    let ceiling = held[0] + 64 * 1024;
    assert!(
        held.iter().all(|h| *h <= ceiling),
        "heap held after each run grows: {held:?}"
    );
    let rss_ceiling = resident[0] + 16 * 1024 * 1024;
    assert!(
        resident.iter().all(|r| *r <= rss_ceiling),
        "resident memory grows: {resident:?}"
    );
    if let Some(&(first_worst, first_median)) = costs.first() {
        for (k, (worst, median)) in costs.iter().enumerate() {
            assert!(
                *worst <= GATE_INSTRUCTIONS,
                "run {}: {worst} instructions",
                k + 1
            );
            assert!(
                f64::from(*median) <= 1.10 * f64::from(first_median)
                    && f64::from(*worst) <= 1.10 * f64::from(first_worst),
                "run {}: {worst} / {median} instructions against the first run's {first_worst} / {first_median}",
                k + 1
            );
        }
    }
}
