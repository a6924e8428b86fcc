//! The messages of the serial link, as plain data.
//!
//! What it must not know: framing, CRCs, sequence rules. These types only
//! say what crosses the link; [`super`] frames them and [`crate::agent`]
//! decides what to answer.
//!
//! Invariant: variants and fields are only ever appended (postcard encodes a
//! variant as its index), and a value decoded from the wire is as safe to
//! use as one built in code: every vector is within its capacity.

use crate::frame::{ActionFrame, SensorFrame, TickCost};
use crate::organism::health::MemoryHealth;
use heapless::{String, Vec};
use serde::{Deserialize, Serialize};

use super::sizes::{CHUNK_LEN, DEFMT_FRAME_LEN, LOG_TEXT_LEN};

/// What a board can do beyond the baseline, as bit flags.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Capabilities(pub u32);

impl Capabilities {
    /// Action frames carry a measured cycle count.
    pub const CYCLE_COUNT: Self = Self(1 << 0);
    /// Action frames carry a measured retired-instruction count.
    pub const INSTRUCTION_COUNT: Self = Self(1 << 1);
    /// The board serves snapshot get and put.
    pub const SNAPSHOTS: Self = Self(1 << 2);
    /// No capability.
    pub const NONE: Self = Self(0);

    /// Both sets of flags.
    pub const fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// Whether every flag of `other` is set here.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
}

/// The board introduces itself: at boot, after a reset, and on request.
/// The host refuses to run against a board whose versions or maxima do not
/// fit the scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hello {
    /// [`super::PROTOCOL_VERSION`] of the board.
    pub protocol_version: u16,
    /// The firmware crate's version, major, minor, patch.
    pub firmware_version: [u8; 3],
    /// Schema fingerprint of the configured body; 0 while unconfigured.
    pub fingerprint: u32,
    /// The build's most sensor channels (`S`).
    pub max_sensors: u8,
    /// The build's most actuator channels (`A`).
    pub max_actuators: u8,
    /// The build's contingency capacity (`C`).
    pub capacity: u16,
    /// What the board can do.
    pub capabilities: Capabilities,
}

/// One piece of a payload too large for a frame (a configuration or a
/// life-state blob). Chunks travel in offset order; `payload_crc` names the
/// transfer, so a receiver can tell a retransmitted chunk (same CRC, offset
/// already received) from the start of a new transfer (offset 0, other CRC).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransferChunk {
    /// Bytes of the whole payload.
    pub total_len: u32,
    /// Where `bytes` start within the payload.
    pub offset: u32,
    /// CRC-32 ([`crate::CRC32`]) of the whole payload.
    pub payload_crc: u32,
    /// The chunk's bytes.
    pub bytes: Vec<u8, CHUNK_LEN>,
}

/// A sensor frame on the wire: what the host's drivers read this tick.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorFrameMsg<const S: usize> {
    /// Lockstep sequence number; one per organism tick the host asks for.
    pub seq: u32,
    /// Virtual time: the tick the samples belong to.
    pub tick: u32,
    /// One raw count per active sensor channel, in channel order.
    pub counts: Vec<i16, S>,
}

impl<const S: usize> SensorFrameMsg<S> {
    /// The core's frame: the counts sent, zeros past them.
    pub fn to_frame(&self) -> SensorFrame<S> {
        let mut frame = SensorFrame::zeroed(self.tick);
        for (slot, count) in frame.counts.iter_mut().zip(&self.counts) {
            *slot = *count;
        }
        frame
    }

    /// The wire form of `frame`'s first `active` counts.
    pub fn from_frame(seq: u32, frame: &SensorFrame<S>, active: usize) -> Self {
        let mut counts = Vec::new();
        for count in frame.counts.iter().take(active) {
            // `active` is capped by the array, itself of capacity `S`.
            let _ = counts.push(*count);
        }
        Self {
            seq,
            tick: frame.tick,
            counts,
        }
    }
}

/// An action frame on the wire: the organism's answer to the sensor frame of
/// the same `seq`, and what computing it cost.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ActionFrameMsg<const A: usize> {
    /// The sequence number of the sensor frame answered.
    pub seq: u32,
    /// The tick of the sensor frame answered.
    pub tick: u32,
    /// One raw count per active actuator channel, in channel order.
    pub counts: Vec<i16, A>,
    /// CPU cycles of the organism tick (0 where the board cannot measure).
    pub cycles: u32,
    /// Instructions retired in the organism tick (0 where unknown).
    pub instructions: u32,
}

impl<const A: usize> ActionFrameMsg<A> {
    /// The wire form of `frame`'s first `active` counts.
    pub fn from_frame(seq: u32, frame: &ActionFrame<A>, active: usize) -> Self {
        let mut counts = Vec::new();
        for count in frame.counts.iter().take(active) {
            let _ = counts.push(*count);
        }
        Self {
            seq,
            tick: frame.tick,
            counts,
            cycles: frame.cost.cycles,
            instructions: frame.cost.instructions,
        }
    }

