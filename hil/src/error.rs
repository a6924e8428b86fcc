//! The rig's errors, which exit code each one means, and how every rig
//! command prints one.
//!
//! Exit codes (see [`crate::exit`]): 2 for bad input (a scenario, a body, a
//! life-state file), 3 for the environment (files that cannot be written, a
//! link that fails). An expectation that fails is not an error: it is a
//! result, exit 1.
//!
//! What it must not know: the command line's parser. Invariant: a printed
//! error is one `error:` line, then one `caused by:` line per source in the
//! chain, then at most one `hint:` line.

use std::io::Write;
use std::path::PathBuf;

use crate::exit;

/// Everything that can stop a rig command.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The body cannot be built or wired.
    #[error("body: {0}")]
    Body(String),
    /// The twin refused its configuration or a perturbation.
    #[error("twin: {0}")]
    World(#[from] emergent_twin::world::WorldError),
    /// The body adapter cannot serve this body from this twin.
    #[error(transparent)]
    Adapter(#[from] crate::body_adapter::AdapterError),
    /// The firmware's link failed.
    #[error("link: {0}")]
    Link(#[from] crate::link::LinkError),
    /// An output could not be recorded.
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    /// A recording to replay is unreadable or damaged.
    #[error("not a recording this rig can replay")]
    BadRecording(#[source] crate::record::RecordError),
    /// An input file could not be read.
    #[error("{}: cannot read", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An output could not be written.
    #[error("{}: cannot write", path.display())]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// `--backend` names no backend.
    #[error("{0}")]
    Backend(String),
    /// The scenario's `[faults]` on a backend with no line the rig carries.
    #[error(
        "the scenario's [faults] act on a serial line, and `{backend}` has none that the rig carries"
    )]
    FaultsNeedALine {
        /// The backend's label.
        backend: String,
    },
    /// `--shard` is not `i/n`.
    #[error("{0}")]
    Shard(String),
    /// `rig flash` or `rig board-info` did not happen.
    #[error(transparent)]
    Flash(#[from] crate::flash::FlashError),
    /// `rig dock-envelope` did not measure.
    #[error(transparent)]
    Envelope(#[from] crate::envelope::EnvelopeError),
    /// The serial line is too slow for this body at this tick rate.
    #[error(
        "the link budget is exceeded: the lockstep needs {utilisation_pct:.0} % of {baud} baud at {tick_hz} Hz (at most 50 %)"
    )]
    LinkBudget {
        /// Share of the line the lockstep needs, percent.
        utilisation_pct: f64,
        /// The line's rate.
        baud: u32,
        /// The scenario's tick rate.
        tick_hz: u32,
    },
    /// A serial port or pty could not be opened.
    #[error("{port}: cannot open the serial port")]
    Port {
        /// The port.
        port: String,
        /// Why.
        source: serialport::Error,
    },
    /// The board emulator stopped.
    #[error(transparent)]
    BoardEmu(#[from] crate::link::board_emu::BoardEmuError),
    /// A sweep or merge could not start or finish.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// The `--defmt-elf` file has no defmt table to decode board logs with.
    #[error("{}: {reason}", path.display())]
    DefmtElf {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A life-state file does not restore.
    #[error("{}: not a life state this firmware can restore", path.display())]
    Life {
        /// The file.
        path: PathBuf,
        /// Why.
        source: crate::link::LinkError,
    },
    /// The live view could not start (`rig run --live`).
    #[error("live view on {addr}: {what}")]
    Live {
        /// The address asked for.
        addr: String,
        /// Why it did not start.
        what: String,
    },
}

impl RigError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario(_)
            | Self::Body(_)
            | Self::World(_)
            | Self::Adapter(_)
            | Self::Input { .. }
            | Self::Life { .. }
            | Self::BadRecording(_)
            | Self::Backend(_)
            | Self::FaultsNeedALine { .. }
            | Self::Shard(_)
            | Self::DefmtElf { .. }
            | Self::LinkBudget { .. } => exit::BAD_INPUT,
            Self::Port { .. } | Self::BoardEmu(_) | Self::Live { .. } => exit::ENVIRONMENT,
            Self::Link(e) if e.is_bad_input() => exit::BAD_INPUT,
            Self::Link(_) | Self::Record(_) | Self::Output { .. } => exit::ENVIRONMENT,
            Self::Sweep(e) => e.exit_code(),
            Self::Flash(e) => e.exit_code(),
            Self::Envelope(e) => e.exit_code(),
        }
    }

    /// The fix to suggest, where one is known.
    pub fn hint(&self) -> Option<String> {
        match self {
            Self::Scenario(e) => e.hint().map(str::to_owned),
            Self::Sweep(e) => Some(e.hint()),
            Self::Flash(e) => Some(e.hint()),
            Self::Envelope(e) => e.hint(),
            Self::Shard(_) => Some(
                "pass --shard i/n, 1-based with 1 <= i <= n: --shard 2/3 runs the second of three parts".into(),
            ),
            Self::Input { .. } => Some("check the path; scenarios ship in scenarios/".into()),
            Self::Output { .. } => Some("choose a writable directory with --out".into()),
            Self::Live { .. } => Some(
                "another program may hold the port: pass another address, --live 127.0.0.1:8766".into(),
            ),
            Self::Life { .. } => {
                Some("delete the file to start a new life, or pass another --life".into())
            }
            Self::Body(_) => {
                Some("list sensor channels by their reference-body names in [body]".into())
            }
            Self::Record(e) | Self::BadRecording(e) => Some(e.hint().into()),
            Self::DefmtElf { .. } => Some(
                "pass the ELF the board was flashed with (firmware/esp32c3's release image)".into(),
            ),
            Self::Backend(_) => Some("pass --backend native, board-emu or serial:/dev/ttyUSB0@115200".into()),
            Self::FaultsNeedALine { .. } => Some(
                "run with --backend board-emu or serial:PORT[@BAUD], or take the [faults] table out".into(),
            ),
            Self::LinkBudget { .. } => Some(
                "raise the baud rate with --backend serial:PORT@BAUD, or lower tick_hz in the scenario's [run]".into(),
            ),
            Self::Port { .. } => Some("check the path in --backend serial:PORT and that no other program holds it".into()),
            Self::Link(crate::link::LinkError::Silent { damaged_frames: 1.., .. }) => Some(
                "the board sends frames that do not decode: check that the baud rate in --backend serial:PORT@BAUD matches the firmware's, and the cable".into(),
            ),
            Self::Link(crate::link::LinkError::Silent { .. }) => Some(
                "check the board is powered, flashed and on the port named by --backend serial:PORT[@BAUD]".into(),
            ),
            Self::Link(crate::link::LinkError::PortGone { .. }) => Some(
                "plug the board back in, or check that its port keeps its name; the record up to the fault is kept".into(),
            ),
            Self::Link(crate::link::LinkError::PortLost(_)) => Some(
                "the port went away: check the cable, or that the board emulator is still running".into(),
            ),
            Self::Link(crate::link::LinkError::BoardIncompatible(_)) => Some(
                "flash a firmware of this rig's version built for this body, or run with --backend native".into(),
            ),
            _ => None,
        }
    }
}

