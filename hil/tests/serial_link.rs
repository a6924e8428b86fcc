//! The serial backend over a pseudo-terminal, against the firmware's own
//! agent in a board emulator: the same run as the native backend, bit for
//! bit, whatever the link does to the bytes in between.

use std::path::{Path, PathBuf};

use emergent_hil::link::board_emu::BoardEmu;
use emergent_hil::link::native::NativeLink;
use emergent_hil::link::serial::{SerialLink, SerialOptions, SerialStats};
use emergent_hil::lockstep::{self, Outputs, RunOptions, Watch};
use emergent_hil::progress::Progress;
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

fn options(dir: &Path, backend: &str) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        outputs: Outputs::All,
        life: None,
        progress: Progress::Hidden,
        backend: backend.into(),
        watch: Watch::default(),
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
    let a =
        lockstep::run(&scenario, &mut native, &options(&native_dir, "native")).expect("native run");

    let emu = BoardEmu::spawn(board).expect("emulator starts");
    let serial_dir = out_dir("serial");
    let mut link = SerialLink::open(Box::new(host), SerialOptions::default()).expect("hello");
    let b = lockstep::run(&scenario, &mut link, &options(&serial_dir, "board-emu"))
        .expect("serial run");
    drop(link);
    drop(emu);

    let (fa, fb) = (frames(&native_dir), frames(&serial_dir));
    assert_eq!(fa.len(), 200);
    assert_eq!(fa, fb);
    assert_eq!(a.summary.state_hash, b.summary.state_hash);
    assert_eq!(
        (a.summary.backend.as_str(), b.summary.backend.as_str()),
        ("native", "board-emu")
    );
    assert_eq!(a.summary.serial, None, "the native link has no line");
    let line = b.summary.serial.expect("the serial link reports its line");
    assert_eq!(line.ticks, 200);
    assert_eq!(line.retransmissions, 0);
}

use emergent_hil::link::faults::{FaultPlan, FaultRates, FaultyStream};
use emergent_hil::scenario::scenario_stream_seed;

/// A run over a pty to an emulated board, through a fault plan.
fn faulty_run(
    name: &str,
    plan: FaultPlan,
) -> Option<(
    PathBuf,
    Result<lockstep::RunOutcome, emergent_hil::error::RigError>,
)> {
    let (host, board) = pty_pair()?;
    let scenario = dock_approach(10.0);
    let emu = BoardEmu::spawn(board).expect("emulator starts");
    let stream = FaultyStream::new(
        host,
        plan,
        scenario_stream_seed(scenario.run.seed, "fault"),
        Some(emu.reset_button()),
    );
    let dir = out_dir(name);
    let options_serial = SerialOptions {
        give_up_after_ms: 2_000,
        replug_wait_ms: 1_000,
        ..SerialOptions::fitted(None, 50)
    };
    let mut link = SerialLink::over(Box::new(stream), options_serial).expect("hello");
    let outcome = lockstep::run(&scenario, &mut link, &options(&dir, "board-emu"));
    drop(link);
    drop(emu);
    Some((dir, outcome))
}

/// The native run's record and state hash, for the faulty run `name` to
/// match (each test writes its own, since tests run at once).
fn native_reference(name: &str) -> (Vec<emergent_hil::record::RecordedFrame>, String) {
    let clean = out_dir(&format!("{name}-native"));
    let mut native = NativeLink::new(600).expect("native link");
    let a = lockstep::run(
        &dock_approach(10.0),
        &mut native,
        &options(&clean, "native"),
    )
    .expect("clean run");
    (frames(&clean), a.summary.state_hash)
}

/// A run through `plan` gives the native actions and hash, every tick
/// once; returns the line figures of its summary.
fn assert_the_line_changes_nothing(name: &str, plan: FaultPlan) -> Option<SerialStats> {
    let (want, hash) = native_reference(name);
    let (dir, outcome) = faulty_run(name, plan)?;
    let b = outcome.expect("the run survives the faults");
    let got = frames(&dir);
    let ticks: Vec<u32> = got.iter().map(|f| f.tick).collect();
    assert_eq!(ticks, (0..200).collect::<Vec<u32>>(), "every tick once");
    assert_eq!(got, want);
    assert_eq!(hash, b.summary.state_hash);
    let line = b.summary.serial.expect("line figures in the summary");
    assert!(
        line.snapshots >= 4,
        "snapshots taken through the faults: {line:?}"
    );
    Some(line)
}

