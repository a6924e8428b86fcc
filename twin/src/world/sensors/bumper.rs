//! Front bumper switch.
//!
//! Law: the switch closes when the force on the front shell arc exceeds its
//! threshold. The shell's travel latches a short impact until the next reading,
//! so the reading uses the peak force since the previous one.
//!
//! Invariant: reads exactly 0.0 (open) or 1.0 (closed).

use super::SenseContext;

#[derive(Debug, Clone)]
pub(super) struct Bumper;

impl Bumper {
    pub(super) fn read(&mut self, ctx: &SenseContext<'_>) -> f32 {
        if ctx.bumper_peak_n >= ctx.bumper_threshold_n {
            1.0
        } else {
            0.0
        }
    }
}
