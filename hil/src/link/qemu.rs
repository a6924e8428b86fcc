//! The QEMU backend: the RV32 board image (`firmware/qemu`, binary
//! `emergent-qemu`) booted in `qemu-system-riscv32 -machine virt` with
//! `-icount shift=0`, its UART on a pseudo-terminal, driven through the
//! serial link exactly as a real board is.
//!
//! The rig builds nothing at run time. It boots the image of `--backend qemu:IMAGE`, or
//! else at [`default_image`]: `$CARGO_TARGET_DIR` (or `target/`) +
//! `riscv32imc-unknown-none-elf/release/emergent-qemu`, which
//! `cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf`
//! writes.
//!
//! What it must not know: the wire format and the lockstep rules (the
//! serial link owns them); the organism.
//!
//! The image's defmt lines reach the rig's board logs: the serial link
//! decodes them with the image's own defmt table, and the boot lines that
//! arrive with the boot hello (which the link must not see) are handed to
//! it as stray bytes.
//!
//! Invariants: QEMU starts paused (`-S`) and runs only once the pty is
//! open, so no byte the board sends is lost; the QEMU process never
//! outlives the [`QemuBoard`] (killed and reaped on drop); a missing QEMU
//! is a [`QemuError::NotInstalled`] naming the package, never a panic.

use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use emergent_firmware::frame::SensorFrame;
use emergent_firmware::organism::OrganismConfig;

use super::serial::{SerialLink, SerialOptions};
use super::{Boot, Link, LinkError, TickAnswer};
use crate::body_adapter::{ACTUATORS, SENSORS};

/// The QEMU binary the backend runs.
pub const QEMU: &str = "qemu-system-riscv32";

/// The Debian/Ubuntu package that ships [`QEMU`].
pub const QEMU_PACKAGE: &str = "qemu-system-misc";

/// The image's path under a cargo target directory.
pub const IMAGE_IN_TARGET_DIR: &str = "riscv32imc-unknown-none-elf/release/emergent-qemu";

/// How long QEMU may take to report its pty and open its monitor.
const STARTUP: Duration = Duration::from_secs(10);

