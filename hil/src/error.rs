//! The rig's errors, and which exit code each one means.
//!
//! Exit codes (see [`crate::exit`]): 2 for bad input (a scenario, a body, a
//! life-state file), 3 for the environment (files that cannot be written, a
//! link that fails). An expectation that fails is not an error: it is a
//! result, exit 1.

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
            | Self::DefmtElf { .. }
            | Self::LinkBudget { .. } => exit::BAD_INPUT,
            Self::Port { .. } | Self::BoardEmu(_) => exit::ENVIRONMENT,
            Self::Link(e) if e.is_bad_input() => exit::BAD_INPUT,
            Self::Link(_) | Self::Record(_) | Self::Output { .. } => exit::ENVIRONMENT,
            Self::Sweep(e) => e.exit_code(),
        }
    }

    /// The fix to suggest, where one is known.
    pub fn hint(&self) -> Option<String> {
        match self {
            Self::Scenario(e) => e.hint().map(str::to_owned),
            Self::Sweep(e) => Some(e.hint()),
            Self::Input { .. } => Some("check the path; scenarios ship in scenarios/".into()),
            Self::Output { .. } => Some("choose a writable directory with --out".into()),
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
            Self::LinkBudget { .. } => Some(
                "raise the baud rate with --backend serial:PORT@BAUD, or lower tick_hz in the scenario's [run]".into(),
            ),
            Self::Port { .. } => Some("check the path in --backend serial:PORT and that no other program holds it".into()),
            Self::Link(crate::link::LinkError::Silent { .. }) => Some(
                "check the board is powered, flashed and on the port named by --backend serial:PORT[@BAUD]".into(),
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
