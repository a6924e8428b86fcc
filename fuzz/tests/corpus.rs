//! Replays every committed fuzz input (`fuzz/corpus/<target>/`) through its
//! target's check, on stable: each crash fuzzing found, once its input is
//! in the corpus, is a regression test of the ordinary test command.

use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut inputs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("a corpus entry").path())
        .collect();
    inputs.sort();
    assert!(
        inputs.len() >= 16,
        "{}: only {} inputs; the corpus is committed with the targets",
        dir.display(),
        inputs.len()
    );
    for path in inputs {
        let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        check(&data);
    }
}

#[test]
fn host_frames() {
    replay("host_frame", emergent_fuzz_harness::host_frame);
}

#[test]
fn board_frames() {
    replay("board_frame", emergent_fuzz_harness::board_frame);
}

#[test]
fn configurations() {
    replay("configuration", emergent_fuzz_harness::configuration);
}

#[test]
fn life_state_blobs() {
    replay("life_state_blob", emergent_fuzz_harness::life_state_blob);
}

#[test]
fn snapshot_slots() {
    replay("snapshot_slots", emergent_fuzz_harness::snapshot_slots);
}

#[cfg(feature = "files")]
#[test]
fn recordings() {
    replay("recording", emergent_fuzz_harness::files::recording);
}

#[cfg(feature = "files")]
#[test]
fn scenario_files() {
    replay("scenario", emergent_fuzz_harness::files::scenario);
}

#[cfg(feature = "files")]
#[test]
fn sweep_files() {
    replay("sweep", emergent_fuzz_harness::files::sweep);
}

#[cfg(feature = "files")]
#[test]
fn dock_design_files() {
    replay("dock_design", emergent_fuzz_harness::files::dock_design);
}