/// Why the QEMU board could not be started or steered.
#[derive(Debug, thiserror::Error)]
pub enum QemuError {
    /// `qemu-system-riscv32` is not on `PATH`.
    #[error("{QEMU} is not installed (apt-get install {QEMU_PACKAGE})")]
    NotInstalled,
    /// The board image does not exist.
    #[error(
        "{}: no board image; build it with `cargo build -p emergent-qemu --release --target riscv32imc-unknown-none-elf` or pass --backend qemu:IMAGE",
        .0.display()
    )]
    NoImage(PathBuf),
    /// QEMU could not be started.
    #[error("cannot start {QEMU}")]
    Spawn(#[source] std::io::Error),
    /// QEMU exited or stayed silent before reporting its pty.
    #[error("{QEMU} did not report its UART's pty: {0}")]
    NoPty(String),
    /// The UART's pty could not be opened.
    #[error("cannot open the board's pty {path}")]
    Pty {
        /// The pty.
        path: String,
        /// Why.
        source: serialport::Error,
    },
    /// The QEMU monitor could not be reached or written.
    #[error("the QEMU monitor at {} failed", path.display())]
    Monitor {
        /// Its socket.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Where the rig looks for the board image when no `--image` is given.
pub fn default_image() -> PathBuf {
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"));
    target_dir.join(IMAGE_IN_TARGET_DIR)
}

/// Whether [`QEMU`] can be run.
pub fn qemu_installed() -> bool {
    Command::new(QEMU)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// A running QEMU `virt` machine with the board image, paused until
/// [`QemuBoard::resume`].
pub struct QemuBoard {
    child: Child,
    pty: PathBuf,
    monitor: UnixStream,
    monitor_path: PathBuf,
    dir: PathBuf,
}

impl QemuBoard {
    /// Boots `image` paused, with the UART on a fresh pty.
    pub fn start(image: &Path) -> Result<Self, QemuError> {
        if !image.is_file() {
            return Err(QemuError::NoImage(image.to_path_buf()));
        }
        static RUNS: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "emergent-qemu-{}-{}",
            std::process::id(),
            RUNS.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).map_err(QemuError::Spawn)?;
        let monitor_path = dir.join("monitor.sock");
        let mut child = Command::new(QEMU)
            .args(["-machine", "virt", "-bios", "none", "-nographic"])
            .args(["-icount", "shift=0", "-S"])
            .args(["-chardev", "pty,id=u", "-serial", "chardev:u"])
            .arg("-monitor")
            .arg(format!("unix:{},server,nowait", monitor_path.display()))
            .arg("-kernel")
            .arg(image)
            .stdin(Stdio::null())
            // QEMU names the pty on stdout; its errors go to the rig's stderr.
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                let _ = std::fs::remove_dir_all(&dir);
                if e.kind() == std::io::ErrorKind::NotFound {
                    QemuError::NotInstalled
                } else {
                    QemuError::Spawn(e)
                }
            })?;
        let pty = match read_pty(&mut child) {
            Ok(p) => p,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                let _ = std::fs::remove_dir_all(&dir);
                return Err(e);
            }
        };
        let monitor = match connect(&monitor_path) {
            Ok(m) => m,
            Err(source) => {
                let _ = child.kill();
                let _ = child.wait();
                let _ = std::fs::remove_dir_all(&dir);
                return Err(QemuError::Monitor {
                    path: monitor_path,
                    source,
                });
            }
        };
        Ok(Self {
            child,
            pty,
            monitor,
            monitor_path,
            dir,
        })
    }

    /// The pty the board's UART is on.
    pub fn pty(&self) -> &Path {
        &self.pty
    }

    /// Lets the machine run (after the pty is open).
    pub fn resume(&mut self) -> Result<(), QemuError> {
        self.command("cont")
    }

    /// Freezes the machine: the supply fails.
    pub fn pause(&mut self) -> Result<(), QemuError> {
        self.command("stop")
    }

    /// Reboots the machine from the image and lets it run: RAM starts over
    /// (the loader rewrites the image, riscv-rt zeroes `.bss`).
    pub fn reboot(&mut self) -> Result<(), QemuError> {
        self.command("system_reset")?;
        self.command("cont")
    }

    fn command(&mut self, line: &str) -> Result<(), QemuError> {
        writeln!(self.monitor, "{line}")
            .and_then(|()| self.monitor.flush())
            .map_err(|source| QemuError::Monitor {
                path: self.monitor_path.clone(),
                source,
            })
    }
}

impl Drop for QemuBoard {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Reads QEMU's stdout until it names the pty of chardev `u`.
fn read_pty(child: &mut Child) -> Result<PathBuf, QemuError> {
    let Some(stdout) = child.stdout.take() else {
        return Err(QemuError::NoPty("no stdout".into()));
    };
    let (tx, rx) = std::sync::mpsc::channel();
    // A reader thread, so a QEMU that prints nothing cannot hang the rig;
    // it keeps draining stdout for the machine's life.
    std::thread::spawn(move || {
        let mut sent = false;
        let mut seen = String::new();
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if !sent {
                if let Some(path) = line
                    .split("redirected to ")
                    .nth(1)
                    .and_then(|rest| rest.split_whitespace().next())
                {
                    sent = tx.send(Ok(PathBuf::from(path))).is_ok();
                } else {
                    seen.push_str(&line);
                    seen.push(' ');
                }
            }
        }
        if !sent {
            let _ = tx.send(Err(seen));
        }
    });
    match rx.recv_timeout(STARTUP) {
        Ok(Ok(path)) => Ok(path),
        Ok(Err(said)) => Err(QemuError::NoPty(if said.is_empty() {
            "it exited".into()
        } else {
            said
        })),
        Err(_) => Err(QemuError::NoPty(format!(
            "nothing within {} s",
            STARTUP.as_secs()
        ))),
    }
}

