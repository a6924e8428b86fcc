//! The RV32 board image in QEMU, through the rig's QEMU backend: what a tick
//! costs in retired instructions with a full contingency memory and while a
//! snapshot is served, held against a committed baseline and the 100,000
//! instruction budget; and that the same scenario and seed give the same
//! actions and the same state hash on the native and the QEMU backends,
//! while the image's defmt boot line, decoded on the host, lands in the
//! telemetry's events.
//!
//! The image is not built here: ci/check.sh builds it before the tests
//! (`cargo build -p emergent-qemu --release --target
//! riscv32imc-unknown-none-elf`), and the tests look for it under
//! `$CARGO_TARGET_DIR` (or `target/`). Without QEMU or the image the tests
//! say so loudly on stderr and pass; with `RIG_REQUIRE_TOOLS=1` (CI) they
//! fail instead.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::frame::{ActionFrame, SensorFrame};
use emergent_firmware::organism::OrganismConfig;
use emergent_hil::body_adapter::{ACTUATORS, SENSORS};
use emergent_hil::link::native::{CAPACITY, NativeLink};
use emergent_hil::link::qemu::QemuLink;
use emergent_hil::link::serial::SerialOptions;
use emergent_hil::link::{Boot, Link, LinkError, TickAnswer};
use emergent_hil::lockstep::{self, Outputs, RunOptions, Watch};
use emergent_hil::progress::Progress;
use emergent_hil::record::read_recording;
use emergent_hil::scenario::Scenario;
use emergent_hil::signals::{BoardLog, BoardLogLevel, EventKind};
use emergent_properties::restless_frame;

mod common;
use common::image_or_skip;

/// The budget a tick must fit on the real board.
const BUDGET_INSTRUCTIONS: u32 = 100_000;
/// How far a figure may rise above its baseline.
const TOLERANCE: f64 = 0.05;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn median(v: &mut [u32]) -> u32 {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}

/// Reads a `key = integer` line of the baseline file.
fn baseline(text: &str, key: &str) -> u32 {
    let table: toml::Table = text.parse().expect("the baseline file is TOML");
    table
        .get(key)
        .and_then(toml::Value::as_integer)
        .and_then(|v| u32::try_from(v).ok())
        .unwrap_or_else(|| panic!("the baseline file has no integer `{key}`"))
}

#[test]
fn rv32_ticks_fit_the_budget_and_do_not_grow_past_the_baseline() {
    let Some(image) = image_or_skip("rv32_ticks_fit_the_budget_and_do_not_grow_past_the_baseline")
    else {
        return;
    };
    let cfg = reference_config::<SENSORS, ACTUATORS>(9).expect("the reference body configures");
    let mut link = QemuLink::start(&image, SerialOptions::default()).expect("the QEMU board boots");
    link.configure(&cfg)
        .expect("the board takes the configuration");

    // Fill the contingency memory, as the organism bench does, then look
    // at the board's own organism through its life state.
    let mut native = NativeLink::new(u32::MAX).expect("native link");
    native.configure(&cfg).expect("native configure");
    let mut t = 0;
    let started = Instant::now();
    while native.organism().life().memory.occupied() < CAPACITY && t < 200_000 {
        let frame = restless_frame(&cfg, t);
        let board = link.tick(&frame).expect("a QEMU tick");
        let host = native.tick(&frame).expect("a native tick");
        assert_eq!(board.action.counts, host.action.counts, "tick {t}");
        t += 1;
    }
    let fill_s = started.elapsed().as_secs_f64();
    assert_eq!(
        native.organism().life().memory.occupied(),
        CAPACITY,
        "memory filled after {t} ticks"
    );

    let mut full = Vec::new();
    let mut during_snapshot = Vec::new();
    for k in 0..600u32 {
        let frame = restless_frame(&cfg, t + k);
        if k % 20 == 10 {
            // A snapshot get between ticks: the board encodes its whole
            // life into its snapshot buffer and serves it in chunks.
            let blob = link.life_state().expect("the board serves its life");
            assert_eq!(blob, native.life_state().expect("native life"));
            let answer = link.tick(&frame).expect("a QEMU tick");
            during_snapshot.push(answer.action.cost.instructions);
        } else {
            full.push(
                link.tick(&frame)
                    .expect("a QEMU tick")
                    .action
                    .cost
                    .instructions,
            );
        }
        native.tick(&frame).expect("a native tick");
    }
    let worst_full = full.iter().copied().max().unwrap_or(0);
    let median_full = median(&mut full);
    let worst_snap = during_snapshot.iter().copied().max().unwrap_or(0);
    let median_snap = median(&mut during_snapshot);
    let _ = writeln!(
        std::io::stderr(),
        "rv32 instructions per tick, full memory: worst {worst_full}, median {median_full}; \
         right after a snapshot get: worst {worst_snap}, median {median_snap}; \
         {t} fill ticks through QEMU in {fill_s:.1} s ({:.0} lockstep round trips/s)",
        f64::from(t) / fill_s
    );
    assert!(worst_full > 0, "the board reports no instruction counts");
    assert!(
        worst_full.max(worst_snap) <= BUDGET_INSTRUCTIONS,
        "a tick took {} instructions, over the {BUDGET_INSTRUCTIONS} budget",
        worst_full.max(worst_snap)
    );

    let path = root().join("benches/baselines/rv32-instructions.toml");
    let text = std::fs::read_to_string(&path).expect("benches/baselines/rv32-instructions.toml");
    for (key, now) in [
        ("worst_full_memory", worst_full),
        ("median_full_memory", median_full),
        ("worst_during_snapshot", worst_snap),
    ] {
        let base = baseline(&text, key);
        assert!(
            f64::from(now) <= f64::from(base) * (1.0 + TOLERANCE),
            "{key}: {now} instructions, more than 5 % over the baseline {base}; \
             if the cost is intended, update {} in the same change",
            path.display()
        );
        if f64::from(now) < f64::from(base) * (1.0 - TOLERANCE) {
            let _ = writeln!(
                std::io::stderr(),
                "{key}: {now} instructions, more than 5 % under the baseline {base}: lower it in {}",
                path.display()
            );
        }
    }
}

