//! Lockstep round trips per second with the twin in the loop: the same
//! `dock-approach` run through the native link and through the serial link
//! over a pseudo-terminal to the firmware's agent in a board emulator (the
//! bench stand-in for a board on a UART), at both twin fidelities,
//! alternated over rounds in one process so a shared machine's load falls
//! on all alike. Summary-only outputs, as a sweep runs.
//!
//! One round trip is one tick: a sensor frame out, an action back. Native
//! over serial says what the line costs; the twin's share is what native
//! itself costs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use emergent_hil::link::board_emu::BoardEmu;
use emergent_hil::link::native::NativeLink;
use emergent_hil::link::serial::{SerialLink, SerialOptions};
use emergent_hil::lockstep::{self, Outputs, RunOptions, Watch};
use emergent_hil::progress::Progress;
use emergent_hil::scenario::Scenario;
use serialport::TTYPort;

/// Simulated seconds a run: 1,200 ticks at dock-approach's 20 Hz.
const DURATION_S: f64 = 60.0;
const ROUNDS: usize = 3;

fn scenario(fidelity: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/dock-approach.toml");
    let text = std::fs::read_to_string(&path).expect("dock-approach reads");
    let text = format!("{text}\n[world.physics]\nfidelity = \"{fidelity}\"\n");
    Scenario::parse(&text, "dock-approach (bench)")
        .and_then(|s| s.with_overrides(None, Some(DURATION_S)))
        .expect("dock-approach parses")
}

fn options(out_dir: PathBuf, backend: &str) -> RunOptions {
    RunOptions {
        out_dir,
        outputs: Outputs::SummaryOnly,
        life: None,
        progress: Progress::Hidden,
        backend: backend.into(),
        watch: Watch::default(),
    }
}

/// Wall time and ticks of one run through `backend` (`native` or `board-emu`).
fn run(scenario: &Scenario, backend: &str, dir: &Path) -> (Duration, u64) {
    let out = dir.join(backend);
    let started = Instant::now();
    let outcome = if backend == "native" {
        let mut link = NativeLink::new(600).expect("native link");
        lockstep::run(scenario, &mut link, &options(out, backend))
    } else {
        let (host, board) = TTYPort::pair().expect("a pseudo-terminal pair");
        let emu = BoardEmu::spawn(board).expect("the emulator starts");
        let mut link = SerialLink::open(Box::new(host), SerialOptions::default()).expect("hello");
        let outcome = lockstep::run(scenario, &mut link, &options(out, backend));
        drop(link);
        drop(emu);
        outcome
    };
    let elapsed = started.elapsed();
    let summary = outcome.expect("the run completes").summary;
    (elapsed, summary.ticks)
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` does not: then a
    // single round shows the bench still runs.
    let rounds = if std::env::args().any(|a| a == "--bench") {
        ROUNDS
    } else {
        1
    };
    if TTYPort::pair().is_err() {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: no pseudo-terminal pair; the serial lockstep bench did not run"
        );
        return;
    }
    let dir = std::env::temp_dir().join(format!("emergent-serial-bench-{}", std::process::id()));
    let cases = [
        ("reference", "native"),
        ("reference", "board-emu"),
        ("fast", "native"),
        ("fast", "board-emu"),
    ];
    let scenarios = [scenario("reference"), scenario("fast")];
    let mut wall = [Duration::ZERO; 4];
    let mut ticks = [0u64; 4];
    for _ in 0..rounds {
        for (i, (fidelity, backend)) in cases.iter().enumerate() {
            let s = &scenarios[usize::from(*fidelity == "fast")];
            let (t, n) = run(s, backend, &dir);
            wall[i] += t;
            ticks[i] += n;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let rate = |i: usize| ticks[i] as f64 / wall[i].as_secs_f64();
    for (i, (fidelity, backend)) in cases.iter().enumerate() {
        println!(
            "lockstep, {fidelity} twin, {backend}: {:.0} round trips per second ({} ticks in {:.2} s)",
            rate(i),
            ticks[i],
            wall[i].as_secs_f64()
        );
    }
    for (fidelity, native, serial) in [("reference", 0, 1), ("fast", 2, 3)] {
        println!(
            "lockstep, {fidelity} twin: the serial line keeps {:.0} % of native's rate (same run)",
            100.0 * rate(serial) / rate(native)
        );
    }
}
