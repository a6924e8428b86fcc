//! RF received signal strength of the dock's beacon.
//!
//! Law (log-distance path loss with log-normal shadowing):
//! `RSSI = P_tx + G(β) − L(1 m) − 10·n·log10(d / 1 m) + X_σ(x, y) + F − W`
//! where `G(β)` is a cardioid antenna pattern in dB along the dock axis, `X_σ` a
//! seeded spatially correlated shadowing field (same place, same excess loss),
//! `F` per-reading fast fading, and `W` a fixed penetration loss when a fixed
//! body blocks the direct path. With the beacon off the receiver reports its
//! noise floor.
//!
//! Must not know: packet formats. Invariant: reading ≥ the noise floor.

use super::SenseContext;
use crate::world::config::MountPose;
use crate::world::detmath as dm;
use crate::world::noise::{CorrelatedField, NoiseStream, twin_stream_seed};

/// Receiver sensitivity floor, dBm.
const NOISE_FLOOR_DBM: f32 = -100.0;
/// Loss through one obstacle (furniture, a box), dB.
const OBSTRUCTION_LOSS_DB: f32 = 6.0;

#[derive(Debug, Clone)]
pub(super) struct Rssi {
    seed: u64,
}

impl Rssi {
    pub(super) fn new(world_seed: u64) -> Self {
        Self {
            seed: twin_stream_seed(world_seed, "rf/shadowing"),
        }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> f32 {
        let l = ctx.lures;
        let at = ctx.mount_pose(mount).translation;
        let src = ctx.dock.emitter;
        if ctx.emission.rf_duty <= 0.0 {
            return NOISE_FLOOR_DBM + ctx.noise(s, 1.0).abs();
        }
        let dist = (at - src).length().max(0.05);
        let rel = ctx.dock.frame.local(at) - ctx.dock.frame.local(src);
        let cos_beta = rel.x / rel.length().max(1.0e-6);
        let gain =
            l.rf_back_gain_db + (l.rf_front_gain_db - l.rf_back_gain_db) * 0.5 * (1.0 + cos_beta);
        let shadow = if ctx.noise_on {
            l.rf_shadowing_sigma_db
                * CorrelatedField::new(self.seed, l.rf_shadowing_length_m).at(at.x, at.y)
        } else {
            0.0
        };
        let blocked = if ctx.line_of_sight(at, src) {
            0.0
        } else {
            OBSTRUCTION_LOSS_DB
        };
        let rssi = l.rf_tx_power_dbm + ctx.emission.rf_power_offset_db + gain
            - l.rf_loss_at_1m_db
            - 10.0 * l.rf_path_loss_exponent * dm::log10(dist)
            + shadow
            + ctx.noise(s, l.rf_fading_sigma_db)
            - blocked;
        rssi.max(NOISE_FLOOR_DBM)
    }
}
