//! The serial backend: the firmware's board-side agent at the far end of a
//! byte stream (a UART, a pseudo-terminal to `rig board-emu` or QEMU), driven
//! in lockstep through the wire messages of [`emergent_firmware::wire`].
//!
//! What it must not know: what is at the far end, or the organism's state.
//! It sees only frames, and keeps the last life-state snapshot on the host
//! (the board holds at most one blob, and loses it with its RAM).
//!
//! Lockstep rules, mirroring the agent's (see [`emergent_firmware::agent`]):
//! - each tick sends one sensor frame with the next `seq` and waits for the
//!   action frame of that `seq`; actions of other `seq`s are late answers to
//!   retransmissions and are dropped;
//! - a timeout, a frame that does not decode, or the board's `BadFrame`
//!   answer retransmits the same frame; the board answers a repeated `seq`
//!   from its cache, so a retransmission never ticks the organism twice;
//! - an unexpected hello (the board reset) makes the host reconfigure the
//!   board if it lost its configuration, put the last snapshot back, reset it
//!   with `restore_snapshot`, and send the current frame again;
//! - a board that gives no answer, or only damaged ones, for
//!   [`SerialOptions::give_up_after_ms`] of one exchange, or a port that
//!   fails, is a [`LinkError`], never a hang;
//! - large payloads (the configuration, snapshots both ways) travel in
//!   chunks whose length follows the line: halved after each failed
//!   attempt (down to [`MIN_CHUNK_LEN`]), doubled after each that gets
//!   through (up to [`CHUNK_LEN`]), so a damaged line still moves them;
//! - log lines and defmt frames may arrive between any two answers; they
//!   are kept, and decoded (with the defmt table, if one was given) when
//!   [`Link::take_board_logs`] asks for them.
//!
//! Invariants: wall time is read only for reply deadlines, so timeouts
//! change how long a run takes, never its action stream; every message the
//! host sends fits [`MAX_FRAME_LEN`]; nothing here panics on board input.

use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

use emergent_firmware::agent::{Accumulated, FrameAccumulator, Transfer, TransferStep};
use emergent_firmware::frame::SensorFrame;
use emergent_firmware::life_state;
use emergent_firmware::organism::OrganismConfig;
use emergent_firmware::organism::health::MemoryHealth;
use emergent_firmware::wire::{
    self, ActionFrameMsg, BoardMessage, CHUNK_LEN, ErrorCode, Hello, HostMessage, LogLevel,
    MAX_CONFIG_LEN, MAX_FRAME_LEN, SensorFrameMsg, TransferChunk,
};

use super::{Boot, Link, LinkError, TickAnswer, board_log};
use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::signals::BoardLog;

/// A bidirectional byte stream whose reads give up after a short timeout
/// (returning [`ErrorKind::TimedOut`] or [`ErrorKind::WouldBlock`]) rather
/// than block for ever: a serial port, a pty, or a fault-injecting wrapper.
pub trait ByteStream: Read + Write + Send {}

impl<T: Read + Write + Send + ?Sized> ByteStream for T {}

/// How patient the host is with the board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SerialOptions {
    /// How long to wait for an answer before retransmitting, milliseconds.
    /// A damaged answer is sent for again at once; only a lost one waits
    /// this long, so it is fitted to the line ([`Self::fitted`]).
    pub reply_timeout_ms: u64,
    /// How long one exchange may go without progress before the board
    /// counts as lost, milliseconds.
    pub give_up_after_ms: u64,
    /// How long a port that went away (a pulled cable, a board that
    /// re-enumerates) may stay away before the run ends, milliseconds; 0
    /// ends it at once.
    pub replug_wait_ms: u64,
    /// Ticks between the host's life-state snapshots (the scenario's
    /// snapshot period); a board reset falls back to the latest one.
    pub snapshot_every_ticks: u32,
}

impl Default for SerialOptions {
    fn default() -> Self {
        Self {
            reply_timeout_ms: 200,
            give_up_after_ms: 5_000,
            replug_wait_ms: 0,
            snapshot_every_ticks: 600,
        }
    }
}

