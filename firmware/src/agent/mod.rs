//! The board-side agent of the serial link: reads frames, answers them,
//! ticks the organism in lockstep with the host.
//!
//! What it must not know: the board's chips, the clock, where the bytes go.
//! It talks through `embedded-io` traits, is handed the organism and the
//! snapshot buffer by `&mut` (the board keeps them in `static`s), and takes
//! the tick's cost from a [`TickCostMeter`] the board supplies.
//!
//! Lockstep rules, by the sequence number `seq` of a sensor frame compared
//! with the last one answered (wrapping, as `i32` distance):
//! - the same `seq` (a retransmission after a lost answer) gets the cached
//!   action frame again, byte for byte, and never a second tick: a second
//!   tick would advance the organism's random stream and change the run;
//! - a later `seq` ticks once and is answered; one more than the last is
//!   the normal case, a larger step is a gap (frames the host gave up on)
//!   and resyncs to the new `seq`, counted in [`LinkStats::gaps`];
//! - an earlier `seq` is a stale duplicate and is dropped unanswered;
//! - the first frame after a configure or a reset is taken whatever its
//!   `seq`;
//! - an unconfigured board answers a sensor frame with an error, never a
//!   tick.
//!
//! Frames that fail COBS, CRC or postcard are dropped, counted, and
//! answered with [`ErrorCode::BadFrame`] so the host can retransmit at once
//! rather than wait for its timeout.
//!
//! Transfers ([`transfer`]): configure chunks reassemble into a bounded
//! buffer; on completion the payload's CRC is checked, the configuration is
//! decoded ([`crate::wire::decode_config_into`]) and the organism becomes
//! its newborn. A chunk of the completed transfer (a late duplicate) is
//! acknowledged and changes nothing; to restart a life, send a reset.
//! Snapshot get at offset 0 encodes a fresh [`crate::life_state`] blob into
//! the snapshot buffer and later offsets serve it; snapshot put fills the
//! same buffer, and a reset with `restore_snapshot` restores it. The host
//! owns snapshots; the buffer holds one at a time.
//!
//! Invariants: [`Agent::poll`] never waits for input (it reads only what
//! [`ReadReady`] reports) and handles at most one frame per call; the
//! organism ticks exactly once per accepted sensor frame; the tick cost
//! brackets the organism tick only; nothing allocates, panics or uses
//! `unsafe` (but the defmt logger's impl, `defmt_log`, with feature
//! `defmt`).
//!
//! Logs: [`Agent::log`] sends a line of text; a board built with feature
//! `defmt` logs through defmt instead, captures each raw frame
//! ([`captured_frames`]) and forwards it with [`Agent::send_defmt`] between
//! polls, for the host to decode with the image's ELF.

pub mod captured_frames;
#[cfg(feature = "defmt")]
pub mod defmt_log;
pub mod frame_accumulator;
pub mod serve;
pub mod tick_cost;
pub mod transfer;

pub use captured_frames::{CapturedFrame, CapturedFrames};
pub use frame_accumulator::{Accumulated, FrameAccumulator};
pub use serve::{Remark, ServeHooks};
pub use tick_cost::{CounterMeter, NoTickCost, TickCostMeter};
pub use transfer::{Transfer, TransferRefusal, TransferStep};

use crate::life_state;
use crate::organism::{Organism, OrganismConfig};
use crate::wire::{
    self, ActionFrameMsg, BoardMessage, CHUNK_LEN, Capabilities, ErrorCode, Hello, HostMessage,
    LogLevel, MAX_CONFIG_LEN, MAX_FRAME_LEN, SensorFrameMsg, TransferChunk, WireError,
};
use embedded_io::{Error as _, ErrorKind, Read, ReadReady, Write};
use heapless::{String, Vec};

/// Bytes read from the port per read call.
pub const READ_CHUNK_LEN: usize = 64;

/// The firmware's version, from the crate manifest.
pub const FIRMWARE_VERSION: [u8; 3] = [
    parse_u8(env!("CARGO_PKG_VERSION_MAJOR")),
    parse_u8(env!("CARGO_PKG_VERSION_MINOR")),
    parse_u8(env!("CARGO_PKG_VERSION_PATCH")),
];

const fn parse_u8(s: &str) -> u8 {
    let b = s.as_bytes();
    let mut i = 0;
    let mut v: u8 = 0;
    while i < b.len() {
        v = v.saturating_mul(10).saturating_add(b[i].wrapping_sub(b'0'));
        i += 1;
    }
    v
}

