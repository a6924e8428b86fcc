//! The serial backend over a pseudo-terminal, against the firmware's own
//! agent in a board emulator: the same run as the native backend, bit for
//! bit, whatever the link does to the bytes in between.

use std::path::{Path, PathBuf};

use emergent_hil::link::board_emu::BoardEmu;
use emergent_hil::link::native::NativeLink;
use emergent_hil::link::serial::{SerialLink, SerialOptions};
use emergent_hil::lockstep::{self, RunOptions};
use emergent_hil::record::read_recording;
use emergent_hil::scenario::Scenario;
use serialport::TTYPort;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("emergent-serial-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn dock_approach(duration_s: f64) -> Scenario {
    Scenario::load(&root().join("scenarios/dock-approach.toml"))
        .and_then(|s| s.with_overrides(None, Some(duration_s)))
        .expect("dock-approach loads")
}

/// A pty pair, or `None` (with a loud message) where the platform has none;
/// with `RIG_REQUIRE_TOOLS=1` a missing pty fails the test instead.
fn pty_pair() -> Option<(TTYPort, TTYPort)> {
    match TTYPort::pair() {
        Ok(pair) => Some(pair),
        Err(e) => {
            assert!(
                std::env::var("RIG_REQUIRE_TOOLS").as_deref() != Ok("1"),
                "no pseudo-terminal ({e}) and RIG_REQUIRE_TOOLS=1"
            );
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED: no pseudo-terminal pair available ({e}); serial tests did not run"
            );
            None
        }
    }
}

fn options(dir: &Path) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        life: None,
        progress: false,
    }
}

fn frames(dir: &Path) -> Vec<emergent_hil::record::RecordedFrame> {
    read_recording(&dir.join("telemetry.mcap"))
        .expect("telemetry reads back")
        .frames
}

#[test]
fn native_and_board_emu_over_a_pty_give_identical_actions_and_state_hash() {
    let Some((host, board)) = pty_pair() else {
        return;
    };
    let scenario = dock_approach(10.0);
    let native_dir = out_dir("native");
    let mut native = NativeLink::new(600).expect("native link");
    let a = lockstep::run(&scenario, &mut native, &options(&native_dir)).expect("native run");

    let emu = BoardEmu::spawn(board).expect("emulator starts");
    let serial_dir = out_dir("serial");
    let mut link = SerialLink::open(Box::new(host), SerialOptions::default()).expect("hello");
    let b = lockstep::run(&scenario, &mut link, &options(&serial_dir)).expect("serial run");
    drop(link);
    drop(emu);

    let (fa, fb) = (frames(&native_dir), frames(&serial_dir));
    assert_eq!(fa.len(), 200);
    assert_eq!(fa, fb);
    assert_eq!(a.summary.state_hash, b.summary.state_hash);
}