/// Prints `e` on stderr as every rig command does: the error, its causes,
/// then the hint. A closed stderr is ignored: there is nowhere left to say it.
pub fn report_error(e: &dyn std::error::Error, hint: Option<&str>) {
    let _ = write_report(&mut std::io::stderr().lock(), e, hint);
}

/// Writes `e` to `out`: `error:`, one `caused by:` per source, `hint:`.
///
/// # Errors
/// When `out` cannot be written.
pub fn write_report(
    out: &mut dyn Write,
    e: &dyn std::error::Error,
    hint: Option<&str>,
) -> std::io::Result<()> {
    writeln!(out, "error: {e}")?;
    let mut source = e.source();
    while let Some(cause) = source {
        writeln!(out, "caused by: {cause}")?;
        source = cause.source();
    }
    if let Some(hint) = hint {
        writeln!(out, "hint: {hint}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn printed(e: &RigError) -> String {
        let mut out = Vec::new();
        write_report(&mut out, e, e.hint().as_deref()).expect("a Vec takes every byte");
        String::from_utf8(out).expect("the report is UTF-8")
    }

    #[test]
    fn a_report_is_the_error_then_its_causes_then_the_hint() {
        let e = RigError::Output {
            path: PathBuf::from("/read-only/out"),
            source: std::io::Error::new(std::io::ErrorKind::PermissionDenied, "denied"),
        };
        assert_eq!(
            printed(&e),
            "error: /read-only/out: cannot write\ncaused by: denied\nhint: choose a writable directory with --out\n"
        );
    }

    #[test]
    fn a_bad_shard_is_bad_input_with_a_hint_about_shards() {
        let Err(message) = crate::sweep::Shard::parse("3/2") else {
            panic!("3/2 parsed as a shard");
        };
        let e = RigError::Shard(message);
        assert_eq!(e.exit_code(), exit::BAD_INPUT);
        let text = printed(&e);
        assert!(text.starts_with("error: --shard \"3/2\""), "{text}");
        assert!(text.contains("hint: pass --shard i/n"), "{text}");
        assert!(!text.contains("--backend"), "{text}");
    }
}