impl SerialOptions {
    /// Options whose reply timeout fits a line of `baud` (`None`: a
    /// pseudo-terminal, as fast as memory): 10 ms for the board to answer
    /// plus twice the time the largest frame takes there and back; a port
    /// that goes away may come back within 30 s.
    pub fn fitted(baud: Option<u32>, snapshot_every_ticks: u32) -> Self {
        let wire_ms = baud.map_or(0, |baud| {
            let bits = 2 * MAX_FRAME_LEN as u64 * 10;
            (2 * bits * 1000).div_ceil(u64::from(baud.max(1)))
        });
        Self {
            reply_timeout_ms: 10 + wire_ms,
            replug_wait_ms: 30_000,
            snapshot_every_ticks,
            ..Self::default()
        }
    }
}

/// The shortest chunk a transfer falls back to on a damaged line.
pub const MIN_CHUNK_LEN: usize = 16;

/// The retries of one exchange: as many as fit in
/// [`SerialOptions::give_up_after_ms`] since it last made progress.
struct Patience {
    since: Instant,
    attempts: u32,
}

impl Patience {
    fn new() -> Self {
        Self {
            since: Instant::now(),
            attempts: 0,
        }
    }

    /// The exchange moved on: the next message is a new one, and the
    /// clock starts again.
    fn progress(&mut self) {
        *self = Self::new();
    }
}

/// How the link has fared, for the run's report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SerialStats {
    /// Sensor frames answered.
    pub ticks: u64,
    /// Messages sent again after a timeout or a damaged answer.
    pub retransmissions: u64,
    /// Frames from the board that failed to decode.
    pub bad_frames: u64,
    /// Unexpected hellos survived (board resets).
    pub board_resets: u64,
    /// Snapshots taken from the board.
    pub snapshots: u64,
    /// Times the port went away and came back.
    #[serde(default)]
    pub replugs: u64,
    /// Log lines and defmt frames the board sent.
    pub logs: u64,
}

/// A board log as it arrived, decoded when taken.
#[derive(Debug)]
enum PendingLog {
    Text(LogLevel, String),
    Defmt(Vec<u8>),
}

/// Re-opens a port that went away: a new stream with short read timeouts.
pub type Reconnect = Box<dyn FnMut() -> std::io::Result<Box<dyn ByteStream>> + Send>;

/// How often a port that went away is tried again.
const REPLUG_POLL: Duration = Duration::from_millis(50);

/// Read granularity of the port: short, so deadlines are kept closely.
const POLL_TIMEOUT: Duration = Duration::from_millis(5);

/// `port` with the short read timeout a [`ByteStream`] needs.
///
/// # Errors
/// [`LinkError::PortLost`] if the port refuses the timeout.
pub fn polled(
    mut port: Box<dyn serialport::SerialPort>,
) -> Result<Box<dyn serialport::SerialPort>, LinkError> {
    port.set_timeout(POLL_TIMEOUT)
        .map_err(|e| LinkError::PortLost(std::io::Error::other(e)))?;
    Ok(port)
}

/// How long a reader on a pseudo-terminal polls without sleeping before it
/// blocks: longer than the twin takes to answer a frame, so a lockstep run
/// never sleeps between exchanges.
pub const PTY_SPIN: Duration = Duration::from_millis(2);

/// How long reads on the port named `port` spin ([`Eager`]): [`PTY_SPIN`]
/// on a pseudo-terminal (a board emulator in another process), none on a
/// UART, whose bytes take longer to arrive than any wakeup.
pub fn spin_for(port: &str) -> Duration {
    let pty = std::fs::canonicalize(port).is_ok_and(|path| path.starts_with("/dev/pts"));
    if pty { PTY_SPIN } else { Duration::ZERO }
}

/// A port whose reads poll without sleeping for up to `spin` (yielding the
/// core between polls) before they block for the port's 5 ms read timeout.
///
/// Why: bytes written to a pseudo-terminal reach the reader through a
/// kernel work item, and a reader asleep in `poll` is woken a scheduler
/// round trip later. On an idle machine that is about 100 µs each way,
/// the whole budget of a round trip at 5,000 a second; a core that stays
/// busy wakes at once. A UART is slower than any wakeup, so a real port
/// does not spin.
pub struct Eager {
    port: Box<dyn serialport::SerialPort>,
    spin: Duration,
}

impl Eager {
    /// `port` read eagerly for `spin`, then with the short timeout a
    /// [`ByteStream`] needs.
    ///
    /// # Errors
    /// [`LinkError::PortLost`] if the port refuses a timeout.
    pub fn new(port: Box<dyn serialport::SerialPort>, spin: Duration) -> Result<Self, LinkError> {
        Ok(Self {
            port: polled(port)?,
            spin,
        })
    }