/// Why the agent could not go on; link faults never end up here, only the
/// port itself failing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgentError {
    /// Reading the port failed.
    Read(ErrorKind),
    /// Writing the port failed.
    Write(ErrorKind),
    /// The port accepted no bytes of a write.
    WriteZero,
    /// The port reported data ready, then read 0 bytes: the far end closed.
    EndOfStream,
    /// An answer did not encode (a build whose body exceeds the wire maxima).
    Encode(WireError),
}

/// What one [`Agent::poll`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// No complete frame was waiting.
    Idle,
    /// A bad frame was dropped (and answered with an error).
    BadFrame(WireError),
    /// A hello was sent (on request).
    HelloSent,
    /// A sensor frame was ticked and answered.
    Ticked {
        /// Its sequence number.
        seq: u32,
    },
    /// A repeated sensor frame got the cached answer; nothing ticked.
    Replayed {
        /// Its sequence number.
        seq: u32,
    },
    /// An earlier sensor frame was dropped unanswered.
    Stale {
        /// Its sequence number.
        seq: u32,
    },
    /// A configure chunk was taken.
    ConfigureProgress {
        /// Bytes received.
        received_len: u32,
    },
    /// A configuration completed and the organism is its newborn.
    Configured {
        /// Its schema fingerprint.
        fingerprint: u32,
    },
    /// A snapshot chunk was sent.
    SnapshotServed {
        /// Its offset.
        offset: u32,
    },
    /// A snapshot put chunk was taken.
    SnapshotReceived {
        /// Bytes received.
        received_len: u32,
    },
    /// The organism was reset.
    Reset {
        /// A put snapshot was restored into the newborn.
        restored: bool,
    },
    /// The memory statistics were sent.
    StatisticsSent,
    /// A message was refused with an error answer.
    Refused(ErrorCode),
}

/// Link health counters, for the board's telemetry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Organism ticks performed.
    pub ticks: u32,
    /// Frames dropped for COBS, CRC, postcard or length.
    pub bad_frames: u32,
    /// Sensor frames answered from the cache.
    pub replays: u32,
    /// Sensor frames dropped as stale.
    pub stale: u32,
    /// Sequence gaps resynced.
    pub gaps: u32,
}

/// The board-side agent for an organism of `S` sensors, `A` actuators and
/// capacity `C`.
pub struct Agent<'a, const S: usize, const A: usize, const C: usize> {
    organism: &'a mut Organism<S, A, C>,
    snapshot: &'a mut [u8],
    snapshot_state: SnapshotState,
    configured: bool,
    staging: OrganismConfig<S, A>,
    config_bytes: [u8; MAX_CONFIG_LEN],
    config_transfer: Transfer,
    rx: FrameAccumulator<MAX_FRAME_LEN>,
    pending: [u8; READ_CHUNK_LEN],
    pending_at: usize,
    pending_len: usize,
    last_answer: Option<BoardMessage<A>>,
    last_seq: Option<u32>,
    stats: LinkStats,
}

/// What the snapshot buffer holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SnapshotState {
    Empty,
    /// A blob taken by a get: its length and CRC.
    Captured {
        len: u32,
        crc: u32,
    },
    /// A blob arriving, or arrived, by put.
    Put(Transfer),
}

impl<'a, const S: usize, const A: usize, const C: usize> Agent<'a, S, A, C> {
    /// An agent over `organism`, which it treats as unconfigured until a
    /// configure transfer completes. `snapshot` holds one life-state blob
    /// (size it with [`life_state::max_blob_len`]); an empty slice means the
    /// board serves no snapshots.
    pub const fn new(organism: &'a mut Organism<S, A, C>, snapshot: &'a mut [u8]) -> Self {
        Self {
            organism,
            snapshot,
            snapshot_state: SnapshotState::Empty,
            configured: false,
            staging: OrganismConfig::empty(),
            config_bytes: [0; MAX_CONFIG_LEN],
            config_transfer: Transfer::new(),
            rx: FrameAccumulator::new(),
            pending: [0; READ_CHUNK_LEN],
            pending_at: 0,
            pending_len: 0,
            last_answer: None,
            last_seq: None,
            stats: LinkStats {
                ticks: 0,
                bad_frames: 0,
                replays: 0,
                stale: 0,
                gaps: 0,
            },
        }
    }

    /// The organism, for the board's own telemetry.
    pub fn organism(&self) -> &Organism<S, A, C> {
        self.organism
    }

    /// Whether a configuration is in force.
    pub fn is_configured(&self) -> bool {
        self.configured
    }

