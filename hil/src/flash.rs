//! `rig flash` and `rig board-info`: thin wrappers over the vendor tools,
//! so the rig's one command line also puts the board image on a board.
//!
//! Why wrappers and not a flasher: espflash and probe-rs already speak the
//! ROM bootloader and the debug probes; the rig only chooses the image and
//! the chip, and turns a missing tool into an error that names its install
//! command. Board identity over the wire protocol (the agent's hello) is a
//! later step; `board-info` today is espflash's (chip, flash, MAC).
//!
//! What it must not know: the protocols of either tool (their output goes
//! straight to the terminal), or the command line.
//!
//! Invariants: nothing here panics; a missing tool and a failing tool both
//! mean [`exit::ENVIRONMENT`], a missing image [`exit::BAD_INPUT`].

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};

use crate::exit;

/// Chips `rig flash` knows a board image for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Chip {
    /// ESP32-C3 (firmware/esp32c3).
    Esp32c3,
}

/// The espflash release the board images are checked with (ci/install.sh).
pub const ESPFLASH_INSTALL: &str =
    "cargo install espflash --version 4.7.0 --locked --no-default-features --features cli";
/// probe-rs's command-line tools.
pub const PROBE_RS_INSTALL: &str = "cargo install probe-rs-tools --locked";

/// Why a flash or board-info did not happen.
#[derive(Debug, thiserror::Error)]
pub enum FlashError {
    /// The image to flash does not exist.
    #[error("{}: no such board image", path.display())]
    ImageMissing {
        /// The image's path.
        path: PathBuf,
        /// The command that builds it.
        build: &'static str,
    },
    /// The tool is not on `PATH`.
    #[error("`{tool}` is not installed")]
    ToolMissing {
        /// The program.
        tool: &'static str,
        /// Its install command.
        install: &'static str,
    },
    /// The tool could not be started for another reason.
    #[error("`{tool}` could not be started")]
    Spawn {
        /// The program.
        tool: &'static str,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The tool ran and failed (no board, wrong port, a busy port).
    #[error("`{tool}` failed ({status})")]
    ToolFailed {
        /// The program.
        tool: &'static str,
        /// How it ended.
        status: ExitStatus,
    },
}

impl FlashError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::ImageMissing { .. } => exit::BAD_INPUT,
            Self::ToolMissing { .. } | Self::Spawn { .. } | Self::ToolFailed { .. } => {
                exit::ENVIRONMENT
            }
        }
    }

    /// The fix to suggest.
    pub fn hint(&self) -> String {
        match self {
            Self::ImageMissing { build, .. } => format!("build it: {build}, or name an ELF"),
            Self::ToolMissing { install, .. } => format!("install it: {install}"),
            Self::Spawn { tool, .. } => format!("check that `{tool}` on PATH is executable"),
            Self::ToolFailed { .. } => {
                "check that the board is plugged in; name its port with --port (e.g. /dev/ttyACM0), or use --probe".into()
            }
        }
    }
}

/// One run of a vendor tool.
#[derive(Debug, PartialEq, Eq)]
pub struct Invocation {
    /// The program.
    pub tool: &'static str,
    /// Its install command, for the error when it is missing.
    pub install: &'static str,
    /// Its arguments.
    pub args: Vec<OsString>,
}

/// Where the chip's release image is built (firmware/esp32c3 is its own
/// workspace, so its target directory is its own unless CARGO_TARGET_DIR
/// moves it).
pub fn default_image(chip: Chip) -> PathBuf {
    let target_dir = std::env::var_os("CARGO_TARGET_DIR").map_or_else(
        || PathBuf::from(chip.crate_dir()).join("target"),
        PathBuf::from,
    );
    target_dir
        .join("riscv32imc-unknown-none-elf/release")
        .join(chip.image_name())
}

impl Chip {
    /// The chip's name for espflash and probe-rs.
    pub fn tool_name(self) -> &'static str {
        match self {
            Self::Esp32c3 => "esp32c3",
        }
    }

    fn crate_dir(self) -> &'static str {
        match self {
            Self::Esp32c3 => "firmware/esp32c3",
        }
    }

    fn image_name(self) -> &'static str {
        match self {
            Self::Esp32c3 => "emergent-esp32c3",
        }
    }

    fn build_command(self) -> &'static str {
        match self {
            Self::Esp32c3 => {
                "cargo build --release --target riscv32imc-unknown-none-elf --manifest-path firmware/esp32c3/Cargo.toml"
            }
        }
    }
}

