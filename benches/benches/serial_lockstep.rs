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
use emergent_hil::link::serial::{Eager, PTY_SPIN, SerialLink, SerialOptions};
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

/// How the run reaches the firmware.
#[derive(Clone, Copy, PartialEq)]
enum Line {
    Native,
    /// A pty whose reads sleep in `poll` until bytes arrive.
    PtySleeping,
    /// A pty read eagerly ([`Eager`]), as `--backend board-emu` reads it.
    PtyEager,
}

impl Line {
    fn label(self) -> &'static str {
        match self {
            Self::Native => "native",
            Self::PtySleeping => "board-emu, sleeping reads",
            Self::PtyEager => "board-emu, eager reads",
        }
    }
}

/// Wall time and ticks of one run through `line`.
fn run(scenario: &Scenario, line: Line, dir: &Path) -> (Duration, u64) {
    let out = dir.join(line.label());
    let started = Instant::now();
    let outcome = if line == Line::Native {
        let mut link = NativeLink::new(600).expect("native link");
        lockstep::run(scenario, &mut link, &options(out, "native"))
    } else {
        let (host, board) = TTYPort::pair().expect("a pseudo-terminal pair");
        let spin = if line == Line::PtyEager {
            PTY_SPIN
        } else {
            Duration::ZERO
        };
        let eager = |port: TTYPort| Eager::new(Box::new(port), spin).expect("a pty timeout");
        let emu = BoardEmu::spawn(eager(board)).expect("the emulator starts");
        let mut link =
            SerialLink::over(Box::new(eager(host)), SerialOptions::default()).expect("hello");
        let outcome = lockstep::run(scenario, &mut link, &options(out, "board-emu"));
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
    let lines = [Line::Native, Line::PtySleeping, Line::PtyEager];
    let fidelities = ["reference", "fast"];
    let scenarios = fidelities.map(scenario);
    let mut wall = [[Duration::ZERO; 3]; 2];
    let mut ticks = [[0u64; 3]; 2];
    for _ in 0..rounds {
        for (f, scenario) in scenarios.iter().enumerate() {
            for (l, line) in lines.iter().enumerate() {
                let (t, n) = run(scenario, *line, &dir);
                wall[f][l] += t;
                ticks[f][l] += n;
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let rate = |f: usize, l: usize| ticks[f][l] as f64 / wall[f][l].as_secs_f64();
    for (f, fidelity) in fidelities.iter().enumerate() {
        for (l, line) in lines.iter().enumerate() {
            println!(
                "lockstep, {fidelity} twin, {}: {:.0} round trips per second ({} ticks in {:.2} s)",
                line.label(),
                rate(f, l),
                ticks[f][l],
                wall[f][l].as_secs_f64()
            );
        }
        println!(
            "lockstep, {fidelity} twin: of native's rate, sleeping reads keep {:.0} %, eager reads {:.0} % (same run)",
            100.0 * rate(f, 1) / rate(f, 0),
            100.0 * rate(f, 2) / rate(f, 0)
        );
    }
}
