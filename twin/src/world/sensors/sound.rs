//! Microphone sound energy over the reading period.
//!
//! Laws: incoherent sources add in power. Each point source falls 20·log10(d)
//! from its level at 1 m (spherical spreading). Sources: room background, the
//! dock's hum while on, the dock's relay clicks (a click's energy spread over the
//! reading period), and the robot's own motors, whose noise power grows with the
//! square of their current. A per-reading fluctuation in dB models the
//! randomness of short-term energy.
//!
//! Must not know: audio sampling. Invariant: reading ≥ background − fluctuation.

use super::SenseContext;
use crate::world::config::{MicParams, MountPose};
use crate::world::detmath as dm;
use crate::world::noise::NoiseStream;

/// Duration of one relay click, seconds.
const CLICK_S: f32 = 0.01;

#[derive(Debug, Clone)]
pub(super) struct Microphone {
    p: MicParams,
}

fn power(db: f32) -> f32 {
    dm::powf(10.0, 0.1 * db)
}

impl Microphone {
    pub(super) fn new(p: &MicParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> f32 {
        let at = ctx.mount_pose(mount).translation;
        let d = (at - ctx.dock.hum_source).length().max(0.05);
        let spread = 20.0 * dm::log10(d);
        let mut p = power(ctx.background_db_spl);
        if ctx.emission.hum {
            p += power(ctx.lures.hum_db_spl_at_1m - spread);
        }
        if ctx.clicks > 0 && ctx.since_last_s > 0.0 {
            let fraction = (ctx.clicks as f32 * CLICK_S / ctx.since_last_s).min(1.0);
            p += fraction * power(ctx.lures.click_db_spl_at_1m - spread);
        }
        let motor_a: f32 = ctx.power.motor_current_a.iter().map(|i| i.abs()).sum();
        if motor_a > 0.0 {
            p += power(self.p.motor_noise_db_spl_at_1a) * motor_a * motor_a;
        }
        10.0 * dm::log10(p) + ctx.noise(s, self.p.fluctuation_db)
    }
}
