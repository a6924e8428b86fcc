//! The `rig` command's exit codes, in one place.

/// Everything ran and every expectation held.
pub const SUCCESS: u8 = 0;
/// An expectation failed, or a replay did not reproduce its recording.
pub const EXPECTATION_FAILED: u8 = 1;
/// Bad input: a scenario, a body, a life-state file, a command line.
pub const BAD_INPUT: u8 = 2;
/// The environment failed: a missing tool, an unwritable file, a lost or
/// silent link.
pub const ENVIRONMENT: u8 = 3;
