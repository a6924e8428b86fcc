//! The body schema: what channels the body has, described as data.
//!
//! The core sees channel *indices* and these descriptors, never meanings. A
//! channel's `name` is for people and logs; no code path of the core reads it.
//! A `kind` is an opaque tag that the core only ever compares for equality
//! (to match channels when a life moves into another body).
//!
//! Invariant: [`BodySchema::fingerprint`] depends on every descriptor field
//! except names, on channel order, and on nothing else.

use crate::fixed_point::Fx;
use heapless::{String, Vec};
use serde::{Deserialize, Serialize};

/// Longest channel name kept, in bytes.
pub const NAME_LEN: usize = 16;

/// A channel's human-readable name. Never read by the core.
pub type ChannelName = String<NAME_LEN>;

/// An opaque channel kind tag. Boards define the well-known values; the core
/// only tests two kinds for equality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ChannelKind(pub u16);

/// One sensor channel.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorChannel {
    /// For people and logs only.
    pub name: ChannelName,
    /// Opaque tag used to match channels across bodies.
    pub kind: ChannelKind,
    /// Lowest raw count the channel produces.
    pub min: i16,
    /// Highest raw count the channel produces.
    pub max: i16,
    /// How often the board refreshes it.
    pub rate_hz: u8,
    /// Where it points on the chassis, in degrees; distinguishes twins such as
    /// a left and a right photodiode, so memory keys can tell them apart
    /// without knowing their index.
    pub mount_deg: i16,
    /// Bins for the place-cell key over this channel's slow reading; 0 keeps
    /// the channel out of spatial memory.
    pub place_bins: u8,
}

/// One actuator channel.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ActuatorChannel {
    /// For people and logs only.
    pub name: ChannelName,
    /// Opaque tag used to match channels across bodies.
    pub kind: ChannelKind,
    /// Count that means full negative command (normalised −1).
    pub min: i16,
    /// Count that means full positive command (normalised +1).
    pub max: i16,
    /// Largest change of the count from one tick to the next.
    pub rate_limit: i16,
    /// The envelope the count never leaves, inside `min..=max`.
    pub safe_min: i16,
    /// See `safe_min`.
    pub safe_max: i16,
    /// Energy drained per tick at full command, in energy units (0..1).
    pub energy_cost: Fx,
    /// Fatigue added per tick at full command.
    pub fatigue_cost: Fx,
    /// Where persistence pulls the normalised command (−1..1) when nothing
    /// else acts: the body's idle gait, given as data.
    pub drift: Fx,
}

/// A body: up to `S` sensor and `A` actuator channels (the build maxima).
/// The active counts are the vectors' lengths.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BodySchema<const S: usize, const A: usize> {
    /// Sensor channels, by index.
    pub sensors: Vec<SensorChannel, S>,
    /// Actuator channels, by index.
    pub actuators: Vec<ActuatorChannel, A>,
}

/// Why a schema was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SchemaError {
    /// A sensor channel has `min >= max`.
    EmptySensorRange {
        /// Offending channel index.
        channel: u8,
    },
    /// An actuator has `min >= max`, a safety envelope outside its range, or
    /// a non-positive rate limit.
    BadActuatorLimits {
        /// Offending channel index.
        channel: u8,
    },
}

impl<const S: usize, const A: usize> BodySchema<S, A> {
    /// A body with no channels.
    pub const fn empty() -> Self {
        Self {
            sensors: Vec::new(),
            actuators: Vec::new(),
        }
    }

    /// Checks every descriptor; the organism refuses a schema that fails.
    pub fn validate(&self) -> Result<(), SchemaError> {
        for (i, s) in self.sensors.iter().enumerate() {
            if s.min >= s.max {
                return Err(SchemaError::EmptySensorRange { channel: i as u8 });
            }
        }
        for (i, a) in self.actuators.iter().enumerate() {
            let ok = a.min < a.max
                && a.min <= a.safe_min
                && a.safe_min <= a.safe_max
                && a.safe_max <= a.max
                && a.rate_limit > 0;
            if !ok {
                return Err(SchemaError::BadActuatorLimits { channel: i as u8 });
            }
        }
        Ok(())
    }

    /// CRC-32 over the canonical postcard encoding of the schema without
    /// names. Stable across targets (no `usize`, no `Hash`).
    pub fn fingerprint(&self) -> u32 {
        let mut digest = crate::CRC32.digest();
        canonical::feed(
            &mut digest,
            &(self.sensors.len() as u8, self.actuators.len() as u8),
        );
        for s in &self.sensors {
            canonical::feed(&mut digest, &s.canonical());
        }
        for a in &self.actuators {
            canonical::feed(&mut digest, &a.canonical());
        }
        digest.finalize()
    }
}

impl SensorChannel {
    /// Every field but the name, in a fixed order.
    fn canonical(&self) -> impl Serialize {
        (
            self.kind,
            self.min,
            self.max,
            self.rate_hz,
            self.mount_deg,
            self.place_bins,
        )
    }

    /// CRC-32 of this channel's canonical descriptor: how memory keys name a
    /// channel without using its index.
    pub fn descriptor_hash(&self) -> u32 {
        canonical::hash(&self.canonical())
    }

    /// Whether two channels are the same kind of sensor, bar the name.
    pub fn same_descriptor(&self, other: &Self) -> bool {
        self.descriptor_hash() == other.descriptor_hash()
    }
}

impl ActuatorChannel {
    /// Every field but the name, in a fixed order.
    fn canonical(&self) -> impl Serialize {
        (
            self.kind,
            (
                self.min,
                self.max,
                self.rate_limit,
                self.safe_min,
                self.safe_max,
            ),
            (self.energy_cost, self.fatigue_cost, self.drift),
        )
    }

    /// CRC-32 of this channel's canonical descriptor: how the core orders
    /// actuators (its noise draws) without using their indices.
    pub fn descriptor_hash(&self) -> u32 {
        canonical::hash(&self.canonical())
    }
}

mod canonical {
    use serde::Serialize;

    /// Feeds the postcard encoding of `value` to a CRC digest. Descriptors
    /// are a few bytes, far below the buffer.
    pub fn feed(digest: &mut crc::Digest<'_, u32>, value: &impl Serialize) {
        let mut buf = [0u8; 64];
        if let Ok(bytes) = postcard::to_slice(value, &mut buf) {
            digest.update(bytes);
        }
    }

    /// CRC-32 of the postcard encoding of one descriptor.
    pub fn hash(value: &impl Serialize) -> u32 {
        let mut digest = crate::CRC32.digest();
        feed(&mut digest, value);
        digest.finalize()
    }
}