/// The faults show in the summary.
fn assert_damage_counted(line: Option<SerialStats>) {
    if let Some(line) = line {
        assert!(
            line.retransmissions + line.bad_frames > 0,
            "the faults show in the summary: {line:?}"
        );
    }
}

#[test]
fn corrupted_dropped_and_duplicated_bytes_change_no_action_and_lose_no_tick() {
    let plan = FaultPlan {
        rates: FaultRates {
            corrupt: 0.0005,
            drop: 0.0005,
            duplicate: 0.0005,
            delay: 0.01,
            delay_ms: 2,
        },
        ..FaultPlan::default()
    };
    assert_damage_counted(assert_the_line_changes_nothing("faults", plan));
}

#[test]
fn a_line_damaging_half_a_percent_to_two_percent_of_bytes_changes_no_action() {
    // Each direction: half the share bit-flipped, half dropped, seeded.
    for (name, share) in [("line-0.5", 0.005), ("line-1", 0.01), ("line-2", 0.02)] {
        let plan = FaultPlan {
            rates: FaultRates {
                corrupt: share / 2.0,
                drop: share / 2.0,
                ..FaultRates::default()
            },
            ..FaultPlan::default()
        };
        assert_damage_counted(assert_the_line_changes_nothing(name, plan));
    }
}

#[test]
fn a_board_reset_mid_run_resumes_from_the_host_snapshot_to_the_native_hash() {
    // 6,000 host bytes fall between two snapshots (every 50 ticks), so
    // the board is restored to the last one and given the frames since.
    let plan = FaultPlan {
        reset_after_host_bytes: Some(6_000),
        ..FaultPlan::default()
    };
    if let Some(line) = assert_the_line_changes_nothing("reset", plan) {
        assert!(line.board_resets >= 1, "{line:?}");
    }
}

#[test]
fn a_brownout_over_serial_cuts_the_board_and_boots_it_from_the_host_snapshot() {
    let Some((host, board)) = pty_pair() else {
        return;
    };
    // Flat at 3 s, a fresh battery 1 s later: the board goes dark and boots.
    let text = std::fs::read_to_string(root().join("scenarios/dock-approach.toml"))
        .expect("scenario reads")
        .replace(
            "[rescue]\nkind = \"none\"",
            "[rescue]\nkind = \"battery_swap\"\nafter_s = 1",
        )
        + "\n[[perturbations]]\nat_s = 3\naction = \"set_soc\"\nsoc = 0.0\n";
    let scenario = Scenario::parse(&text, "brownout.toml")
        .and_then(|s| s.with_overrides(None, Some(10.0)))
        .expect("the brownout scenario parses");
    let emu = BoardEmu::spawn(board).expect("emulator starts");
    let serial = SerialOptions {
        snapshot_every_ticks: 20,
        ..SerialOptions::default()
    };
    let mut link = SerialLink::open(Box::new(host), serial).expect("hello");
    let dir = out_dir("brownout");
    let outcome = lockstep::run(&scenario, &mut link, &options(&dir, "board-emu"))
        .expect("the run survives the brownout");
    drop(link);
    drop(emu);
    let s = &outcome.summary;
    assert_eq!((s.brownouts, s.rescues), (1, 1), "{s:?}");
    let recording = read_recording(&dir.join("telemetry.mcap")).expect("telemetry");
    assert_eq!(recording.frames.len(), 200, "every tick recorded once");
    let dark = recording.frames.iter().filter(|f| !f.powered).count();
    assert!(dark > 0 && dark < 200, "{dark} dark ticks");
    let boots: Vec<_> = recording
        .events
        .iter()
        .filter_map(|e| match e.kind {
            emergent_hil::signals::EventKind::Boot { restored } => Some((e.tick, restored)),
            _ => None,
        })
        .collect();
    assert_eq!(
        boots.len(),
        2,
        "power-up and the boot after the brownout: {boots:?}"
    );
    assert!(boots[1].1, "the board resumed from the host's snapshot");
    let line = s.serial.expect("line figures");
    assert!(line.snapshots >= 1, "{line:?}");
}