    fn set_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.port
            .set_timeout(timeout)
            .map_err(std::io::Error::other)
    }
}

impl Read for Eager {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.spin.is_zero() {
            return self.port.read(buf);
        }
        let started = Instant::now();
        self.set_timeout(Duration::ZERO)?;
        let eager = loop {
            match self.port.read(buf) {
                Err(e) if e.kind() == ErrorKind::TimedOut && started.elapsed() < self.spin => {
                    std::thread::yield_now();
                }
                other => break other,
            }
        };
        self.set_timeout(POLL_TIMEOUT)?;
        match eager {
            Err(e) if e.kind() == ErrorKind::TimedOut => self.port.read(buf),
            other => other,
        }
    }
}

impl Write for Eager {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.port.write(bytes)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.port.flush()
    }
}

/// The firmware on a board at the end of a byte stream.
pub struct SerialLink {
    stream: Box<dyn ByteStream>,
    options: SerialOptions,
    /// The longest chunk a transfer sends or asks for now; follows the line.
    chunk_len: usize,
    /// Re-opens the port after it went away, if its owner can.
    reconnect: Option<Reconnect>,
    rx: FrameAccumulator<MAX_FRAME_LEN>,
    pending: Vec<u8>,
    pending_at: usize,
    hello: Hello,
    config: Option<Vec<u8>>,
    fingerprint: u32,
    active_sensors: usize,
    seq: u32,
    snapshot: Option<Vec<u8>>,
    /// The frames answered since `snapshot` was taken, with their actions:
    /// what a board that resets is given again (at most a snapshot period).
    since_snapshot: Vec<(SensorFrame<SENSORS>, heapless::Vec<i16, ACTUATORS>)>,
    powered: bool,
    stats: SerialStats,
    logs: Vec<PendingLog>,
    defmt_table: Option<defmt_decoder::Table>,
}

/// What arrived while waiting for an answer.
// A board message is ~290 bytes and the other arms are empty, but the value
// lives for one match on the host per frame: boxing would only add an
// allocation per frame.
#[allow(clippy::large_enum_variant)]
enum Incoming {
    Message(BoardMessage<ACTUATORS>),
    /// Nothing usable came by the deadline: no answer, a damaged one, or
    /// the board's word that our frame arrived damaged. Send again.
    Unanswered,
}

impl SerialLink {
    /// Opens a link over a serial port: sets its read timeout and shakes
    /// hands (see [`Self::over`]).
    pub fn open(
        port: Box<dyn serialport::SerialPort>,
        options: SerialOptions,
    ) -> Result<Self, LinkError> {
        Self::over(Box::new(polled(port)?), options)
    }

    /// Opens a link over any byte stream with short read timeouts: asks for
    /// the board's hello and refuses a board of another protocol version.
    pub fn over(stream: Box<dyn ByteStream>, options: SerialOptions) -> Result<Self, LinkError> {
        let mut link = Self {
            stream,
            options: SerialOptions {
                snapshot_every_ticks: options.snapshot_every_ticks.max(1),
                ..options
            },
            rx: FrameAccumulator::new(),
            chunk_len: CHUNK_LEN,
            reconnect: None,
            pending: vec![0; 256],
            pending_at: 0,
            hello: Hello {
                protocol_version: 0,
                firmware_version: [0; 3],
                fingerprint: 0,
                max_sensors: 0,
                max_actuators: 0,
                capacity: 0,
                capabilities: wire::Capabilities::NONE,
            },
            config: None,
            fingerprint: 0,
            active_sensors: 0,
            seq: 0,
            snapshot: None,
            since_snapshot: Vec::new(),
            powered: true,
            stats: SerialStats::default(),
            logs: Vec::new(),
            defmt_table: None,
        };
        link.pending.clear();
        link.hello = link.request_hello(&HostMessage::RequestHello, "a hello")?;
        if link.hello.protocol_version != wire::PROTOCOL_VERSION {
            return Err(LinkError::BoardIncompatible(format!(
                "the board speaks protocol version {}, this rig version {}",
                link.hello.protocol_version,
                wire::PROTOCOL_VERSION
            )));
        }
        Ok(link)
    }

