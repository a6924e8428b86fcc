//! # emergent-hil
//!
//! The rig: it puts the organism's real firmware into the twin and runs a
//! life in lockstep virtual time, then shows and checks what happened.
//!
//! - [`scenario`]: TOML scenarios, validated with errors that name the file,
//!   line and key; [`expectation`]: the temporal predicates they assert;
//! - [`peripherals`] and [`body_adapter`]: virtual I²C devices, ADC
//!   channels, pins and PWM outputs backed by the twin's readings, read by
//!   the firmware's own drivers;
//! - [`link`]: where the firmware runs (native, a board emulator on a pty,
//!   QEMU, a serial port); [`backend`]: choosing and opening one;
//!   [`comparator`]: observer-side controllers in the firmware's place;
//! - [`lockstep`]: the loop, with brownouts, boots and rescues; [`life`]:
//!   life-state files; [`live`]: pacing and the live view (`--live`);
//! - [`record`]: telemetry (MCAP), `summary.json`, `report.html`,
//!   `junit.xml`; [`replay`];
//! - [`sweep`]: `rig sweep` and `rig merge`, experiments over seeds,
//!   conditions and designs;
//! - [`envelope`]: `rig dock-envelope`, the capture envelope of a dock
//!   design under a scripted straight driver;
//! - [`flash`]: `rig flash` and `rig board-info` over the vendor tools;
//! - [`progress`], [`error`] and [`exit`]: what every command shares;
//! - [`cli`]: the `rig` command, which only parses, calls the above,
//!   prints and maps results to exit codes.
//!
//! What it must not do: let anything but sensor frames reach the firmware.
//! Ground truth goes to recordings and expectations only.

pub mod atomic_file;
pub mod backend;
pub mod body_adapter;
pub mod cli;
pub mod comparator;
pub mod envelope;
pub mod error;
pub mod exit;
pub mod expectation;
pub mod flash;
pub mod input_file;
pub mod life;
pub mod link;
pub mod live;
pub mod lockstep;
pub mod peripherals;
pub mod progress;
pub mod record;
pub mod replay;
pub mod scenario;
pub mod signals;
pub mod sweep;
