//! A reader that goes away early (`rig run … | head -1`) ends the rig's
//! output quietly: no panic, no "Broken pipe", and the command's own exit
//! code. Runs the `rig` binary with its stdout on a pipe whose reading end
//! is closed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Runs `rig args`, reads `lines_read` lines of its stdout, then closes
/// the pipe and waits for the end.
fn rig_into_a_reader_that_quits(args: &[&str], lines_read: usize) -> Output {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_rig"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("rig starts");
    let stdout = child.stdout.take().expect("stdout is piped");
    let mut reader = std::io::BufReader::new(stdout);
    for _ in 0..lines_read {
        let mut line = String::new();
        let _ = reader.read_line(&mut line);
    }
    drop(reader);
    child.wait_with_output().expect("rig ends")
}

fn out_dir(name: &str) -> String {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("closed-stdout-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir.display().to_string()
}

fn assert_quiet(output: &Output) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("Broken pipe"), "{stderr}");
}

#[test]
fn a_run_whose_reader_closed_before_the_first_line_keeps_its_exit_code() {
    // The reader is gone before the run prints anything, so every line
    // meets a closed pipe.
    let out = out_dir("before");
    let scenario = fixture("failing-expectation.toml").display().to_string();
    let output = rig_into_a_reader_that_quits(&["run", &scenario, "--out", &out, "--quiet"], 0);
    assert_quiet(&output);
    // The fixture's impossible expectation fails: exit 1, not a crash (101).
    assert_eq!(output.status.code(), Some(1));
}

#[test]
fn a_run_piped_into_head_1_ends_quietly() {
    let out = out_dir("head");
    let scenario = fixture("failing-expectation.toml").display().to_string();
    let output = rig_into_a_reader_that_quits(&["run", &scenario, "--out", &out, "--quiet"], 1);
    assert_quiet(&output);
    assert_eq!(output.status.code(), Some(1));
}