/// A link that remembers every action it returns.
struct Recording<'a> {
    inner: &'a mut dyn Link,
    actions: Vec<ActionFrame<ACTUATORS>>,
}

impl Link for Recording<'_> {
    fn configure(
        &mut self,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Boot, LinkError> {
        self.inner.configure(config)
    }

    fn tick(&mut self, frame: &SensorFrame<SENSORS>) -> Result<TickAnswer, LinkError> {
        let answer = self.inner.tick(frame)?;
        self.actions.push(answer.action);
        Ok(answer)
    }

    fn power_off(&mut self) {
        self.inner.power_off();
    }

    fn power_on(&mut self) -> Result<Boot, LinkError> {
        self.inner.power_on()
    }

    fn life_state(&mut self) -> Result<Vec<u8>, LinkError> {
        self.inner.life_state()
    }

    fn restore_life(&mut self, blob: &[u8]) -> Result<(), LinkError> {
        self.inner.restore_life(blob)
    }

    fn take_board_logs(&mut self) -> Vec<BoardLog> {
        self.inner.take_board_logs()
    }
}

/// The run's actions, its state hash and the board logs in its telemetry.
fn run_recorded(
    scenario: &Scenario,
    link: &mut dyn Link,
    name: &str,
) -> (Vec<[i16; ACTUATORS]>, String, Vec<BoardLog>) {
    let out_dir =
        std::env::temp_dir().join(format!("emergent-qemu-board-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let mut recording = Recording {
        inner: link,
        actions: Vec::new(),
    };
    let outcome = lockstep::run(
        scenario,
        &mut recording,
        &RunOptions {
            out_dir: out_dir.clone(),
            outputs: Outputs::All,
            life: None,
            progress: Progress::Hidden,
            backend: "qemu".into(),
            watch: Watch::default(),
        },
    )
    .expect("the run completes");
    let logs = read_recording(&out_dir.join("telemetry.mcap"))
        .expect("the telemetry reads back")
        .events
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::BoardLog(log) => Some(log),
            _ => None,
        })
        .collect();
    let _ = std::fs::remove_dir_all(&out_dir);
    (
        recording.actions.iter().map(|a| a.counts).collect(),
        outcome.summary.state_hash,
        logs,
    )
}

#[test]
fn native_and_qemu_give_the_same_actions_and_state_hash() {
    let Some(image) = image_or_skip("native_and_qemu_give_the_same_actions_and_state_hash") else {
        return;
    };
    let scenario = Scenario::load(&root().join("scenarios/dock-approach.toml"))
        .expect("dock-approach loads")
        .with_overrides(Some(11), Some(10.0))
        .expect("overrides apply");
    let ticks = scenario.run.snapshot_every_ticks();
    let mut native = NativeLink::new(ticks).expect("native link");
    let (native_actions, native_hash, native_logs) = run_recorded(&scenario, &mut native, "native");
    assert!(native_logs.is_empty(), "{native_logs:?}");
    let mut board = QemuLink::start(
        &image,
        SerialOptions {
            snapshot_every_ticks: ticks,
            ..SerialOptions::default()
        },
    )
    .expect("the QEMU board boots");
    let started = Instant::now();
    let (board_actions, board_hash, board_logs) = run_recorded(&scenario, &mut board, "qemu");
    let _ = writeln!(
        std::io::stderr(),
        "dock-approach, 10 s: {} ticks through QEMU in {:.1} s",
        board_actions.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(!native_actions.is_empty());
    assert_eq!(
        native_actions.len(),
        board_actions.len(),
        "tick counts differ"
    );
    if let Some(i) = (0..native_actions.len()).find(|&i| native_actions[i] != board_actions[i]) {
        panic!(
            "tick {i}: native {:?}, QEMU {:?}",
            native_actions[i], board_actions[i]
        );
    }
    assert_eq!(native_hash, board_hash, "state hashes differ");
    let boot_line = BoardLog {
        level: BoardLogLevel::Info,
        text: format!(
            "board agent up: protocol {}",
            emergent_firmware::wire::PROTOCOL_VERSION
        ),
    };
    assert!(
        board_logs.contains(&boot_line),
        "no decoded boot line among the board's logs: {board_logs:?}"
    );
}
