//! Where a run's firmware runs (`--backend`), and opening its link.
//!
//! What it does: parses a backend (`native`, `board-emu`, `qemu[:IMAGE]`,
//! `serial:PORT[@BAUD]`), checks the link budget of a serial line, and
//! opens the link: the firmware compiled for the host (or an
//! observer-side comparator in its place), the board agent on a pty in a
//! thread of this process, the RV32 image in QEMU, or a board on a port.
//!
//! What it must not know: the command line, or what runs over the link.
//!
//! Invariants: an [`OpenedLink`] drops its link before the board emulator
//! the link talks to; a comparator never runs anywhere but on the host.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::error::RigError;
use crate::flash::{self, Chip};
use crate::link::Link;
use crate::link::board_emu::BoardEmu;
use crate::link::board_log;
use crate::link::budget::LinkBudget;
use crate::link::faults::FaultyStream;
use crate::link::native::NativeLink;
use crate::link::qemu::{self, QemuLink};
use crate::link::serial::{self, ByteStream, Eager, PTY_SPIN, SerialLink, SerialOptions};
use crate::scenario::{Scenario, scenario_stream_seed};

/// The baud rate of `serial:PORT` without `@BAUD`.
pub const DEFAULT_BAUD: u32 = 115_200;

/// Where `rig run` runs the firmware.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The firmware core compiled for the host.
    Native,
    /// The board agent on a pty pair, in a thread of this process.
    BoardEmu,
    /// The RV32 board image in QEMU `virt`: `qemu` boots the image at
    /// [`qemu::default_image`], `qemu:IMAGE` another one.
    Qemu {
        /// The image, if not the default.
        image: Option<PathBuf>,
    },
    /// A board on a serial port.
    Serial {
        /// The port's path.
        port: String,
        /// Bits per second.
        baud: u32,
    },
}

impl Backend {
    /// The backend as `--backend` writes it, with the defaults filled in.
    pub fn label(&self) -> String {
        match self {
            Self::Native => "native".into(),
            Self::BoardEmu => "board-emu".into(),
            Self::Qemu { image: None } => "qemu".into(),
            Self::Qemu { image: Some(image) } => format!("qemu:{}", image.display()),
            Self::Serial { port, baud } => format!("serial:{port}@{baud}"),
        }
    }

    /// Parses `native`, `board-emu`, `qemu[:IMAGE]` or `serial:PORT[@BAUD]`.
    ///
    /// # Errors
    /// [`RigError::Backend`] naming the text and the backends there are.
    pub fn parse(text: &str) -> Result<Self, RigError> {
        let bad = || {
            RigError::Backend(format!(
                "`{text}` is not a backend; backends: native, board-emu, qemu[:IMAGE], serial:PORT[@BAUD]"
            ))
        };
        match text {
            "native" => Ok(Self::Native),
            "board-emu" => Ok(Self::BoardEmu),
            "qemu" => Ok(Self::Qemu { image: None }),
            _ if text.starts_with("qemu:") => Ok(Self::Qemu {
                image: Some(text.trim_start_matches("qemu:").into()),
            }),
            _ => {
                let spec = text.strip_prefix("serial:").ok_or_else(bad)?;
                let (port, baud) = match spec.rsplit_once('@') {
                    Some((port, baud)) => (port, baud.parse().map_err(|_| bad())?),
                    None => (spec, DEFAULT_BAUD),
                };
                if port.is_empty() || baud == 0 {
                    return Err(bad());
                }
                Ok(Self::Serial {
                    port: port.into(),
                    baud,
                })
            }
        }
    }
}

/// What the lockstep of `scenario` asks of `backend`'s serial line, if it
/// has one with a baud rate (a pty or QEMU has none): the budget, to be
/// shown, when it fits.
///
/// # Errors
/// [`RigError::LinkBudget`] when the run would use more than half the
/// line; a scenario error if its body does not resolve.
pub fn check_link_budget(
    scenario: &Scenario,
    backend: &Backend,
) -> Result<Option<LinkBudget>, RigError> {
    let Backend::Serial { baud, .. } = backend else {
        return Ok(None);
    };
    let config = scenario
        .config::<{ crate::body_adapter::SENSORS }, { crate::body_adapter::ACTUATORS }>()?;
    let budget = LinkBudget::new(
        config.schema.sensors.len(),
        config.schema.actuators.len(),
        scenario.run.tick_hz,
        *baud,
    );
    if budget.fits() {
        Ok(Some(budget))
    } else {
        Err(RigError::LinkBudget {
            utilisation_pct: budget.utilisation() * 100.0,
            baud: *baud,
            tick_hz: budget.tick_hz,
        })
    }
}

/// An open link, and the board emulator at its other end if the backend
/// started one.
pub struct OpenedLink {
    /// The link the lockstep talks to.
    pub link: Box<dyn Link>,
    /// The board agent serving it, for `board-emu`. Declared after `link`
    /// so that it drops after it: the emulator outlives the link that
    /// talks to it.
    pub emulator: Option<BoardEmu>,
}

