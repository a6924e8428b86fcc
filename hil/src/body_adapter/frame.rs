//! Frame composition: one tick's driver samples into a sensor frame through
//! the wiring, a plain function of its arguments so every backend sends the
//! same frame.
//!
//! Invariant: every count of a composed frame lies inside its schema
//! channel's `min..=max`, and counts past the active channels are 0.

use emergent_firmware::board::{BoardWiring, Sample};
use emergent_firmware::frame::SensorFrame;

use super::{ACTUATORS, SENSORS};

/// What [`compose_frame`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameReport {
    /// Counts pulled back into the schema range.
    pub out_of_schema: u16,
    /// Samples no channel is wired to.
    pub unwired: u16,
}

/// The count a dead part gives: 0, or the range bound nearest 0 when 0 is
/// outside the range. A dead part reads a fixed value, not noise.
#[must_use]
pub fn dead_count(min: i16, max: i16) -> i16 {
    0i16.clamp(min.min(max), max.max(min))
}

/// Builds one sensor frame from this tick's driver samples: a plain
/// function of its arguments, so every backend sends the same frame.
///
/// `previous` supplies the counts of channels with no sample this tick
/// (slow sensors hold their last value); `ranges` are the schema's active
/// channels' `(min, max)`; a `masked` channel reads [`dead_count`]; every
/// count is then held to its range, and counts past the active channels are
/// 0.
#[must_use = "composing a frame changes nothing: the frame is the only result"]
pub fn compose_frame(
    wiring: &BoardWiring<SENSORS, ACTUATORS>,
    ranges: &[(i16, i16)],
    masked: &[bool; SENSORS],
    previous: &SensorFrame<SENSORS>,
    samples: &[Sample],
    tick: u32,
) -> (SensorFrame<SENSORS>, FrameReport) {
    let mut frame = *previous;
    frame.tick = tick;
    let fill = wiring.fill(&mut frame, samples);
    let mut report = FrameReport {
        out_of_schema: 0,
        unwired: fill.unmapped,
    };
    for (i, count) in frame.counts.iter_mut().enumerate() {
        let Some(&(min, max)) = ranges.get(i) else {
            *count = 0;
            continue;
        };
        if masked[i] {
            *count = dead_count(min, max);
            continue;
        }
        let held = (*count).clamp(min.min(max), max.max(min));
        if held != *count {
            report.out_of_schema = report.out_of_schema.saturating_add(1);
            *count = held;
        }
    }
    (frame, report)
}