    /// The board's latest hello: versions, build maxima, capabilities.
    pub fn hello(&self) -> &Hello {
        &self.hello
    }

    /// How the link has fared so far.
    pub fn stats(&self) -> SerialStats {
        self.stats
    }

    /// Decodes the board's defmt frames with `table` (from its image's
    /// ELF, [`board_log::load_table`]); without one they are placeholders.
    pub fn set_defmt_table(&mut self, table: defmt_decoder::Table) {
        self.defmt_table = Some(table);
    }

    /// Keeps the log lines among bytes the board sent while no one asked
    /// (a boot's chatter, read past by the owner of the port); the other
    /// messages among them are dropped.
    pub fn note_stray_bytes(&mut self, bytes: &[u8]) {
        let mut rx = FrameAccumulator::<MAX_FRAME_LEN>::new();
        for &byte in bytes {
            if let Accumulated::Frame(_) = rx.push(byte)
                && let Ok(message) = wire::decode_board_message::<ACTUATORS>(rx.frame_mut())
            {
                self.note(&message);
            }
        }
    }

    /// The snapshot a board reset would fall back to, if one was taken.
    pub fn last_snapshot(&self) -> Option<&[u8]> {
        self.snapshot.as_deref()
    }

    fn reply_timeout(&self) -> Duration {
        Duration::from_millis(self.options.reply_timeout_ms.max(1))
    }

    fn send(&mut self, message: &HostMessage<SENSORS>) -> Result<(), LinkError> {
        let mut frame = [0u8; MAX_FRAME_LEN];
        let len = wire::encode_host_message(message, &mut frame).map_err(LinkError::Encode)?;
        let bytes = frame.get(..len).unwrap_or_default();
        let write = |stream: &mut Box<dyn ByteStream>| {
            stream.write_all(bytes).and_then(|()| stream.flush())
        };
        if let Err(e) = write(&mut self.stream) {
            self.replug(e)?;
            write(&mut self.stream).map_err(LinkError::PortLost)?;
        }
        Ok(())
    }

