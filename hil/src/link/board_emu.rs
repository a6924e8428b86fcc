//! The board emulator: the firmware's own board-side [`Agent`] run as a host
//! process on a byte stream (a pseudo-terminal), so the serial path is
//! exercised end to end without hardware.
//!
//! What it must not know: the host's lockstep rules or the twin. It is a
//! board: it announces itself, answers frames and measures nothing
//! ([`NoTickCost`]). It logs through the host's `log` facade what a board
//! image says in defmt (up, bad frames, refusals); the rig's run needs no
//! logger, so without one these lines go nowhere.
//!
//! Invariants: the agent is the firmware's, unchanged; a reset request
//! (see [`BoardEmu::reset`]) rebuilds it from nothing, as a power-on reset
//! of a real board loses its RAM and its configuration; the emulator stops
//! when its port closes or its handle is dropped, never by a panic.

use std::io::{ErrorKind, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use emergent_firmware::agent::{Agent, AgentError, NoTickCost, Remark, ServeHooks};
use emergent_firmware::{life_state, wire};

use super::native::{CAPACITY, NativeOrganism};
use super::serial::ByteStream;
use crate::body_adapter::{ACTUATORS, SENSORS};

/// The stack of the emulator's thread: the agent keeps a configuration
/// buffer and a staging configuration inline, as a board keeps them in RAM.
const STACK_BYTES: usize = 16 * 1024 * 1024;

/// Adapts a std byte stream with read timeouts to the `embedded-io` traits
/// the agent speaks: readiness is "a read within the timeout got bytes".
struct EmbeddedPort<T> {
    inner: T,
    buf: [u8; 64],
    at: usize,
    len: usize,
    /// A pty's master reads EIO while no one holds the other end open: the
    /// board waits for a host rather than stopping.
    tolerate_no_peer: bool,
}

/// The `embedded-io` kind of a std I/O error kind.
fn port_error(kind: ErrorKind) -> embedded_io::ErrorKind {
    match kind {
        ErrorKind::TimedOut => embedded_io::ErrorKind::TimedOut,
        ErrorKind::BrokenPipe => embedded_io::ErrorKind::BrokenPipe,
        _ => embedded_io::ErrorKind::Other,
    }
}

type PortErrorKind = embedded_io::ErrorKind;

impl<T> embedded_io::ErrorType for EmbeddedPort<T> {
    type Error = PortErrorKind;
}

impl<T: Read> embedded_io::ReadReady for EmbeddedPort<T> {
    fn read_ready(&mut self) -> Result<bool, PortErrorKind> {
        if self.at < self.len {
            return Ok(true);
        }
        match self.inner.read(&mut self.buf) {
            Ok(0) => Err(port_error(ErrorKind::UnexpectedEof)),
            Ok(n) => {
                self.at = 0;
                self.len = n;
                Ok(true)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) =>
            {
                Ok(false)
            }
            Err(_) if self.tolerate_no_peer => {
                std::thread::sleep(std::time::Duration::from_millis(20));
                Ok(false)
            }
            Err(e) => Err(port_error(e.kind())),
        }
    }
}

impl<T: Read> embedded_io::Read for EmbeddedPort<T> {
    fn read(&mut self, out: &mut [u8]) -> Result<usize, PortErrorKind> {
        if self.at == self.len && !embedded_io::ReadReady::read_ready(self)? {
            return Ok(0);
        }
        let n = out.len().min(self.len - self.at);
        out[..n].copy_from_slice(&self.buf[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

impl<T: Write> embedded_io::Write for EmbeddedPort<T> {
    fn write(&mut self, bytes: &[u8]) -> Result<usize, PortErrorKind> {
        self.inner.write(bytes).map_err(|e| port_error(e.kind()))
    }

    fn flush(&mut self) -> Result<(), PortErrorKind> {
        self.inner.flush().map_err(|e| port_error(e.kind()))
    }
}

/// Why the emulator stopped.
#[derive(Debug, thiserror::Error)]
pub enum BoardEmuError {
    /// The port failed or closed.
    #[error("the board's port failed: {0:?}")]
    Port(AgentError),
    /// The emulator's thread could not be started.
    #[error("the board emulator could not start")]
    Spawn(#[source] std::io::Error),
}

/// The emulator's hooks: remarks go to the host's `log` facade, and the
/// stop and reset flags end a power-on between polls.
struct EmuHooks<'f> {
    stop: &'f AtomicBool,
    reset: &'f AtomicBool,
    tolerate_no_peer: bool,
}

impl<IO> ServeHooks<IO> for EmuHooks<'_> {
    fn remark(&mut self, remark: Remark) {
        match remark {
            Remark::BadFrame { error, so_far } => {
                log::warn!("board emulator: bad frame dropped ({error:?}; {so_far} so far)")
            }
            Remark::Refused(code) => log::warn!("board emulator: refused a message: {code:?}"),
            Remark::Unencodable => log::error!("board emulator: an answer did not encode"),
        }
    }

    fn between_polls<const S: usize, const A: usize, const C: usize>(
        &mut self,
        _: &mut Agent<'_, S, A, C>,
        _: &mut IO,
    ) -> bool {
        !self.stop.load(Ordering::Relaxed) && !self.reset.load(Ordering::Relaxed)
    }

    /// Waiting for a host, a port with no one at the other end fails
    /// reads and writes alike (a pty master reads and writes EIO once its
    /// host closes): the answer is lost, as on a board whose cable was
    /// pulled, and the agent serves the next host.
    fn gives_up_on(&mut self, error: &AgentError) -> bool {
        !(self.tolerate_no_peer
            && matches!(
                error,
                AgentError::EndOfStream
                    | AgentError::Read(_)
                    | AgentError::Write(_)
                    | AgentError::WriteZero
            ))
    }
}

/// Runs the agent on `port` until `stop` is set or the port fails. With
/// `tolerate_no_peer`, read errors mean "no host yet" (a pty master whose
/// other end is closed) and the board keeps waiting.
pub fn serve(
    port: impl ByteStream,
    stop: &AtomicBool,
    reset: &AtomicBool,
    tolerate_no_peer: bool,
) -> Result<(), BoardEmuError> {
    let mut io = EmbeddedPort {
        inner: port,
        buf: [0; 64],
        at: 0,
        len: 0,
        tolerate_no_peer,
    };
    let mut snapshot = vec![0u8; life_state::max_blob_len(SENSORS, ACTUATORS, CAPACITY)];
    let mut meter = NoTickCost;
    let mut hooks = EmuHooks {
        stop,
        reset,
        tolerate_no_peer,
    };
    while !stop.load(Ordering::Relaxed) {
        // A fresh organism and agent per power-on: nothing survives a reset.
        let mut organism: Box<NativeOrganism> = Box::new(NativeOrganism::new());
        let mut agent = Box::new(Agent::new(&mut *organism, &mut snapshot));
        reset.store(false, Ordering::Relaxed);
        log::info!("board emulator up: protocol {}", wire::PROTOCOL_VERSION);
        agent
            .serve(&mut io, &mut meter, &mut hooks)
            .map_err(BoardEmuError::Port)?;
    }
    Ok(())
}

/// A board emulator running in a thread of this process.
pub struct BoardEmu {
    stop: Arc<AtomicBool>,
    reset: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), BoardEmuError>>>,
}

impl BoardEmu {
    /// Starts the agent on `port` (the board's end of a pty pair).
    pub fn spawn(port: impl ByteStream + 'static) -> Result<Self, BoardEmuError> {
        let stop = Arc::new(AtomicBool::new(false));
        let reset = Arc::new(AtomicBool::new(false));
        let (s, r) = (stop.clone(), reset.clone());
        let thread = std::thread::Builder::new()
            .name("board-emu".into())
            .stack_size(STACK_BYTES)
            .spawn(move || serve(port, &s, &r, false))
            .map_err(BoardEmuError::Spawn)?;
        Ok(Self {
            stop,
            reset,
            thread: Some(thread),
        })
    }

    /// A handle that resets the board when set, as a reset button does:
    /// RAM and configuration are lost and the board says hello again.
    pub fn reset_button(&self) -> Arc<AtomicBool> {
        self.reset.clone()
    }

    /// Presses the reset button.
    pub fn reset(&self) {
        self.reset.store(true, Ordering::Relaxed);
    }

    /// Whether the emulator has stopped (its port closed or failed).
    pub fn stopped(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }
}

impl Drop for BoardEmu {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Runs the agent on `port` in the foreground (on a thread with a board's
/// worth of stack) until the port fails; see [`serve`].
pub fn run_on(
    port: impl ByteStream + 'static,
    tolerate_no_peer: bool,
) -> Result<(), BoardEmuError> {
    let thread = std::thread::Builder::new()
        .name("board-emu".into())
        .stack_size(STACK_BYTES)
        .spawn(move || {
            let (stop, reset) = (AtomicBool::new(false), AtomicBool::new(false));
            serve(port, &stop, &reset, tolerate_no_peer)
        })
        .map_err(BoardEmuError::Spawn)?;
    thread
        .join()
        .unwrap_or(Err(BoardEmuError::Port(AgentError::EndOfStream)))
}
