//! The `[faults]` table: what the serial line does to the bytes between
//! host and board, so that any row of the README's fault table can be
//! reproduced from a scenario file.
//!
//! What it must not know: frames, or which backend carries them (the
//! backend refuses a fault table it cannot apply).
//!
//! Invariants: every probability of a resolved table is within 0..=1 and
//! every delay at most [`MAX_DELAY_MS`].

use serde::Deserialize;

use super::document::{Document, Seg};
use super::error::ScenarioError;
use crate::link::faults::{FaultPlan, FaultRates};

/// The longest delay of a read, milliseconds: longer is a silent board.
pub const MAX_DELAY_MS: u64 = 1_000;

/// The table as written: per-byte probabilities and scheduled events.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFaults {
    #[serde(default)]
    corrupt: f64,
    #[serde(default)]
    drop: f64,
    #[serde(default)]
    duplicate: f64,
    #[serde(default)]
    delay: f64,
    #[serde(default)]
    delay_ms: u64,
    reset_after_host_bytes: Option<u64>,
    cut_after_host_bytes: Option<u64>,
    babble_after_host_bytes: Option<u64>,
    unplug_after_host_bytes: Option<u64>,
    #[serde(default)]
    unplugged_ms: u64,
}

impl RawFaults {
    /// The checked plan.
    pub(crate) fn resolve(&self, doc: &Document<'_>) -> Result<FaultPlan, ScenarioError> {
        let probabilities = [
            ("corrupt", self.corrupt),
            ("drop", self.drop),
            ("duplicate", self.duplicate),
            ("delay", self.delay),
        ];
        for (key, p) in probabilities {
            if !(0.0..=1.0).contains(&p) {
                return Err(doc
                    .error(
                        &[Seg::Key("faults"), Seg::Key(key)],
                        format!("{p} is not a probability"),
                    )
                    .with_hint("a share of the bytes, from 0 to 1, e.g. 0.02 for 2 %"));
            }
        }
        if self.delay_ms > MAX_DELAY_MS {
            return Err(doc
                .error(
                    &[Seg::Key("faults"), Seg::Key("delay_ms")],
                    format!("{} ms is longer than {MAX_DELAY_MS} ms", self.delay_ms),
                )
                .with_hint("for a board that stops answering, use cut_after_host_bytes"));
        }
        Ok(FaultPlan {
            rates: FaultRates {
                corrupt: self.corrupt,
                drop: self.drop,
                duplicate: self.duplicate,
                delay: self.delay,
                delay_ms: self.delay_ms,
            },
            reset_after_host_bytes: self.reset_after_host_bytes,
            cut_after_host_bytes: self.cut_after_host_bytes,
            babble_after_host_bytes: self.babble_after_host_bytes,
            unplug_after_host_bytes: self.unplug_after_host_bytes,
            unplugged_ms: self.unplugged_ms,
        })
    }
}