    /// Link health so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The hello this board sends.
    pub fn hello(&self, meter: &impl TickCostMeter) -> Hello {
        let mut capabilities = meter.capabilities();
        if !self.snapshot.is_empty() {
            capabilities = capabilities.union(Capabilities::SNAPSHOTS);
        }
        Hello {
            protocol_version: wire::PROTOCOL_VERSION,
            firmware_version: FIRMWARE_VERSION,
            fingerprint: if self.configured {
                self.organism.config().schema.fingerprint()
            } else {
                0
            },
            max_sensors: S.min(usize::from(u8::MAX)) as u8,
            max_actuators: A.min(usize::from(u8::MAX)) as u8,
            capacity: C.min(usize::from(u16::MAX)) as u16,
            capabilities,
        }
    }

    /// Sends the hello; the board calls this once at boot.
    pub fn announce(
        &mut self,
        io: &mut impl Write,
        meter: &impl TickCostMeter,
    ) -> Result<(), AgentError> {
        send(io, &BoardMessage::<A>::Hello(self.hello(meter)))
    }

    /// Sends a log line, cut at a character boundary to fit.
    pub fn log(
        &mut self,
        io: &mut impl Write,
        level: LogLevel,
        text: &str,
    ) -> Result<(), AgentError> {
        let mut line = String::new();
        for c in text.chars() {
            if line.push(c).is_err() {
                break;
            }
        }
        send(io, &BoardMessage::<A>::Log { level, text: line })
    }

    /// Sends one raw defmt frame; one longer than
    /// [`wire::DEFMT_FRAME_LEN`] is refused as [`WireError::TooLong`],
    /// never cut (a cut frame would not decode).
    pub fn send_defmt(&mut self, io: &mut impl Write, frame: &[u8]) -> Result<(), AgentError> {
        let frame = Vec::from_slice(frame).map_err(|_| AgentError::Encode(WireError::TooLong))?;
        send(io, &BoardMessage::<A>::Defmt { frame })
    }

    /// Reads what the port has ready and handles at most one frame. Never
    /// waits for input; writes of answers may wait for the port to drain.
    pub fn poll<IO: Read + ReadReady + Write>(
        &mut self,
        io: &mut IO,
        meter: &mut impl TickCostMeter,
    ) -> Result<Event, AgentError> {
        loop {
            if self.pending_at == self.pending_len {
                if !io.read_ready().map_err(|e| AgentError::Read(e.kind()))? {
                    return Ok(Event::Idle);
                }
                let n = io
                    .read(&mut self.pending)
                    .map_err(|e| AgentError::Read(e.kind()))?;
                if n == 0 {
                    return Err(AgentError::EndOfStream);
                }
                self.pending_at = 0;
                self.pending_len = n.min(READ_CHUNK_LEN);
            }
            while self.pending_at < self.pending_len {
                let byte = self.pending[self.pending_at];
                self.pending_at += 1;
                match self.rx.push(byte) {
                    Accumulated::Pending => {}
                    Accumulated::Overflow => return self.bad_frame(io, WireError::TooLong),
                    Accumulated::Frame(_) => {
                        return match wire::decode_host_message::<S>(self.rx.frame_mut()) {
                            Ok(message) => self.handle(message, io, meter),
                            Err(e) => self.bad_frame(io, e),
                        };
                    }
                }
            }
        }
    }

    /// Handles one decoded message and sends its answer: the message-level
    /// entry, for a link that delivers messages rather than bytes.
    pub fn handle(
        &mut self,
        message: HostMessage<S>,
        io: &mut impl Write,
        meter: &mut impl TickCostMeter,
    ) -> Result<Event, AgentError> {
        match message {
            HostMessage::RequestHello => {
                self.announce(io, meter)?;
                Ok(Event::HelloSent)
            }
            HostMessage::Sensor(frame) => self.on_sensor(frame, io, meter),
            HostMessage::Configure(chunk) => self.on_configure(&chunk, io),
            HostMessage::SnapshotGet { offset, max_len } => {
                self.on_snapshot_get(offset, max_len, io)
            }
            HostMessage::SnapshotPut(chunk) => self.on_snapshot_put(&chunk, io),
            HostMessage::Reset { restore_snapshot } => self.on_reset(restore_snapshot, io, meter),
            HostMessage::StatisticsGet => {
                if !self.configured {
                    return refused(io, ErrorCode::NotConfigured, 0);
                }
                let health = self.organism.memory_health();
                send(io, &BoardMessage::<A>::Statistics(health))?;
                Ok(Event::StatisticsSent)
            }
        }
    }

