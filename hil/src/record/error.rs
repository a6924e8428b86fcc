//! The one error type of [`crate::record`].
//!
//! What it must not know: which output is being written beyond its path;
//! every variant carries the path so the CLI's first line names the file.
//!
//! Invariant: the underlying io, MCAP, JSON or JUnit error is kept as the
//! `source`, so the cause chain is complete.

use std::path::PathBuf;

/// Why writing or reading a run's output failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created, written, flushed or read.
    #[error("{}: input/output error", path.display())]
    Io {
        /// The file at fault.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP library refused to write or read the file.
    #[error("{}: MCAP error", path.display())]
    Mcap {
        /// The file at fault.
        path: PathBuf,
        /// What the MCAP library said.
        #[source]
        source: mcap::McapError,
    },
    /// A recording is damaged: the MCAP library refused it at `offset`.
    #[error("{}: damaged recording, within its first {offset} bytes", path.display())]
    Damaged {
        /// The file at fault.
        path: PathBuf,
        /// Bytes read when the damage was met.
        offset: u64,
        /// What the MCAP library said.
        #[source]
        source: mcap::McapError,
    },
    /// A recording ends before its first complete chunk of ticks.
    #[error("{}: the recording ends at byte {offset}, before any complete tick", path.display())]
    EndsEarly {
        /// The file at fault.
        path: PathBuf,
        /// Its length.
        offset: u64,
    },
    /// A JSON document (a message, `summary.json`) did not encode or parse.
    #[error("{}: JSON error{}", path.display(), if context.is_empty() { String::new() } else { format!(" in {context}") })]
    Json {
        /// The file at fault.
        path: PathBuf,
        /// Where in the file (a topic, a metadata record), or empty.
        context: String,
        /// What the JSON library said.
        #[source]
        source: serde_json::Error,
    },
    /// The JUnit document did not serialise.
    #[error("{}: JUnit error", path.display())]
    Junit {
        /// The file at fault.
        path: PathBuf,
        /// What the JUnit library said.
        #[source]
        source: quick_junit::SerializeError,
    },
    /// The file is readable but is not a complete rig recording.
    #[error("{}: not a complete rig recording: {what}", path.display())]
    Malformed {
        /// The file at fault.
        path: PathBuf,
        /// What is missing or inconsistent.
        what: String,
    },
    /// A well-known (protobuf) message did not encode.
    #[error("{}: {topic} does not encode: {what}", path.display())]
    Protobuf {
        /// The file at fault.
        path: PathBuf,
        /// The channel.
        topic: &'static str,
        /// What the encoder said.
        what: String,
    },
    /// A chart could not be drawn.
    #[error("{}: cannot draw {chart}: {what}", path.display())]
    Plot {
        /// The file at fault.
        path: PathBuf,
        /// Which chart.
        chart: &'static str,
        /// What the plotting library said.
        what: String,
    },
    /// The run's metadata cannot describe a recording (e.g. `tick_hz` 0).
    #[error("invalid run metadata: {what}")]
    InvalidMeta {
        /// Which field and why.
        what: String,
    },
}

impl RecordError {
    /// A one-line fix for the CLI's `hint:` line.
    pub fn hint(&self) -> &'static str {
        match self {
            Self::Io { .. } => "check that the output directory exists and is writable",
            Self::Mcap { .. } | Self::Malformed { .. } | Self::Damaged { .. } => {
                "the file may be truncated (a run that was killed) or not written by `rig run`; record it again"
            }
            Self::EndsEarly { .. } => {
                "the run was killed before its first chunk (about 30 s of ticks) was written; record it again"
            }
            Self::Json { .. } => "the file was edited or truncated; regenerate it with `rig run`",
            Self::Protobuf { .. } => "a bug in the rig: please report it with the scenario",
            Self::Junit { .. } | Self::Plot { .. } => {
                "an expectation name or detail may hold characters XML cannot carry"
            }
            Self::InvalidMeta { .. } => "set `tick_hz` to a positive rate in the scenario",
        }
    }
}