/// The link of `backend` for `scenario`. A board on a serial port gets the
/// defmt table of `defmt_elf`, else of the ESP32-C3 image `rig flash` would
/// flash, if it is built.
///
/// # Errors
/// [`RigError::Backend`] for a comparator off the host; a port, emulator,
/// QEMU, defmt-table or link error otherwise.
pub fn open_link(
    scenario: &Scenario,
    backend: &Backend,
    defmt_elf: Option<PathBuf>,
) -> Result<OpenedLink, RigError> {
    if scenario.run.controller.is_comparator() && *backend != Backend::Native {
        return Err(RigError::Backend(format!(
            "controller `{}` is an observer-side comparator: it runs on the host only",
            scenario.run.controller.name()
        )));
    }
    let snapshot_every_ticks = scenario.run.snapshot_every_ticks();
    // QEMU keeps the default, longer timeout: its guest is slower than a
    // pty and shares the host's cores.
    let options = SerialOptions {
        snapshot_every_ticks,
        ..SerialOptions::default()
    };
    let alone = |link: Box<dyn Link>| OpenedLink {
        link,
        emulator: None,
    };
    if scenario.faults.is_some() && !matches!(backend, Backend::BoardEmu | Backend::Serial { .. }) {
        return Err(RigError::FaultsNeedALine {
            backend: backend.label(),
        });
    }
    // The port as the link sees it: through the scenario's faults, if any.
    let line =
        |port: Box<dyn ByteStream>, reset_button: Option<Arc<AtomicBool>>| -> Box<dyn ByteStream> {
            match scenario.faults {
                Some(plan) => Box::new(FaultyStream::new(
                    port,
                    plan,
                    scenario_stream_seed(scenario.run.seed, "fault"),
                    reset_button,
                )),
                None => port,
            }
        };
    Ok(match backend {
        Backend::Native => alone(native_link(scenario)?),
        Backend::BoardEmu => {
            let (host, board) = serialport::TTYPort::pair().map_err(|e| RigError::Port {
                port: "a new pty pair".into(),
                source: e,
            })?;
            // Both ends of the pty read eagerly: a lockstep exchange is
            // quicker than a sleeping reader's wakeup.
            let emulator = BoardEmu::spawn(Eager::new(Box::new(board), PTY_SPIN)?)?;
            let stream = line(
                Box::new(Eager::new(Box::new(host), PTY_SPIN)?),
                Some(emulator.reset_button()),
            );
            let options = SerialOptions::fitted(None, snapshot_every_ticks);
            OpenedLink {
                link: Box::new(SerialLink::over(stream, options)?),
                emulator: Some(emulator),
            }
        }
        Backend::Qemu { image } => {
            let image = image.clone().unwrap_or_else(qemu::default_image);
            alone(Box::new(QemuLink::start(&image, options)?))
        }
        Backend::Serial { port, baud } => {
            let opened = serialport::new(port, *baud)
                .open()
                .map_err(|e| RigError::Port {
                    port: port.clone(),
                    source: e,
                })?;
            let elf = defmt_elf
                .or_else(|| Some(flash::default_image(Chip::Esp32c3)).filter(|p| p.is_file()));
            let table = match elf {
                Some(path) => Some(
                    board_log::load_table(&path)
                        .map_err(|reason| RigError::DefmtElf { path, reason })?,
                ),
                None => None,
            };
            let options = SerialOptions::fitted(Some(*baud), snapshot_every_ticks);
            let spin = serial::spin_for(port);
            let mut link =
                SerialLink::over(line(Box::new(Eager::new(opened, spin)?), None), options)?;
            // A board on USB that re-enumerates comes back under its name
            // (without the scenario's [faults]: they were for the first).
            let (name, baud) = (port.clone(), *baud);
            link.set_reconnect(Box::new(move || {
                let port = serialport::new(&name, baud)
                    .open()
                    .map_err(std::io::Error::other)?;
                let port = Eager::new(port, spin).map_err(std::io::Error::other)?;
                Ok(Box::new(port) as Box<dyn ByteStream>)
            }));
            if let Some(table) = table {
                link.set_defmt_table(table);
            }
            alone(Box::new(link))
        }
    })
}

/// The link for `scenario` on the host: its comparator if it names one,
/// else the firmware compiled for the host.
///
/// # Errors
/// A link error if the native firmware cannot be set up.
pub fn native_link(scenario: &Scenario) -> Result<Box<dyn Link>, RigError> {
    let seed = scenario_stream_seed(scenario.run.seed, "comparator");
    match crate::comparator::comparator_link(scenario.run.controller, seed) {
        Some(link) => Ok(link),
        None => Ok(Box::new(NativeLink::new(
            scenario.run.snapshot_every_ticks(),
        )?)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backends_parse_with_their_defaults_and_label_back() {
        for (text, label) in [
            ("native", "native"),
            ("board-emu", "board-emu"),
            ("qemu", "qemu"),
            ("qemu:/tmp/image.elf", "qemu:/tmp/image.elf"),
            ("serial:/dev/ttyUSB0", "serial:/dev/ttyUSB0@115200"),
            ("serial:COM3@921600", "serial:COM3@921600"),
        ] {
            let backend = Backend::parse(text).expect(text);
            assert_eq!(backend.label(), label);
        }
    }

    #[test]
    fn a_bad_backend_names_the_backends_there_are() {
        for text in [
            "",
            "serial:",
            "serial:/dev/tty@0",
            "serial:/dev/tty@fast",
            "usb",
        ] {
            let Err(e) = Backend::parse(text) else {
                panic!("{text:?} parsed as a backend");
            };
            assert!(e.to_string().contains("backends: native"), "{e}");
        }
    }
}
