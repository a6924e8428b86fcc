//! Worst-case encoded sizes, computed by hand from postcard's rules and
//! checked by tests against encodings of extreme values.
//!
//! postcard writes integers as varints (zigzag for signed), so a message's
//! length depends on its values; buffers must be sized for the worst case.
//! The rules used: `u8`/`bool` 1 byte; `u16`/`i16` at most 3; `u32`/`i32`
//! at most 5; `u64` at most 10; a fixed-point number is its `i32` bits; an
//! enum is its variant index (1 byte below 128 variants) then its fields; a
//! vector or string is a varint length then its items.
//!
//! Invariant: for every `S ≤ WIRE_MAX_SENSORS` and `A ≤ WIRE_MAX_ACTUATORS`
//! each function here bounds the encoding of every value of its type, and
//! the bound is reached by some value (the tests encode it).

use crate::organism::action_code::MAX_CODED_ACTUATORS;
use crate::organism::coupling::{MAX_COUPLINGS, OCV_POINTS, VARIABLES};
use crate::schema::NAME_LEN;

/// Payload bytes carried by one [`super::TransferChunk`].
pub const CHUNK_LEN: usize = 256;
/// Longest log text, in bytes.
pub const LOG_TEXT_LEN: usize = 96;
/// Longest raw defmt frame a [`super::BoardMessage::Defmt`] carries, in
/// bytes: an index, a timestamp and a few arguments fit many times over,
/// and the message stays shorter than a transfer chunk, so
/// [`MAX_FRAME_LEN`] does not grow.
pub const DEFMT_FRAME_LEN: usize = 128;
/// Most sensor channels a frame is sized for (the organism's channel masks
/// are `u32`).
pub const WIRE_MAX_SENSORS: usize = 32;
/// Most actuator channels a frame is sized for (action codes fit a `u16`).
pub const WIRE_MAX_ACTUATORS: usize = MAX_CODED_ACTUATORS;

const U8: usize = 1;
const U16: usize = 3;
const U32: usize = 5;
const U64: usize = 10;
const I16: usize = 3;
const FX: usize = 5;
const TAG: usize = 1;

/// Bytes of the varint encoding of `n`.
pub const fn varint_len(n: usize) -> usize {
    let mut len = 1;
    let mut rest = n >> 7;
    while rest != 0 {
        len += 1;
        rest >>= 7;
    }
    len
}

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// A [`super::Hello`].
pub const HELLO_MAX_LEN: usize = U16 + 3 * U8 + U32 + U8 + U8 + U16 + U32;
/// A [`super::TransferChunk`].
pub const TRANSFER_CHUNK_MAX_LEN: usize = 3 * U32 + varint_len(CHUNK_LEN) + CHUNK_LEN;

/// A [`super::SensorFrameMsg`] of `sensors` channels.
pub const fn sensor_frame_msg_max_len(sensors: usize) -> usize {
    2 * U32 + varint_len(sensors) + sensors * I16
}

/// An [`super::ActionFrameMsg`] of `actuators` channels.
pub const fn action_frame_msg_max_len(actuators: usize) -> usize {
    2 * U32 + varint_len(actuators) + actuators * I16 + 2 * U32
}

/// A [`super::HostMessage`] for a build of `sensors` channels.
pub const fn host_message_max_len(sensors: usize) -> usize {
    TAG + max(
        max(TRANSFER_CHUNK_MAX_LEN, sensor_frame_msg_max_len(sensors)),
        max(U32, U8),
    )
}

/// A [`super::BoardMessage`] for a build of `actuators` channels.
pub const fn board_message_max_len(actuators: usize) -> usize {
    let error = TAG + U32;
    let log = TAG + varint_len(LOG_TEXT_LEN) + LOG_TEXT_LEN;
    let defmt = varint_len(DEFMT_FRAME_LEN) + DEFMT_FRAME_LEN;
    TAG + max(
        max(max(HELLO_MAX_LEN, TRANSFER_CHUNK_MAX_LEN), defmt),
        max(
            max(action_frame_msg_max_len(actuators), U32),
            max(error, log),
        ),
    )
}

/// A terminated frame around a message of `message_len` bytes: CRC, COBS
/// overhead (one byte per 254, rounded up), terminator.
pub const fn frame_max_len(message_len: usize) -> usize {
    cobs::max_encoding_length(message_len + super::CRC_LEN) + 1
}

/// The longest message of either direction, for any body within the wire
/// maxima.
pub const MAX_MESSAGE_LEN: usize = max(
    host_message_max_len(WIRE_MAX_SENSORS),
    board_message_max_len(WIRE_MAX_ACTUATORS),
);

/// The longest frame, terminator included: size receive and transmit
/// buffers with this.
pub const MAX_FRAME_LEN: usize = frame_max_len(MAX_MESSAGE_LEN);

const SENSOR_CHANNEL_MAX_LEN: usize =
    varint_len(NAME_LEN) + NAME_LEN + U16 + 2 * I16 + U8 + I16 + U8;
const ACTUATOR_CHANNEL_MAX_LEN: usize = varint_len(NAME_LEN) + NAME_LEN + U16 + 5 * I16 + 3 * FX;
// target, mode, transform (Pain: tag, channel, 2 Fx; ArcTangentEnergy: tag,
// channel, i16, ChargeSource::Channel tag, channel, 2 i16; FuelGauge: tag,
// 2 channels, i32 capacity, u16, the OCV table, i16, Fx), gain, offset,
// inhibited, modulation.
const TRANSFORM_MAX_LEN: usize = max(
    max(
        TAG + U8 + 2 * FX,
        TAG + U8 + I16 + TAG + max(U8 + 2 * I16, U32),
    ),
    TAG + 2 * U8 + U32 + U16 + OCV_POINTS * I16 + I16 + FX,
);
const COUPLING_MAX_LEN: usize = TAG + TAG + TRANSFORM_MAX_LEN + FX + FX + U8 + FX;
// bands, level time constants, the scalar numbers and two u8.
const PARAMS_MAX_LEN: usize =
    2 * VARIABLES * FX + VARIABLES * FX + crate::organism::params::PARAMS.len() * FX + 2 * U8;
// four switches, two channel masks, four switches.
const ABLATIONS_MAX_LEN: usize = 4 * U8 + 2 * U32 + 4 * U8;

/// The canonical configuration encoding ([`super::encode_config`]) of a
/// body with `sensors` and `actuators` channels and a full coupling table.
pub const fn config_max_len(sensors: usize, actuators: usize) -> usize {
    U8 + varint_len(sensors)
        + sensors * SENSOR_CHANNEL_MAX_LEN
        + varint_len(actuators)
        + actuators * ACTUATOR_CHANNEL_MAX_LEN
        + varint_len(MAX_COUPLINGS)
        + MAX_COUPLINGS * COUPLING_MAX_LEN
        + PARAMS_MAX_LEN
        + ABLATIONS_MAX_LEN
        + U64
}

/// The longest configuration of any body within the wire maxima: the size
/// of the board's reassembly buffer.
pub const MAX_CONFIG_LEN: usize = config_max_len(WIRE_MAX_SENSORS, WIRE_MAX_ACTUATORS);
