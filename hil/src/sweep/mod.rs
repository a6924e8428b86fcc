//! Experiments at scale: `rig sweep` runs a scenario over seeds ×
//! conditions × axis values, and `rig merge` turns the rows of one or more
//! sweeps (or shards of one) into a table with confidence intervals.
//!
//! - [`mod@file`]: the sweep file; [`conditions`]: the built-in ablations and
//!   comparators; [`plan`]: the ordered runs and shards;
//! - [`execute`]: runs them on local cores, one row file each, resuming
//!   past finished rows; [`row`]: what a row holds;
//! - [`mod@merge`]: the statistics, the tables and the HTML report.
//!
//! What it must not know: how a run is driven (it calls
//! [`crate::lockstep::run`]) or what a condition does to the organism (it
//! only writes scenario keys).
//!
//! Invariants: a run's row depends only on its own scenario and seed,
//! never on the shard, the job count or the order; a run that fails, is
//! invalid or panics becomes a failed row, never a crashed sweep; merging
//! the shards of a sweep gives exactly the table of the unsharded sweep.

pub mod conditions;
pub mod execute;
pub mod file;
pub mod merge;
pub mod plan;
pub mod row;

use std::path::PathBuf;

pub use execute::{SweepOptions, SweepOutcome, other_builds_note, sweep};
pub use file::SweepFile;
pub use merge::{MergeOutcome, merge};
pub use plan::{PlannedRun, Shard};
pub use row::{Outcome, Row};

/// Why a sweep or a merge could not start (a run that fails is a row).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A file could not be read.
    #[error("{}: cannot read", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file or folder could not be written.
    #[error("{}: cannot write", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The sweep file is invalid.
    #[error("{}: {}{message}", path.display(), if key.is_empty() { String::new() } else { format!("{key}: ") })]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key at fault, dotted; empty when the file does not parse.
        key: String,
        /// What is wrong.
        message: String,
        /// How to fix it.
        hint: String,
    },
    /// A row file is damaged.
    #[error("{}: not a sweep row", path.display())]
    BadRow {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// `rig merge` found no rows.
    #[error("no sweep rows under {}", dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", "))]
    NoRows {
        /// The folders searched.
        dirs: Vec<PathBuf>,
    },
}

impl SweepError {
    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Write { .. } => crate::exit::ENVIRONMENT,
            _ => crate::exit::BAD_INPUT,
        }
    }

    /// The fix to suggest.
    pub fn hint(&self) -> String {
        match self {
            Self::Read { .. } => "check the path".into(),
            Self::Write { .. } => "choose a writable folder with --out".into(),
            Self::Invalid { hint, .. } => hint.clone(),
            Self::BadRow { .. } => {
                "delete the row file; `rig sweep` runs that run again on resume".into()
            }
            Self::NoRows { .. } => "pass the --out folders of `rig sweep` runs".into(),
        }
    }
}