/// Runs through `plan`, which ends the board mid-run, and checks the run
/// ends with exit 3 and every tick before the fault recorded.
/// Returns the error's text.
fn assert_a_lost_board_ends_the_run_cleanly(name: &str, plan: FaultPlan) -> Option<String> {
    let (dir, outcome) = faulty_run(name, plan)?;
    let err = outcome.expect_err("a lost board fails the run");
    assert_eq!(err.exit_code(), emergent_hil::exit::ENVIRONMENT, "{err}");
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    let summary: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let ticks = summary["ticks"].as_u64().unwrap_or(0);
    assert!(ticks > 0 && ticks < 200, "{ticks} ticks recorded");
    assert_eq!(frames(&dir).len() as u64, ticks);
    for file in ["report.html", "junit.xml"] {
        assert!(dir.join(file).exists(), "{file} written");
    }
    Some(err.to_string())
}

#[test]
fn a_cut_board_ends_the_run_with_exit_3_and_a_record_up_to_the_cut() {
    let plan = FaultPlan {
        cut_after_host_bytes: Some(6_000),
        ..FaultPlan::default()
    };
    if let Some(text) = assert_a_lost_board_ends_the_run_cleanly("cut", plan) {
        assert!(text.contains("(0 damaged frames"), "{text}");
    }
}

#[test]
fn a_port_that_goes_away_and_comes_back_resumes_to_the_native_hash() {
    let plan = FaultPlan {
        unplug_after_host_bytes: Some(6_000),
        unplugged_ms: 300,
        ..FaultPlan::default()
    };
    if let Some(line) = assert_the_line_changes_nothing("replug", plan) {
        assert_eq!(line.replugs, 1, "{line:?}");
    }
}

#[test]
fn a_port_that_stays_away_ends_the_run_with_exit_3_and_a_record_up_to_it() {
    let plan = FaultPlan {
        unplug_after_host_bytes: Some(6_000),
        unplugged_ms: 600_000,
        ..FaultPlan::default()
    };
    if let Some(text) = assert_a_lost_board_ends_the_run_cleanly("unplugged", plan) {
        assert!(text.contains("did not come back within 1000 ms"), "{text}");
    }
}

#[test]
fn a_babbling_board_ends_the_run_with_exit_3_and_a_record_up_to_the_babble() {
    // Garbage without end: every wait for an answer ends in a damaged
    // frame, so the retries run out as they do for a silent board.
    let plan = FaultPlan {
        babble_after_host_bytes: Some(6_000),
        ..FaultPlan::default()
    };
    if let Some(text) = assert_a_lost_board_ends_the_run_cleanly("babble", plan) {
        assert!(
            text.contains("gave no") && !text.contains("(0 damaged frames"),
            "{text}"
        );
    }
}

fn rig(args: &[&str]) -> u8 {
    emergent_hil::cli::main_with(
        std::iter::once("rig")
            .chain(args.iter().copied())
            .map(Into::into),
    )
}

#[test]
fn the_link_budget_refuses_9600_baud_at_30_hz() {
    let text = std::fs::read_to_string(root().join("scenarios/dock-approach.toml"))
        .expect("scenario reads")
        .replace("tick_hz = 20", "tick_hz = 30");
    let dir = out_dir("budget");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("fast.toml");
    std::fs::write(&path, text).expect("scenario writes");
    let p = path.display().to_string();
    assert_eq!(
        rig(&["run", &p, "--quiet", "--backend", "serial:/dev/null@9600"]),
        emergent_hil::exit::BAD_INPUT
    );
    assert!(!dir.join("out").exists());
}

/// The first ten seconds of dock-approach run by `rig run` on `backend`,
/// with `extra` appended to the scenario; the exit code and the record.
fn rig_run(name: &str, backend: &str, extra: &str) -> (u8, PathBuf) {
    let dir = out_dir(name);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let text = std::fs::read_to_string(root().join("scenarios/dock-approach.toml"))
        .expect("scenario reads")
        + extra;
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).expect("scenario writes");
    let out = dir.join("out");
    let code = rig(&[
        "run",
        &path.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--duration-s",
        "10",
        "--quiet",
        "--backend",
        backend,
    ]);
    (code, out)
}

#[test]
fn a_faults_table_damages_the_line_of_rig_run_and_changes_no_action() {
    if pty_pair().is_none() {
        return;
    }
    let (code, native) = rig_run("cli-native", "native", "");
    assert_eq!(code, emergent_hil::exit::SUCCESS);
    let faults = "\n[faults]\ncorrupt = 0.0005\ndrop = 0.0005\nduplicate = 0.0005\n";
    let (code, damaged) = rig_run("cli-faults", "board-emu", faults);
    assert_eq!(code, emergent_hil::exit::SUCCESS);
    assert_eq!(frames(&damaged), frames(&native));
    let summary = |dir: &Path| -> serde_json::Value {
        let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
        serde_json::from_str(&text).expect("JSON")
    };
    let (a, b) = (summary(&native), summary(&damaged));
    assert_eq!(a["state_hash"], b["state_hash"]);
    let line = &b["serial"];
    let survived =
        line["retransmissions"].as_u64().unwrap_or(0) + line["bad_frames"].as_u64().unwrap_or(0);
    assert!(survived > 0, "the faults show in the summary: {line}");
    let (code, _) = rig_run("cli-faults-native", "native", faults);
    assert_eq!(
        code,
        emergent_hil::exit::BAD_INPUT,
        "native has no line to damage"
    );
}