    /// The next message, a damaged frame, or nothing by `deadline`.
    fn next(&mut self, deadline: Instant) -> Result<Incoming, LinkError> {
        loop {
            while let Some(&byte) = self.pending.get(self.pending_at) {
                self.pending_at += 1;
                match self.rx.push(byte) {
                    Accumulated::Pending => {}
                    Accumulated::Overflow => {
                        self.stats.bad_frames += 1;
                        return Ok(Incoming::Unanswered);
                    }
                    Accumulated::Frame(_) => {
                        return Ok(
                            match wire::decode_board_message::<ACTUATORS>(self.rx.frame_mut()) {
                                Ok(BoardMessage::Error {
                                    code: ErrorCode::BadFrame,
                                    ..
                                }) => Incoming::Unanswered,
                                Ok(m) => Incoming::Message(m),
                                Err(_) => {
                                    self.stats.bad_frames += 1;
                                    Incoming::Unanswered
                                }
                            },
                        );
                    }
                }
            }
            if Instant::now() >= deadline {
                return Ok(Incoming::Unanswered);
            }
            self.pending.resize(256, 0);
            self.pending_at = 0;
            match self.stream.read(&mut self.pending) {
                Ok(0) => {
                    self.pending.clear();
                    // Back again, the answer is asked for again.
                    self.replug(std::io::Error::new(
                        ErrorKind::UnexpectedEof,
                        "the port closed",
                    ))?;
                    return Ok(Incoming::Unanswered);
                }
                Ok(n) => self.pending.truncate(n),
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                    ) =>
                {
                    self.pending.clear();
                }
                Err(e) => {
                    self.pending.clear();
                    self.replug(e)?;
                    return Ok(Incoming::Unanswered);
                }
            }
        }
    }

    /// The port failed with `error`: waits up to
    /// [`SerialOptions::replug_wait_ms`] for it to come back (re-opened by
    /// the [`Reconnect`] given, else the same stream flushing again), then
    /// reads afresh. A port that flaps is bounded by the exchange's
    /// [`SerialOptions::give_up_after_ms`].
    fn replug(&mut self, error: std::io::Error) -> Result<(), LinkError> {
        let wait = Duration::from_millis(self.options.replug_wait_ms);
        if wait.is_zero() {
            return Err(LinkError::PortLost(error));
        }
        let gone = Instant::now();
        loop {
            if gone.elapsed() >= wait {
                return Err(LinkError::PortGone {
                    waited_ms: self.options.replug_wait_ms,
                    source: error,
                });
            }
            std::thread::sleep(REPLUG_POLL);
            let back = match &mut self.reconnect {
                Some(open) => match open() {
                    Ok(stream) => {
                        self.stream = stream;
                        true
                    }
                    Err(_) => false,
                },
                None => self.stream.flush().is_ok(),
            };
            if back {
                self.stats.replugs += 1;
                self.pending.clear();
                self.pending_at = 0;
                self.rx.clear();
                return Ok(());
            }
        }
    }

    /// Re-opens the port with `reconnect` when it goes away (a board on
    /// USB that re-enumerates comes back under the same name).
    pub fn set_reconnect(&mut self, reconnect: Reconnect) {
        self.reconnect = Some(reconnect);
    }

    /// Sends `message` until the board answers with a hello.
    fn request_hello(
        &mut self,
        message: &HostMessage<SENSORS>,
        waiting_for: &'static str,
    ) -> Result<Hello, LinkError> {
        let mut patience = Patience::new();
        loop {
            self.attempt(&mut patience, waiting_for)?;
            self.send(message)?;
            let deadline = Instant::now() + self.reply_timeout();
            loop {
                match self.next(deadline)? {
                    Incoming::Unanswered => break,
                    Incoming::Message(BoardMessage::Hello(h)) => return Ok(h),
                    // A late answer to a sensor frame sent before the reset.
                    Incoming::Message(BoardMessage::Error {
                        code: ErrorCode::NotConfigured,
                        ..
                    }) => {}
                    Incoming::Message(BoardMessage::Error { code, context }) => {
                        return Err(LinkError::BoardRefused { code, context });
                    }
                    Incoming::Message(m) => self.note(&m),
                }
            }
        }
    }

    /// Counts one more attempt of an exchange, or gives up on the board
    /// once the exchange has gone [`SerialOptions::give_up_after_ms`]
    /// without progress.
    fn attempt(
        &mut self,
        patience: &mut Patience,
        waiting_for: &'static str,
    ) -> Result<(), LinkError> {
        if patience.attempts > 0 {
            let waited = patience.since.elapsed();
            if waited >= Duration::from_millis(self.options.give_up_after_ms) {
                return Err(LinkError::Silent {
                    waiting_for,
                    waited_ms: waited.as_millis().try_into().unwrap_or(u64::MAX),
                    attempts: patience.attempts,
                    damaged_frames: self.stats.bad_frames,
                });
            }
            self.stats.retransmissions += 1;
        }
        patience.attempts += 1;
        Ok(())
    }

    /// A chunk did not get through: the next is half as long.
    fn shorter_chunks(&mut self) {
        self.chunk_len = (self.chunk_len / 2).max(MIN_CHUNK_LEN);
    }

    /// A chunk got through: the next may be twice as long.
    fn longer_chunks(&mut self) {
        self.chunk_len = (self.chunk_len * 2).min(CHUNK_LEN);
    }

    /// Keeps a message that answers nothing: a log line or a defmt frame.
    fn note(&mut self, message: &BoardMessage<ACTUATORS>) {
        let log = match message {
            BoardMessage::Log { level, text } => PendingLog::Text(*level, text.as_str().into()),
            BoardMessage::Defmt { frame } => PendingLog::Defmt(frame.to_vec()),
            _ => return,
        };
        self.stats.logs += 1;
        self.logs.push(log);
    }

    /// Sends the configuration in chunks until the board reports it
    /// configured with this body's fingerprint.
    fn send_config(&mut self) -> Result<(), LinkError> {
        let Some(bytes) = self.config.clone() else {
            return Err(LinkError::NotRunning);
        };
        self.transfer(&bytes, Payload::Configuration)
    }

    /// Moves `payload` to the board in chunks made by `wrap`; returns when
    /// the board holds it all (a configure ends in `Configured`, a put in
    /// its final acknowledgement).
    fn transfer(&mut self, payload: &[u8], kind: Payload) -> Result<(), LinkError> {
        let waiting_for = match kind {
            Payload::Configuration => "configure acknowledgements",
            Payload::Snapshot => "snapshot acknowledgements",
        };
        let total_len = payload.len() as u32;
        let payload_crc = emergent_firmware::CRC32.checksum(payload);
        let mut offset = 0u32;
        let mut patience = Patience::new();
        loop {
            let end = (offset as usize + self.chunk_len).min(payload.len());
            let piece = payload.get(offset as usize..end).unwrap_or_default();
            let chunk = TransferChunk {
                total_len,
                offset,
                payload_crc,
                bytes: heapless::Vec::from_slice(piece).unwrap_or_default(),
            };
            self.attempt(&mut patience, waiting_for)?;
            self.send(&match kind {
                Payload::Configuration => HostMessage::Configure(chunk),
                Payload::Snapshot => HostMessage::SnapshotPut(chunk),
            })?;
            let deadline = Instant::now() + self.reply_timeout();
            loop {
                match self.next(deadline)? {
                    Incoming::Unanswered => {
                        self.shorter_chunks();
                        break;
                    }
                    Incoming::Message(BoardMessage::Configured { fingerprint }) => {
                        if fingerprint != self.fingerprint {
                            return Err(LinkError::Configuration(format!(
                                "the board configured fingerprint {fingerprint:08x}, the body is {:08x}",
                                self.fingerprint
                            )));
                        }
                        return Ok(());
                    }
                    Incoming::Message(
                        BoardMessage::ConfigureAck { received_len }
                        | BoardMessage::SnapshotPutAck { received_len },
                    ) => {
                        if received_len >= total_len && kind == Payload::Snapshot {
                            return Ok(());
                        }
                        if received_len > offset {
                            offset = received_len.min(total_len);
                            patience.progress();
                            self.longer_chunks();
                            break;
                        }
                    }
                    Incoming::Message(BoardMessage::Error {
                        code: ErrorCode::TransferOutOfOrder,
                        context,
                    }) => {
                        offset = context.min(total_len);
                        break;
                    }
                    Incoming::Message(BoardMessage::Error {
                        code: ErrorCode::NotConfigured,
                        ..
                    }) => {}
                    Incoming::Message(BoardMessage::Error {
                        code: ErrorCode::ConfigMalformed | ErrorCode::ConfigRejected,
                        ..
                    }) => {
                        return Err(LinkError::Configuration(
                            "the board refused the configuration it received".into(),
                        ));
                    }
                    Incoming::Message(BoardMessage::Error { code, context }) => {
                        return Err(LinkError::BoardRefused { code, context });
                    }
                    Incoming::Message(m) => self.note(&m),
                }
            }
        }
    }

    /// Takes a fresh snapshot of the board's organism.
    fn get_snapshot(&mut self) -> Result<Vec<u8>, LinkError> {
        let capacity = usize::from(self.hello.capacity);
        let mut blob = vec![0u8; life_state::max_blob_len(SENSORS, ACTUATORS, capacity)];
        let mut transfer = Transfer::new();
        let mut offset = 0u32;
        let mut patience = Patience::new();
        loop {
            self.attempt(&mut patience, "snapshot chunks")?;
            self.send(&HostMessage::SnapshotGet {
                offset,
                max_len: self.chunk_len as u16,
            })?;
            let deadline = Instant::now() + self.reply_timeout();
            loop {
                match self.next(deadline)? {
                    Incoming::Unanswered => {
                        self.shorter_chunks();
                        break;
                    }
                    Incoming::Message(BoardMessage::SnapshotChunk(chunk)) => {
                        if chunk.offset != offset {
                            continue;
                        }
                        match transfer.accept(&chunk, &mut blob) {
                            Ok(
                                TransferStep::Completed(len) | TransferStep::AlreadyComplete(len),
                            ) => {
                                blob.truncate(len as usize);
                                self.stats.snapshots += 1;
                                return Ok(blob);
                            }
                            Ok(TransferStep::Progress(len)) => {
                                offset = len;
                                patience.progress();
                                self.longer_chunks();
                                break;
                            }
                            Err(refusal) if refusal.code == ErrorCode::TransferTooLarge => {
                                return Err(LinkError::BoardRefused {
                                    code: refusal.code,
                                    context: refusal.context,
                                });
                            }
                            Err(_) => {
                                // A capture changed under us: start again.
                                transfer.clear();
                                offset = 0;
                                break;
                            }
                        }
                    }
                    Incoming::Message(BoardMessage::Error { code, context }) => {
                        return Err(LinkError::BoardRefused { code, context });
                    }
                    Incoming::Message(m) => self.note(&m),
                }
            }
        }
    }

    /// Sends `frame` under the next sequence number until the board answers
    /// it, or resets.
    fn exchange(&mut self, frame: &SensorFrame<SENSORS>) -> Result<Exchange, LinkError> {
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        let message =
            HostMessage::Sensor(SensorFrameMsg::from_frame(seq, frame, self.active_sensors));
        let mut patience = Patience::new();
        loop {
            self.attempt(&mut patience, "an action frame")?;
            self.send(&message)?;
            let deadline = Instant::now() + self.reply_timeout();
            loop {
                match self.next(deadline)? {
                    Incoming::Unanswered => break,
                    Incoming::Message(BoardMessage::Action(a)) if a.seq == seq => {
                        return Ok(Exchange::Answered(a));
                    }
                    Incoming::Message(BoardMessage::Hello(hello)) => {
                        self.stats.board_resets += 1;
                        return Ok(Exchange::Reset(hello));
                    }
                    Incoming::Message(BoardMessage::Error {
                        code: ErrorCode::NotConfigured,
                        ..
                    }) => {
                        // The board reset and its hello was lost.
                        self.stats.board_resets += 1;
                        let hello = self.request_hello(&HostMessage::RequestHello, "a hello")?;
                        return Ok(Exchange::Reset(hello));
                    }
                    Incoming::Message(BoardMessage::Error { code, context }) => {
                        return Err(LinkError::BoardRefused { code, context });
                    }
                    Incoming::Message(m) => self.note(&m),
                }
            }
        }
    }

    /// Brings a board that reset mid-run back to where it was: the last
    /// snapshot, then the frames answered since, again, each of which must
    /// give the action it gave the first time. A reset during the replay
    /// starts it over, up to [`MAX_RESETS_IN_A_ROW`] times.
    fn resume(&mut self, mut hello: Hello) -> Result<(), LinkError> {
        let answered = std::mem::take(&mut self.since_snapshot);
        let mut resets = 1;
        'again: loop {
            if resets > MAX_RESETS_IN_A_ROW {
                return Err(LinkError::ResetLoop { resets });
            }
            self.recover(hello)?;
            for (frame, counts) in &answered {
                match self.exchange(frame)? {
                    Exchange::Answered(a) if a.counts == *counts => {}
                    Exchange::Answered(_) => return Err(LinkError::Diverged { tick: frame.tick }),
                    Exchange::Reset(h) => {
                        hello = h;
                        resets += 1;
                        continue 'again;
                    }
                }
            }
            break;
        }
        self.since_snapshot = answered;
        Ok(())
    }

    /// Brings a board that has just reset (or powered up) back to the
    /// host's last snapshot, or to a newborn if none was taken; returns
    /// whether a snapshot was restored.
    fn recover(&mut self, hello: Hello) -> Result<bool, LinkError> {
        self.hello = hello;
        if hello.fingerprint != self.fingerprint {
            self.send_config()?;
        }
        let restore = match self.snapshot.clone() {
            Some(blob) => {
                self.transfer(&blob, Payload::Snapshot)?;
                true
            }
            None => false,
        };
        self.hello = self.request_hello(
            &HostMessage::Reset {
                restore_snapshot: restore,
            },
            "the hello after a reset",
        )?;
        Ok(restore)
    }
}

