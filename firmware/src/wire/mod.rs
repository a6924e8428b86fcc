//! The serial link's wire format: pure data, no state, no I/O, no clock.
//!
//! A frame is `COBS(postcard(message) ++ crc32_le(postcard(message)))`
//! followed by one `0x00` terminator. The CRC is [`crate::CRC32`] over the
//! postcard bytes; COBS guarantees the terminator never occurs inside a
//! frame, so a receiver resynchronises on the next `0x00` after any fault.
//!
//! Two message enums, one per direction, so a board can never be asked to
//! decode its own answers:
//! - [`HostMessage`]: host to board (hello request, configure chunks,
//!   sensor frames, snapshot get and put, reset);
//! - [`BoardMessage`]: board to host (hello, configure progress, action
//!   frames, snapshot chunks, errors, logs, raw defmt frames).
//!
//! Configuration and life-state snapshots are too large for one frame, so
//! they travel as [`TransferChunk`]s: the total length, the chunk's offset,
//! the CRC-32 of the whole payload (so both ends can tell a retransmission
//! from a new transfer) and up to [`CHUNK_LEN`] bytes. The configuration
//! payload is the canonical encoding of [`config::encode_config`]; the
//! snapshot payload is a [`crate::life_state`] blob.
//!
//! What it must not know: sequence numbers' meaning, retries, timeouts, the
//! organism's state. Those live in [`crate::agent`].
//!
//! Promises, each defended by a test here or in `properties/tests/wire.rs`:
//! - decoding never panics on any bytes; every failure is a [`WireError`];
//! - after a successful decode, no accessor panics (messages are plain data
//!   whose vectors are within their capacities);
//! - `decode(encode(m)) == m` for every message;
//! - every encoded frame is at most [`MAX_FRAME_LEN`] bytes, terminator
//!   included, for bodies within [`WIRE_MAX_SENSORS`] and
//!   [`WIRE_MAX_ACTUATORS`];
//! - every single-bit flip of a frame is rejected;
//! - enum variants are only ever appended, so tags stay stable across
//!   versions ([`PROTOCOL_VERSION`] changes when the layout does).

pub mod config;
pub mod message;
pub mod sizes;

pub use config::{CONFIG_FORMAT, decode_config, decode_config_into, encode_config};
pub use message::{
    ActionFrameMsg, BoardMessage, Capabilities, ErrorCode, Hello, HostMessage, LogLevel,
    SensorFrameMsg, TransferChunk,
};
pub use sizes::{
    CHUNK_LEN, DEFMT_FRAME_LEN, LOG_TEXT_LEN, MAX_CONFIG_LEN, MAX_FRAME_LEN, MAX_MESSAGE_LEN,
    WIRE_MAX_ACTUATORS, WIRE_MAX_SENSORS,
};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Version of the message layout; bumped whenever an encoding changes
/// (2: [`BoardMessage::Defmt`]; 3: the chunk length of
/// [`HostMessage::SnapshotGet`]).
pub const PROTOCOL_VERSION: u16 = 3;

/// Bytes of the CRC-32 trailer inside a frame.
pub const CRC_LEN: usize = 4;

/// The frame terminator.
pub const TERMINATOR: u8 = 0x00;

/// Why bytes could not be turned into a message, or a message into bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireError {
    /// The COBS layer is broken: an empty frame, a zero inside the frame, or
    /// a code byte that points past the end.
    Cobs,
    /// The frame decodes but is shorter than its CRC trailer.
    Truncated,
    /// The CRC-32 trailer does not match the payload.
    Crc,
    /// The CRC matches but the payload is not a message of this direction
    /// (unknown tag, invalid UTF-8, a vector over capacity, early end).
    Postcard,
    /// The payload decodes to a message with bytes left over.
    TrailingBytes,
    /// A frame or message longer than this build's maxima.
    TooLong,
    /// The caller's output buffer is too small for the encoding.
    BufferTooSmall,
    /// A configuration payload in a format this build does not read.
    UnsupportedConfigFormat(u8),
}

/// Encodes one host-to-board message as a terminated frame into `out`;
/// returns the frame's length, terminator included.
pub fn encode_host_message<const S: usize>(
    message: &HostMessage<S>,
    out: &mut [u8],
) -> Result<usize, WireError> {
    encode_frame(message, out)
}

/// Decodes one host-to-board frame, in place (COBS decodes into `frame`).
/// `frame` holds one frame's bytes; its terminator is optional.
pub fn decode_host_message<const S: usize>(frame: &mut [u8]) -> Result<HostMessage<S>, WireError> {
    decode_frame(frame)
}

/// Encodes one board-to-host message as a terminated frame into `out`;
/// returns the frame's length, terminator included.
pub fn encode_board_message<const A: usize>(
    message: &BoardMessage<A>,
    out: &mut [u8],
) -> Result<usize, WireError> {
    encode_frame(message, out)
}

/// Decodes one board-to-host frame, in place (COBS decodes into `frame`).
/// `frame` holds one frame's bytes; its terminator is optional.
pub fn decode_board_message<const A: usize>(
    frame: &mut [u8],
) -> Result<BoardMessage<A>, WireError> {
    decode_frame(frame)
}

/// postcard, CRC, COBS, terminator. The payload goes through a stack
/// scratch of [`MAX_MESSAGE_LEN`] + CRC bytes: a message that does not fit
/// is refused as [`WireError::TooLong`], never truncated.
fn encode_frame<M: Serialize>(message: &M, out: &mut [u8]) -> Result<usize, WireError> {
    let mut payload = [0u8; MAX_MESSAGE_LEN + CRC_LEN];
    let body_len = postcard::to_slice(message, &mut payload[..MAX_MESSAGE_LEN])
        .map_err(|_| WireError::TooLong)?
        .len();
    let crc = crate::CRC32.checksum(&payload[..body_len]);
    let total = body_len + CRC_LEN;
    payload[body_len..total].copy_from_slice(&crc.to_le_bytes());
    let encoded =
        cobs::try_encode(&payload[..total], out).map_err(|_| WireError::BufferTooSmall)?;
    let end = out.get_mut(encoded).ok_or(WireError::BufferTooSmall)?;
    *end = TERMINATOR;
    Ok(encoded + 1)
}

/// Terminator, COBS, CRC, postcard, in that order, each refusing what it
/// cannot vouch for.
fn decode_frame<M: DeserializeOwned>(frame: &mut [u8]) -> Result<M, WireError> {
    let frame = match frame.split_last_mut() {
        Some((&mut TERMINATOR, body)) => body,
        _ => frame,
    };
    if frame.len() > MAX_FRAME_LEN {
        return Err(WireError::TooLong);
    }
    if frame.is_empty() || frame.contains(&TERMINATOR) {
        return Err(WireError::Cobs);
    }
    let len = cobs::decode_in_place(frame).map_err(|_| WireError::Cobs)?;
    let payload = frame.get(..len).ok_or(WireError::Cobs)?;
    let body_len = len.checked_sub(CRC_LEN).ok_or(WireError::Truncated)?;
    let (body, trailer) = payload.split_at(body_len);
    let mut crc = [0u8; CRC_LEN];
    crc.copy_from_slice(trailer);
    if crate::CRC32.checksum(body) != u32::from_le_bytes(crc) {
        return Err(WireError::Crc);
    }
    let (message, rest) = postcard::take_from_bytes(body).map_err(|_| WireError::Postcard)?;
    if rest.is_empty() {
        Ok(message)
    } else {
        Err(WireError::TrailingBytes)
    }
}

#[cfg(test)]
mod tests;
