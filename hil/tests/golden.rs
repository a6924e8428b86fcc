//! Golden hashes: a few short, fixed runs through the whole native rig,
//! held to the `state_hash` and action checksum committed in
//! `tests/golden/hashes.toml`.
//!
//! The invariant it defends: a change that is meant to change nothing the
//! rig does (a restructure, a rename, a new output) gives the same twin,
//! the same organism and the same actions, bit for bit. The runs cross
//! every branch of a lockstep tick: perturbations, a brownout, a rescue, a
//! boot from a snapshot, dock contact, and a start from a saved life.
//!
//! Re-baselining is a deliberate act: a change that is meant to change
//! behaviour runs `RIG_BLESS=1 cargo test -p emergent-hil --test golden`,
//! which rewrites the file and says so on stderr, and the commit says why
//! the hashes moved. Without `RIG_BLESS`, a mismatch fails and names the
//! run, both hashes and that command.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use emergent_hil::cli::main_with;
use emergent_hil::record::read_recording;
use serde::{Deserialize, Serialize};

/// What one golden run must reproduce.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
struct Golden {
    /// Ticks recorded.
    ticks: u64,
    /// `summary.json`'s `state_hash`: the twin's state and the organism's life.
    state_hash: String,
    /// FNV-1a over every tick's number, power state and action counts.
    action_checksum: String,
}

/// One fixed run: its name in the hashes file and its `rig run` arguments
/// after the scenario (the output folder is added).
struct GoldenRun {
    name: &'static str,
    scenario: PathBuf,
    args: Vec<String>,
}

const BLESS_COMMAND: &str = "RIG_BLESS=1 cargo test -p emergent-hil --test golden";

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn hashes_path() -> PathBuf {
    manifest().join("tests/golden/hashes.toml")
}

fn work_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("golden-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The runs, in order: the last starts from the life the third saved.
fn runs(work: &Path) -> Vec<GoldenRun> {
    let scenario = |name: &str| manifest().join("../scenarios").join(name);
    let life = work.join("power-cycle-life.bin").display().to_string();
    let owned = |args: &[&str]| args.iter().map(|a| (*a).to_owned()).collect();
    vec![
        GoldenRun {
            name: "dock-approach-30s",
            scenario: scenario("dock-approach.toml"),
            args: owned(&["--duration-s", "30"]),
        },
        GoldenRun {
            name: "first-life-60s",
            scenario: scenario("first-life.toml"),
            args: owned(&["--duration-s", "60"]),
        },
        GoldenRun {
            name: "power-cycle-60s",
            scenario: manifest().join("tests/golden/power-cycle.toml"),
            args: owned(&["--life", &life]),
        },
        GoldenRun {
            name: "dock-approach-20s-from-power-cycle-life",
            scenario: scenario("dock-approach.toml"),
            args: owned(&["--duration-s", "20", "--seed", "11", "--life", &life]),
        },
    ]
}

fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Runs `run` through `rig run` and reads what it must reproduce.
fn measure(run: &GoldenRun, work: &Path) -> Golden {
    let out = work.join(run.name);
    let mut argv: Vec<String> = vec!["rig".into(), "run".into()];
    argv.push(run.scenario.display().to_string());
    argv.extend(run.args.iter().cloned());
    argv.extend(["--out".into(), out.display().to_string(), "--quiet".into()]);
    let code = main_with(argv.iter().map(Into::into));
    // An expectation may fail (exit 1); bad input or the environment may not.
    assert!(code <= 1, "{}: `rig run` exited {code}", run.name);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.json")).expect("summary.json written"),
    )
    .expect("summary.json is JSON");
    let recording = read_recording(&out.join("telemetry.mcap")).expect("telemetry.mcap reads");
    let checksum = recording
        .frames
        .iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, frame| {
            let h = fnv1a(h, &frame.tick.to_le_bytes());
            let h = fnv1a(h, &[u8::from(frame.powered)]);
            frame
                .actions
                .iter()
                .fold(h, |h, a| fnv1a(h, &a.to_le_bytes()))
        });
    Golden {
        ticks: recording.frames.len() as u64,
        state_hash: summary["state_hash"]
            .as_str()
            .expect("summary.json has a state_hash")
            .to_owned(),
        action_checksum: format!("{checksum:016x}"),
    }
}

const HEADER: &str = "\
# Golden hashes of hil/tests/golden.rs: what each fixed run must reproduce,
# bit for bit. Do not edit by hand. A change meant to change behaviour
# re-baselines with
#     RIG_BLESS=1 cargo test -p emergent-hil --test golden
# and its commit message says why the hashes moved.
";

#[test]
fn the_fixed_runs_reproduce_their_golden_hashes() {
    let work = work_dir();
    let measured: BTreeMap<String, Golden> = runs(&work)
        .iter()
        .map(|run| (run.name.to_owned(), measure(run, &work)))
        .collect();
    let _ = std::fs::remove_dir_all(&work);

    if std::env::var_os("RIG_BLESS").is_some_and(|v| v == "1") {
        let body = toml::to_string(&measured).expect("hashes serialise");
        std::fs::write(hashes_path(), format!("{HEADER}\n{body}")).expect("hashes file written");
        let _ = writeln!(
            std::io::stderr(),
            "golden: RIG_BLESS=1: rewrote {} with {} runs; commit it and say why the hashes moved",
            hashes_path().display(),
            measured.len()
        );
        return;
    }

    let text = std::fs::read_to_string(hashes_path()).unwrap_or_default();
    let expected: BTreeMap<String, Golden> = toml::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "{}: not a golden hashes file ({e}); re-baseline with `{BLESS_COMMAND}`",
            hashes_path().display()
        )
    });
    let mut failures = Vec::new();
    for (name, actual) in &measured {
        match expected.get(name) {
            None => failures.push(format!("{name}: no golden entry")),
            Some(golden) if golden != actual => failures.push(format!(
                "{name}: expected state_hash {} and action_checksum {} over {} ticks, got state_hash {} and action_checksum {} over {} ticks",
                golden.state_hash,
                golden.action_checksum,
                golden.ticks,
                actual.state_hash,
                actual.action_checksum,
                actual.ticks
            )),
            Some(_) => {}
        }
    }
    for name in expected.keys().filter(|n| !measured.contains_key(*n)) {
        failures.push(format!("{name}: in the hashes file but no longer run"));
    }
    assert!(
        failures.is_empty(),
        "the rig's behaviour changed:\n  {}\nif that is intended, re-baseline with `{BLESS_COMMAND}` and commit {} saying why",
        failures.join("\n  "),
        hashes_path().display()
    );
}
