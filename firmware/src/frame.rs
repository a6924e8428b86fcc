//! The two frames that cross the body boundary each tick: sensor counts in,
//! actuator counts out. Plain data, no behaviour.
//!
//! Values are raw `i16` counts in the units of the body schema's channels;
//! what a count means physically is the board's business, never the core's.

/// What the board sampled this tick: one raw count per sensor channel, and the
/// virtual time (organism tick index) the samples belong to.
///
/// Only the first `schema.sensors.len()` counts are meaningful; the rest of the
/// build's maximum `S` is ignored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorFrame<const S: usize> {
    /// Virtual time: the tick this frame was sampled at.
    pub tick: u32,
    /// Raw counts, indexed by sensor channel.
    pub counts: [i16; S],
}

impl<const S: usize> SensorFrame<S> {
    /// A frame of zeros at `tick`.
    #[must_use]
    pub const fn zeroed(tick: u32) -> Self {
        Self {
            tick,
            counts: [0; S],
        }
    }
}

/// The cost of one tick as the board measured it. The core never fills this
/// in: it cannot measure itself honestly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickCost {
    /// CPU cycles spent in the organism tick (0 where unknown).
    pub cycles: u32,
    /// Instructions retired in the organism tick (0 where unknown).
    pub instructions: u32,
}

/// The organism's answer to one sensor frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ActionFrame<const A: usize> {
    /// The tick of the sensor frame this answers.
    pub tick: u32,
    /// Raw counts, indexed by actuator channel; always inside the schema's
    /// range, rate limit and safety envelope.
    pub counts: [i16; A],
    /// Filled in by the board after the tick.
    pub cost: TickCost,
}

impl<const A: usize> ActionFrame<A> {
    /// An all-zero action at `tick`.
    #[must_use]
    pub const fn zeroed(tick: u32) -> Self {
        Self {
            tick,
            counts: [0; A],
            cost: TickCost {
                cycles: 0,
                instructions: 0,
            },
        }
    }
}