/// Connects to the monitor socket, which QEMU may create a moment later.
fn connect(path: &Path) -> std::io::Result<UnixStream> {
    let deadline = Instant::now() + STARTUP;
    loop {
        match UnixStream::connect(path) {
            Ok(s) => return Ok(s),
            Err(e) if Instant::now() >= deadline => return Err(e),
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// Read timeout of the pty: short, as the serial link expects, so its
/// reply deadlines are kept closely.
const PTY_POLL: Duration = Duration::from_millis(5);

/// How long the pty must stay quiet after a boot before the host speaks.
const BOOT_QUIET: Duration = Duration::from_millis(100);

/// The pty, shared between the serial link (which talks through it) and
/// the QEMU link (which drains the boot hello before the link asks for its
/// own, so an unasked-for hello is never taken for a board reset later).
#[derive(Clone)]
struct SharedPty(Arc<Mutex<Box<dyn serialport::SerialPort>>>);

impl SharedPty {
    fn with<T>(
        &self,
        f: impl FnOnce(&mut Box<dyn serialport::SerialPort>) -> std::io::Result<T>,
    ) -> std::io::Result<T> {
        let mut port = self
            .0
            .lock()
            .map_err(|_| std::io::Error::other("the pty's lock is poisoned"))?;
        f(&mut port)
    }

    /// Reads what the board says until it is quiet for [`BOOT_QUIET`],
    /// and returns it.
    fn drain(&self) -> Vec<u8> {
        let mut said = Vec::new();
        let mut quiet_since = Instant::now();
        let mut buf = [0u8; 256];
        while quiet_since.elapsed() < BOOT_QUIET {
            match self.with(|p| p.read(&mut buf)) {
                Ok(n) if n > 0 => {
                    said.extend_from_slice(&buf[..n]);
                    quiet_since = Instant::now();
                }
                Ok(_) => {}
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
                    ) => {}
                Err(_) => break,
            }
        }
        said
    }
}

impl Read for SharedPty {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.with(|p| p.read(buf))
    }
}

impl Write for SharedPty {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.with(|p| p.write(buf))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.with(|p| p.flush())
    }
}

/// The board image in QEMU, through the serial link. A power cut freezes
/// the machine; power returning reboots it from the image (RAM lost), and
/// the serial link restores the life it keeps.
pub struct QemuLink {
    // Field order is drop order: the link lets go of the pty before QEMU
    // is killed.
    serial: SerialLink,
    pty: SharedPty,
    board: QemuBoard,
}

impl QemuLink {
    /// Boots `image` in QEMU and opens the serial link on its UART, with
    /// the image's defmt table for its log lines (none if it has none).
    pub fn start(image: &Path, options: SerialOptions) -> Result<Self, LinkError> {
        let table = super::board_log::load_table(image).ok();
        let mut board = QemuBoard::start(image)?;
        let path = board.pty().to_string_lossy().into_owned();
        let port = serialport::new(&path, 115_200)
            .timeout(PTY_POLL)
            .open()
            .map_err(|source| QemuError::Pty { path, source })?;
        let pty = SharedPty(Arc::new(Mutex::new(port)));
        board.resume()?;
        let boot_chatter = pty.drain();
        let mut serial = SerialLink::over(Box::new(pty.clone()), options)?;
        if let Some(table) = table {
            serial.set_defmt_table(table);
        }
        serial.note_stray_bytes(&boot_chatter);
        Ok(Self { serial, pty, board })
    }

    /// The serial link, for its counters and the board's hello.
    pub fn serial(&self) -> &SerialLink {
        &self.serial
    }
}

impl Link for QemuLink {
    fn configure(
        &mut self,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Boot, LinkError> {
        self.serial.configure(config)
    }

    fn tick(&mut self, frame: &SensorFrame<SENSORS>) -> Result<TickAnswer, LinkError> {
        self.serial.tick(frame)
    }

    fn power_off(&mut self) {
        // A monitor that fails here fails again on power-on, which reports it.
        let _ = self.board.pause();
        self.serial.power_off();
    }

    fn power_on(&mut self) -> Result<Boot, LinkError> {
        self.board.reboot()?;
        let boot_chatter = self.pty.drain();
        self.serial.note_stray_bytes(&boot_chatter);
        self.serial.power_on()
    }

    fn life_state(&mut self) -> Result<Vec<u8>, LinkError> {
        self.serial.life_state()
    }

    fn restore_life(&mut self, blob: &[u8]) -> Result<(), LinkError> {
        self.serial.restore_life(blob)
    }

    fn serial_stats(&self) -> Option<super::serial::SerialStats> {
        self.serial.serial_stats()
    }

    fn take_board_logs(&mut self) -> Vec<crate::signals::BoardLog> {
        self.serial.take_board_logs()
    }
}