    fn bad_frame(&mut self, io: &mut impl Write, error: WireError) -> Result<Event, AgentError> {
        self.stats.bad_frames = self.stats.bad_frames.wrapping_add(1);
        refuse(io, ErrorCode::BadFrame, self.stats.bad_frames)?;
        Ok(Event::BadFrame(error))
    }

    fn on_sensor(
        &mut self,
        frame: SensorFrameMsg<S>,
        io: &mut impl Write,
        meter: &mut impl TickCostMeter,
    ) -> Result<Event, AgentError> {
        if !self.configured {
            return refused(io, ErrorCode::NotConfigured, frame.seq);
        }
        if let (Some(last), Some(answer)) = (self.last_seq, &self.last_answer) {
            let ahead = frame.seq.wrapping_sub(last) as i32;
            if ahead == 0 {
                self.stats.replays = self.stats.replays.wrapping_add(1);
                send(io, answer)?;
                return Ok(Event::Replayed { seq: frame.seq });
            }
            if ahead < 0 {
                self.stats.stale = self.stats.stale.wrapping_add(1);
                return Ok(Event::Stale { seq: frame.seq });
            }
            if ahead > 1 {
                self.stats.gaps = self.stats.gaps.wrapping_add(1);
            }
        }
        let schema = &self.organism.config().schema;
        let actuators = schema.actuators.len();
        if frame.counts.len() != schema.sensors.len() {
            return refused(io, ErrorCode::SensorCountMismatch, frame.seq);
        }
        let sensors = frame.to_frame();
        meter.start();
        let mut action = self.organism.tick(&sensors);
        action.cost = meter.stop();
        self.stats.ticks = self.stats.ticks.wrapping_add(1);
        self.last_seq = Some(frame.seq);
        let answer = self
            .last_answer
            .insert(BoardMessage::Action(ActionFrameMsg::from_frame(
                frame.seq, &action, actuators,
            )));
        send(io, answer)?;
        Ok(Event::Ticked { seq: frame.seq })
    }

    fn on_configure(
        &mut self,
        chunk: &TransferChunk,
        io: &mut impl Write,
    ) -> Result<Event, AgentError> {
        match self.config_transfer.accept(chunk, &mut self.config_bytes) {
            Err(r) => refused(io, r.code, r.context),
            Ok(TransferStep::Progress(received_len)) => {
                send(io, &BoardMessage::<A>::ConfigureAck { received_len })?;
                Ok(Event::ConfigureProgress { received_len })
            }
            Ok(TransferStep::AlreadyComplete(_)) => self.configured_answer(io),
            Ok(TransferStep::Completed(len)) => {
                let bytes = self.config_bytes.get(..len as usize).unwrap_or_default();
                if wire::decode_config_into(bytes, &mut self.staging).is_err() {
                    self.config_transfer.clear();
                    return refused(io, ErrorCode::ConfigMalformed, 0);
                }
                if self.organism.configure(&self.staging).is_err() {
                    self.config_transfer.clear();
                    return refused(io, ErrorCode::ConfigRejected, 0);
                }
                self.configured = true;
                self.forget_sequence();
                self.configured_answer(io)
            }
        }
    }

    fn configured_answer(&mut self, io: &mut impl Write) -> Result<Event, AgentError> {
        let fingerprint = self.organism.config().schema.fingerprint();
        send(io, &BoardMessage::<A>::Configured { fingerprint })?;
        Ok(Event::Configured { fingerprint })
    }

    fn on_snapshot_get(
        &mut self,
        offset: u32,
        max_len: u16,
        io: &mut impl Write,
    ) -> Result<Event, AgentError> {
        if self.snapshot.is_empty() {
            return refused(io, ErrorCode::SnapshotsUnsupported, 0);
        }
        if !self.configured {
            return refused(io, ErrorCode::NotConfigured, 0);
        }
        if offset == 0 {
            match life_state::encode(self.organism, 0, self.snapshot) {
                Ok(len) => {
                    let crc = crate::CRC32.checksum(self.snapshot.get(..len).unwrap_or_default());
                    self.snapshot_state = SnapshotState::Captured {
                        len: len as u32,
                        crc,
                    };
                }
                Err(_) => {
                    self.snapshot_state = SnapshotState::Empty;
                    let room = self.snapshot.len().min(u32::MAX as usize) as u32;
                    return refused(io, ErrorCode::TransferTooLarge, room);
                }
            }
        }
        let SnapshotState::Captured { len, crc } = self.snapshot_state else {
            return refused(io, ErrorCode::SnapshotOffset, 0);
        };
        if offset > len {
            return refused(io, ErrorCode::SnapshotOffset, len);
        }
        let chunk_len = usize::from(max_len).clamp(1, CHUNK_LEN) as u32;
        let end = offset.saturating_add(chunk_len).min(len);
        let piece = self
            .snapshot
            .get(offset as usize..end as usize)
            .unwrap_or_default();
        let chunk = TransferChunk {
            total_len: len,
            offset,
            payload_crc: crc,
            bytes: Vec::from_slice(piece).unwrap_or_default(),
        };
        send(io, &BoardMessage::<A>::SnapshotChunk(chunk))?;
        Ok(Event::SnapshotServed { offset })
    }