#[test]
fn rig_run_on_the_board_emu_backend_passes_like_native() {
    if pty_pair().is_none() {
        return;
    }
    let (code, dir) = rig_run("cli-emu", "board-emu", "");
    assert_eq!(code, emergent_hil::exit::SUCCESS);
    assert_eq!(frames(&dir).len(), 200);
}

#[test]
fn rig_board_emu_serves_a_second_host_after_the_first_goes_away() {
    use std::io::BufRead;
    if pty_pair().is_none() {
        return;
    }
    let mut emu = std::process::Command::new(env!("CARGO_BIN_EXE_rig"))
        .arg("board-emu")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("rig board-emu starts");
    let mut first = String::new();
    std::io::BufReader::new(emu.stdout.take().expect("stdout is piped"))
        .read_line(&mut first)
        .expect("it says where to connect");
    let port = first
        .split("--backend serial:")
        .nth(1)
        .and_then(|rest| rest.split('`').next())
        .unwrap_or_else(|| panic!("no port in {first:?}"))
        .to_string();
    let s = root()
        .join("scenarios/dock-approach.toml")
        .display()
        .to_string();
    let run = |name: &str, backend: &str| {
        let dir = out_dir(name);
        let d = dir.display().to_string();
        let args = [
            "run",
            &s,
            "--out",
            &d,
            "--duration-s",
            "5",
            "--quiet",
            "--backend",
            backend,
        ];
        assert_eq!(rig(&args), emergent_hil::exit::SUCCESS, "{name}");
        let summary = std::fs::read_to_string(dir.join("summary.json")).expect("summary");
        let v: serde_json::Value = serde_json::from_str(&summary).expect("json");
        v["state_hash"].as_str().expect("a hash").to_string()
    };
    let native = run("two-hosts-native", "native");
    let serial = format!("serial:{port}");
    let first_host = run("two-hosts-first", &serial);
    assert!(
        emu.try_wait().expect("poll").is_none(),
        "the board stopped when its first host left"
    );
    let second_host = run("two-hosts-second", &serial);
    let _ = emu.kill();
    let _ = emu.wait();
    assert_eq!(first_host, native);
    assert_eq!(second_host, native, "the second host's run differs");
}

#[test]
fn an_eager_pty_reads_what_arrives_while_it_spins_and_times_out_on_silence() {
    use std::io::{ErrorKind, Read, Write};
    use std::time::Duration;

    use emergent_hil::link::serial::Eager;

    let Some((host, mut board)) = pty_pair() else {
        return;
    };
    let mut eager = Eager::new(Box::new(host), Duration::from_millis(50)).expect("a pty timeout");
    let mut buf = [0u8; 16];
    let silent = eager.read(&mut buf).expect_err("nothing was written");
    assert_eq!(silent.kind(), ErrorKind::TimedOut);

    let writer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(5));
        board.write_all(b"frame").expect("the board writes");
        board
    });
    let mut got = Vec::new();
    // 200 reads of at most 55 ms each: a bound, so a lost write fails.
    for _ in 0..200 {
        if got.len() >= 5 {
            break;
        }
        match eager.read(&mut buf) {
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == ErrorKind::TimedOut => {}
            Err(e) => panic!("the pty failed: {e}"),
        }
    }
    assert_eq!(got, b"frame");
    drop(writer.join());
}

#[test]
fn a_named_pty_spins_and_a_file_that_is_no_pty_does_not() {
    use emergent_hil::link::serial::{PTY_SPIN, spin_for};
    use serialport::SerialPort;

    let Some((_host, board)) = pty_pair() else {
        return;
    };
    let name = board.name().expect("a pty has a name");
    assert_eq!(spin_for(&name), PTY_SPIN, "{name}");
    assert_eq!(spin_for("/dev/null"), std::time::Duration::ZERO);
    assert_eq!(spin_for("/no/such/port"), std::time::Duration::ZERO);
}
