//! Everything a run leaves on disk: the MCAP telemetry, `summary.json`,
//! `report.html` and `junit.xml`.
//!
//! What it does: observers that the loop feeds with each [`TickRecord`] and
//! the [`Event`]s of that tick, one file per output:
//! - [`telemetry`]: an MCAP file with one JSON channel per stream (Foxglove
//!   plots it as is), the [`scene`] in Foxglove's well-known schemas (its 3D
//!   panel draws it) and a compact `/frames` channel that is enough for a
//!   replay; [`read_recording`] reads it back;
//! - [`summary`]: the run's numbers, which `summary.<field>` expectations ask;
//! - [`report`]: a self-contained HTML page with the trajectory at full rate
//!   on a map and decimated plots;
//! - [`junit`]: one test case per expectation, for CI.
//!
//! What it must not know: how ticks are produced (the loop, the link, the
//! firmware), how expectations are evaluated, or anything that flows back
//! into the firmware. It only reads records, events and the world's layout.
//!
//! Invariants:
//! - memory is bounded whatever the run length: telemetry streams to disk,
//!   the summary keeps counters and a fixed histogram, the report decimates
//!   its time series online to a fixed number of buckets (its trajectory
//!   keeps a point per tick that moved, 16 bytes each);
//! - outputs are deterministic (same records, same bytes), except the
//!   wall-clock fields of the summary (`wall_s`, `real_time_factor`,
//!   `tick_ns`) and the report's table that shows them;
//! - no input, however malformed, makes this module panic: errors are
//!   [`RecordError`]s that name the file.
//!
//! [`TickRecord`]: crate::signals::TickRecord
//! [`Event`]: crate::signals::Event

mod decimate;
mod error;
pub mod junit;
pub mod population;
pub mod report;
pub mod scene;
pub mod storyline;
pub mod summary;
pub mod telemetry;

pub use error::RecordError;
pub use junit::write_junit;
pub use population::{PopulationBuilder, PopulationSummary};
pub use report::ReportBuilder;
pub use summary::{ExpectationResult, Summary, SummaryBuilder, TickNs};
pub use telemetry::{RecordedFrame, Recording, RunMeta, TelemetryWriter, read_recording};
