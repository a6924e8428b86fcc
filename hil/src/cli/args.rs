//! The `rig` command line: definitions only, no logic.
//!
//! The doc comments here are `rig --help`'s text, written for a terminal
//! (`[default: …]`, `qemu[:IMAGE]`, `<scenario name>`), so rustdoc's link
//! and HTML checks do not apply to them.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use std::num::NonZeroUsize;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::flash::Chip;

/// Runs the organism firmware in its digital twin.
#[derive(Debug, Parser)]
#[command(name = "rig", version, about)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The rig's commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario and write summary.json, telemetry.mcap, report.html and junit.xml.
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Output directory [default: out/<scenario name>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the scenario's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override the scenario's duration, simulated seconds.
        #[arg(long = "duration-s")]
        duration_s: Option<f64>,
        /// Start from this life-state file (if it exists) and save the life back to it;
        /// for a world that places its robots, a folder of one life per robot, `<id>.bin`.
        #[arg(long)]
        life: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        /// Where the firmware runs: native, board-emu (the board agent on a pty in this process), qemu[:IMAGE] (the RV32 image in QEMU; default image under $CARGO_TARGET_DIR or target/, riscv32imc-unknown-none-elf/release/emergent-qemu), or serial:PORT[@BAUD].
        #[arg(long, default_value = "native")]
        backend: String,
        /// The ELF the board on `serial:PORT` runs, to decode its defmt log lines [default: the ESP32-C3 release image `rig flash` writes, if built].
        #[arg(long = "defmt-elf")]
        defmt_elf: Option<PathBuf>,
        /// Serve the run live over the Foxglove WebSocket protocol (open it in Foxglove with docs/foxglove-layout.json); on loopback unless another address is named.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
        live: Option<std::net::SocketAddr>,
        /// Simulated seconds per wall second: a factor (1, 10, 0.5) or `max` [default: 1 with --live, else max].
        #[arg(long)]
        speed: Option<crate::live::Speed>,
    },
    /// Validate a scenario without running it.
    Check {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
    /// Feed a recording's sensor frames back to the firmware and verify its actions.
    Replay {
        /// A telemetry.mcap written by `rig run`.
        recording: PathBuf,
    },
    /// Flash the board image with espflash (serial) or probe-rs (debug probe).
    Flash {
        /// The board's chip.
        #[arg(long, value_enum)]
        chip: Chip,
        /// Serial port of the board [default: the one espflash finds].
        #[arg(long, conflicts_with = "probe")]
        port: Option<String>,
        /// Flash through a debug probe (probe-rs) instead of the serial port.
        #[arg(long)]
        probe: bool,
        /// The ELF to flash [default: the chip's release image, see firmware/esp32c3].
        image: Option<PathBuf>,
    },
    /// Show the connected board's chip, flash and MAC (espflash board-info).
    BoardInfo {
        /// Serial port of the board [default: the one espflash finds].
        #[arg(long)]
        port: Option<String>,
    },
    /// Run the firmware's board agent on a pseudo-terminal, as a board would on its UART.
    BoardEmu {
        /// A tty to serve [default: a new pty pair; the path to connect to is printed].
        #[arg(long)]
        port: Option<PathBuf>,
    },
    /// Run a sweep: a scenario over seeds × conditions × axis values, one row per run in OUT/rows/; a second call resumes.
    Sweep {
        /// The sweep file (TOML), e.g. sweeps/emergence.toml.
        sweep: PathBuf,
        /// The sweep's folder.
        #[arg(long)]
        out: PathBuf,
        /// Runs at once [default: the number of cores].
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only part i of n (1-based), e.g. 2/3; runs are dealt round-robin.
        #[arg(long, default_value = "1/1")]
        shard: String,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge sweep folders (whole sweeps or their shards) into table.csv, table.json, table.md and report.html.
    Merge {
        /// The folders `rig sweep --out` wrote.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the table and report go.
        #[arg(long)]
        out: PathBuf,
    },
    /// Map a dock design's capture envelope: straight approaches over offset × heading × speed.
    DockEnvelope(DockEnvelopeArgs),
    /// Life-state files.
    Life {
        /// What to do with it.
        #[command(subcommand)]
        command: LifeCommand,
    },
}

/// `rig life …`
#[derive(Debug, Subcommand)]
pub enum LifeCommand {
    /// Show version, age, fingerprint, memory fill and physiology.
    Inspect {
        /// The life-state file.
        path: PathBuf,
    },
}

/// `rig dock-envelope DOCK.toml [--compare OTHER.toml] [--out DIR]`.
#[derive(Debug, clap::Args)]
pub struct DockEnvelopeArgs {
    /// The dock design (TOML), e.g. docks/default.toml.
    pub design: PathBuf,
    /// A second design, run on the first one's grid and drawn beside it.
    #[arg(long)]
    pub compare: Option<PathBuf>,
    /// Output directory [default: out/dock-envelope-<design name>/].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Approaches run at once [default: the number of cores].
    #[arg(long)]
    pub jobs: Option<NonZeroUsize>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}