    /// The core's frame: the counts sent, zeros past them.
    pub fn to_frame(&self) -> ActionFrame<A> {
        let mut frame = ActionFrame::zeroed(self.tick);
        for (slot, count) in frame.counts.iter_mut().zip(&self.counts) {
            *slot = *count;
        }
        frame.cost = TickCost {
            cycles: self.cycles,
            instructions: self.instructions,
        };
        frame
    }
}

/// Why the board refused or could not answer a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ErrorCode {
    /// A frame failed its COBS, CRC or postcard check and was dropped;
    /// `context` counts bad frames so far.
    BadFrame,
    /// A sensor frame arrived before a configuration; nothing was ticked.
    /// `context` is its seq.
    NotConfigured,
    /// A sensor frame's count differs from the body's sensor channels;
    /// nothing was ticked. `context` is its seq.
    SensorCountMismatch,
    /// A transfer is larger than the board's buffer; `context` is the
    /// buffer's length.
    TransferTooLarge,
    /// A chunk skipped ahead of the bytes received; `context` is the offset
    /// expected next.
    TransferOutOfOrder,
    /// A chunk disagrees with its transfer (length or bounds); `context` is
    /// the offset expected next.
    TransferInconsistent,
    /// The reassembled payload's CRC differs from the one announced.
    TransferCrc,
    /// The configuration payload does not decode.
    ConfigMalformed,
    /// The organism refused the decoded configuration.
    ConfigRejected,
    /// The board has no snapshot buffer.
    SnapshotsUnsupported,
    /// A snapshot get asked past the end of the snapshot; `context` is its
    /// length.
    SnapshotOffset,
    /// A reset asked to restore a snapshot but none was put.
    NoSnapshot,
    /// The snapshot put does not restore into this organism; nothing changed.
    SnapshotRejected,
}

/// How much a log line matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum LogLevel {
    /// Something failed.
    Error,
    /// Something looks wrong.
    Warn,
    /// Progress.
    Info,
    /// Detail.
    Debug,
}

/// Host to board.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostMessage<const S: usize> {
    /// Asks for a [`BoardMessage::Hello`].
    RequestHello,
    /// One chunk of the run's configuration ([`super::encode_config`]).
    Configure(TransferChunk),
    /// One lockstep tick's sensor frame.
    Sensor(SensorFrameMsg<S>),
    /// Asks for the snapshot bytes from `offset`; offset 0 takes a fresh
    /// snapshot of the organism as it is now.
    SnapshotGet {
        /// Offset into the life-state blob.
        offset: u32,
        /// The most bytes the chunk may carry (clamped to 1..=[`CHUNK_LEN`]):
        /// a host on a damaged line asks for short chunks, which arrive
        /// intact more often.
        max_len: u16,
    },
    /// One chunk of a life-state blob for the board to hold.
    SnapshotPut(TransferChunk),
    /// Reboots the organism to a newborn of the configuration in force, or,
    /// with `restore_snapshot`, restores the snapshot last put. The board
    /// answers with a hello.
    Reset {
        /// Restore the held snapshot after the newborn is made.
        restore_snapshot: bool,
    },
    /// Asks for a [`BoardMessage::Statistics`]; the host asks between
    /// ticks, about once a simulated second.
    StatisticsGet,
}

/// Board to host.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BoardMessage<const A: usize> {
    /// Who the board is.
    Hello(Hello),
    /// A configure chunk arrived; `received_len` bytes are held so far.
    ConfigureAck {
        /// Bytes of the configuration received.
        received_len: u32,
    },
    /// The whole configuration arrived and the organism is a newborn of it.
    Configured {
        /// Schema fingerprint of the body now configured.
        fingerprint: u32,
    },
    /// The answer to a sensor frame.
    Action(ActionFrameMsg<A>),
    /// A piece of the snapshot asked for.
    SnapshotChunk(TransferChunk),
    /// A snapshot put chunk arrived; `received_len` bytes are held so far.
    SnapshotPutAck {
        /// Bytes of the snapshot received.
        received_len: u32,
    },
    /// A message was refused or could not be answered.
    Error {
        /// Why.
        code: ErrorCode,
        /// A number that locates the fault (see each code).
        context: u32,
    },
    /// A line for people.
    Log {
        /// How much it matters.
        level: LogLevel,
        /// The text, cut at [`LOG_TEXT_LEN`] bytes.
        text: String<LOG_TEXT_LEN>,
    },
    /// How the organism's memory is doing: a few dozen bytes, so the
    /// figures exist on every backend without shipping the life state.
    Statistics(MemoryHealth),
    /// One raw defmt log frame (index, timestamp, arguments, not
    /// rzcobs-encoded), for the host to decode with the image's ELF.
    Defmt {
        /// The frame's bytes, at most [`DEFMT_FRAME_LEN`].
        frame: Vec<u8, DEFMT_FRAME_LEN>,
    },
}