/// Resets of the board, one after the other while the host brings it
/// back, before the host gives up on it.
pub const MAX_RESETS_IN_A_ROW: u32 = 8;

/// How a sensor frame's exchange ended.
enum Exchange {
    Answered(ActionFrameMsg<ACTUATORS>),
    Reset(Hello),
}

/// What a chunked transfer to the board carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Payload {
    Configuration,
    Snapshot,
}

impl Link for SerialLink {
    fn configure(
        &mut self,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Boot, LinkError> {
        let sensors = config.schema.sensors.len();
        let actuators = config.schema.actuators.len();
        if sensors > usize::from(self.hello.max_sensors)
            || actuators > usize::from(self.hello.max_actuators)
        {
            return Err(LinkError::BoardIncompatible(format!(
                "the body has {sensors} sensor and {actuators} actuator channels; the board's build holds at most {} and {}",
                self.hello.max_sensors, self.hello.max_actuators
            )));
        }
        let mut bytes = vec![0u8; MAX_CONFIG_LEN];
        let len = wire::encode_config(config, &mut bytes).map_err(LinkError::Encode)?;
        bytes.truncate(len);
        self.config = Some(bytes);
        self.fingerprint = config.schema.fingerprint();
        self.active_sensors = sensors;
        self.snapshot = None;
        self.since_snapshot.clear();
        self.send_config()?;
        // A board still holding this configuration from an earlier run only
        // acknowledges it; a reset makes the organism a newborn either way.
        self.hello = self.request_hello(
            &HostMessage::Reset {
                restore_snapshot: false,
            },
            "the hello after a reset",
        )?;
        self.seq = 0;
        self.stats.ticks = 0;
        self.powered = true;
        Ok(Boot {
            restored: false,
            age_ticks: 0,
        })
    }

    fn tick(&mut self, frame: &SensorFrame<SENSORS>) -> Result<TickAnswer, LinkError> {
        if !self.powered || self.config.is_none() {
            return Err(LinkError::NotRunning);
        }
        let action = loop {
            match self.exchange(frame)? {
                Exchange::Answered(a) => break a,
                Exchange::Reset(hello) => self.resume(hello)?,
            }
        };
        self.stats.ticks += 1;
        self.since_snapshot.push((*frame, action.counts.clone()));
        if self
            .stats
            .ticks
            .is_multiple_of(u64::from(self.options.snapshot_every_ticks))
        {
            self.snapshot = Some(self.get_snapshot()?);
            self.since_snapshot.clear();
        }
        Ok(TickAnswer {
            action: action.to_frame(),
            introspection: None,
        })
    }

    fn power_off(&mut self) {
        // The board is dark: nothing is sent, and whatever it still says is
        // dropped on power-up.
        self.powered = false;
    }

    fn power_on(&mut self) -> Result<Boot, LinkError> {
        self.pending.clear();
        self.pending_at = 0;
        self.rx.clear();
        let hello = self.request_hello(&HostMessage::RequestHello, "a hello")?;
        // A board that was dark boots from the snapshot, as the native one
        // boots from its flash: what it lived since is lost, not replayed.
        let restored = self.recover(hello)?;
        self.since_snapshot.clear();
        self.powered = true;
        Ok(Boot {
            restored,
            age_ticks: 0,
        })
    }

    fn life_state(&mut self) -> Result<Vec<u8>, LinkError> {
        self.get_snapshot()
    }

    fn restore_life(&mut self, blob: &[u8]) -> Result<(), LinkError> {
        life_state::read_header(&mut &blob[..]).map_err(LinkError::LifeState)?;
        self.transfer(blob, Payload::Snapshot)?;
        let hello = self.request_hello(
            &HostMessage::Reset {
                restore_snapshot: true,
            },
            "the hello after a reset",
        )?;
        self.hello = hello;
        self.snapshot = Some(blob.to_vec());
        self.since_snapshot.clear();
        Ok(())
    }

    fn serial_stats(&self) -> Option<SerialStats> {
        Some(self.stats)
    }

    /// Asks the board's agent for its statistics message; a board that
    /// refuses, or does not answer within the retries, leaves the figures
    /// unknown (the next tick then finds out whether the line is gone).
    fn memory_health(&mut self) -> Option<MemoryHealth> {
        let mut patience = Patience::new();
        loop {
            self.attempt(&mut patience, "statistics").ok()?;
            self.send(&HostMessage::StatisticsGet).ok()?;
            let deadline = Instant::now() + self.reply_timeout();
            loop {
                match self.next(deadline).ok()? {
                    Incoming::Unanswered => break,
                    Incoming::Message(BoardMessage::Statistics(health)) => return Some(health),
                    // A refusal is the board's answer: asking again for
                    // the rest of the patience would only stall the run.
                    Incoming::Message(BoardMessage::Error { .. }) => return None,
                    Incoming::Message(m) => self.note(&m),
                }
            }
        }
    }

    fn take_board_logs(&mut self) -> Vec<BoardLog> {
        let table = self.defmt_table.as_ref();
        self.logs
            .drain(..)
            .map(|log| match log {
                PendingLog::Text(level, text) => board_log::text_line(level, &text),
                PendingLog::Defmt(frame) => board_log::defmt_line(table, &frame),
            })
            .collect()
    }
}