    fn on_snapshot_put(
        &mut self,
        chunk: &TransferChunk,
        io: &mut impl Write,
    ) -> Result<Event, AgentError> {
        if self.snapshot.is_empty() {
            return refused(io, ErrorCode::SnapshotsUnsupported, 0);
        }
        let mut transfer = match self.snapshot_state {
            SnapshotState::Put(t) => t,
            _ => Transfer::new(),
        };
        let step = transfer.accept(chunk, self.snapshot);
        self.snapshot_state = SnapshotState::Put(transfer);
        let received_len = match step {
            Err(r) => return refused(io, r.code, r.context),
            Ok(TransferStep::Completed(len)) => {
                let blob = self.snapshot.get(..len as usize).unwrap_or_default();
                if life_state::read_header(&mut &*blob).is_err() {
                    self.snapshot_state = SnapshotState::Empty;
                    return refused(io, ErrorCode::SnapshotRejected, 0);
                }
                len
            }
            Ok(TransferStep::Progress(len) | TransferStep::AlreadyComplete(len)) => len,
        };
        send(io, &BoardMessage::<A>::SnapshotPutAck { received_len })?;
        Ok(Event::SnapshotReceived { received_len })
    }

    fn on_reset(
        &mut self,
        restore_snapshot: bool,
        io: &mut impl Write,
        meter: &impl TickCostMeter,
    ) -> Result<Event, AgentError> {
        self.forget_sequence();
        if self.configured {
            self.staging.clone_from(self.organism.config());
            if self.organism.configure(&self.staging).is_err() {
                // The configuration was accepted before; it cannot fail now,
                // but if it did the board is no longer configured.
                self.configured = false;
            }
        }
        let mut restored = false;
        if restore_snapshot {
            if !self.configured {
                return refused(io, ErrorCode::NotConfigured, 0);
            }
            let held = match self.snapshot_state {
                SnapshotState::Put(t) => t.completed_len(),
                _ => None,
            };
            let Some(len) = held else {
                return refused(io, ErrorCode::NoSnapshot, 0);
            };
            let mut blob = self.snapshot.get(..len).unwrap_or_default();
            if life_state::restore(self.organism, &mut blob).is_err() {
                return refused(io, ErrorCode::SnapshotRejected, 0);
            }
            restored = true;
        }
        self.announce(io, meter)?;
        Ok(Event::Reset { restored })
    }

    /// A new life starts: the next sensor frame is taken whatever its seq.
    fn forget_sequence(&mut self) {
        self.last_seq = None;
        self.last_answer = None;
    }
}

/// Encodes and writes one answer.
fn send<const A: usize>(io: &mut impl Write, message: &BoardMessage<A>) -> Result<(), AgentError> {
    let mut frame = [0u8; MAX_FRAME_LEN];
    let len = wire::encode_board_message(message, &mut frame).map_err(AgentError::Encode)?;
    let mut rest = frame.get(..len).unwrap_or_default();
    while !rest.is_empty() {
        match io.write(rest) {
            Ok(0) => return Err(AgentError::WriteZero),
            Ok(n) => rest = rest.get(n..).unwrap_or_default(),
            Err(e) => return Err(AgentError::Write(e.kind())),
        }
    }
    io.flush().map_err(|e| AgentError::Write(e.kind()))
}

fn refuse(io: &mut impl Write, code: ErrorCode, context: u32) -> Result<(), AgentError> {
    send(io, &BoardMessage::<0>::Error { code, context })
}

fn refused(io: &mut impl Write, code: ErrorCode, context: u32) -> Result<Event, AgentError> {
    refuse(io, code, context)?;
    Ok(Event::Refused(code))
}

#[cfg(test)]
mod tests;