/// The tool run that flashes `image`: espflash over `port` (or the port it
/// finds), or probe-rs through a debug probe.
#[must_use]
pub fn flash_invocation(chip: Chip, port: Option<&str>, probe: bool, image: &Path) -> Invocation {
    let mut args: Vec<OsString> = Vec::new();
    let (tool, install) = if probe {
        args.extend(["download", "--chip", chip.tool_name()].map(OsString::from));
        ("probe-rs", PROBE_RS_INSTALL)
    } else {
        args.extend(["flash", "--non-interactive", "--chip", chip.tool_name()].map(OsString::from));
        if let Some(port) = port {
            args.extend(["--port", port].map(OsString::from));
        }
        ("espflash", ESPFLASH_INSTALL)
    };
    args.push(image.as_os_str().to_owned());
    Invocation {
        tool,
        install,
        args,
    }
}

/// The tool run that shows the board on `port` (or the port espflash finds).
#[must_use]
pub fn board_info_invocation(port: Option<&str>) -> Invocation {
    let mut args: Vec<OsString> = ["board-info", "--non-interactive"]
        .map(OsString::from)
        .to_vec();
    if let Some(port) = port {
        args.extend(["--port", port].map(OsString::from));
    }
    Invocation {
        tool: "espflash",
        install: ESPFLASH_INSTALL,
        args,
    }
}

/// Runs `invocation` with the terminal attached.
pub fn run_tool(invocation: &Invocation) -> Result<(), FlashError> {
    let status = Command::new(invocation.tool)
        .args(&invocation.args)
        .status()
        .map_err(|source| match source.kind() {
            std::io::ErrorKind::NotFound => FlashError::ToolMissing {
                tool: invocation.tool,
                install: invocation.install,
            },
            _ => FlashError::Spawn {
                tool: invocation.tool,
                source,
            },
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(FlashError::ToolFailed {
            tool: invocation.tool,
            status,
        })
    }
}

/// `rig flash`: puts `image` (by default the chip's release image) on the
/// board over `port` (or the port espflash finds), or through a debug probe.
///
/// # Errors
/// [`FlashError::ImageMissing`] before any tool runs, or the tool's error.
pub fn flash(
    chip: Chip,
    port: Option<&str>,
    probe: bool,
    image: Option<PathBuf>,
) -> Result<(), FlashError> {
    let image = image.unwrap_or_else(|| default_image(chip));
    if !image.is_file() {
        return Err(FlashError::ImageMissing {
            path: image,
            build: chip.build_command(),
        });
    }
    run_tool(&flash_invocation(chip, port, probe, &image))
}

/// `rig board-info`: espflash's view of the board on `port`.
///
/// # Errors
/// The tool's error.
pub fn board_info(port: Option<&str>) -> Result<(), FlashError> {
    run_tool(&board_info_invocation(port))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(inv: &Invocation) -> Vec<&str> {
        inv.args.iter().filter_map(|a| a.to_str()).collect()
    }

    #[test]
    fn flashing_over_serial_names_the_chip_the_port_and_the_image() {
        let inv = flash_invocation(
            Chip::Esp32c3,
            Some("/dev/ttyACM0"),
            false,
            Path::new("a.elf"),
        );
        assert_eq!(inv.tool, "espflash");
        assert_eq!(
            strings(&inv),
            [
                "flash",
                "--non-interactive",
                "--chip",
                "esp32c3",
                "--port",
                "/dev/ttyACM0",
                "a.elf"
            ]
        );
    }

    #[test]
    fn flashing_through_a_probe_uses_probe_rs() {
        let inv = flash_invocation(Chip::Esp32c3, None, true, Path::new("a.elf"));
        assert_eq!(inv.tool, "probe-rs");
        assert_eq!(strings(&inv), ["download", "--chip", "esp32c3", "a.elf"]);
    }

    #[test]
    fn a_missing_tool_names_its_install_command_and_exits_3() {
        let inv = Invocation {
            tool: "emergent-no-such-flasher",
            install: ESPFLASH_INSTALL,
            args: Vec::new(),
        };
        let Err(e) = run_tool(&inv) else {
            panic!("a missing program ran");
        };
        assert!(matches!(e, FlashError::ToolMissing { .. }), "{e:?}");
        assert_eq!(e.exit_code(), exit::ENVIRONMENT);
        assert!(e.hint().contains("cargo install espflash"));
    }

    #[test]
    fn a_missing_image_is_bad_input_with_its_build_command() {
        let Err(e) = flash(
            Chip::Esp32c3,
            None,
            false,
            Some(PathBuf::from("/nonexistent/emergent-esp32c3")),
        ) else {
            panic!("a missing image flashed");
        };
        assert!(matches!(e, FlashError::ImageMissing { .. }), "{e:?}");
        assert_eq!(e.exit_code(), exit::BAD_INPUT);
        assert!(e.hint().contains("cargo build --release"));
    }

    #[test]
    fn board_info_passes_the_port() {
        let inv = board_info_invocation(Some("COM3"));
        assert_eq!(
            strings(&inv),
            ["board-info", "--non-interactive", "--port", "COM3"]
        );
    }
}
