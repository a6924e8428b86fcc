//! Temperatures: air at the shell, and the MCU die.
//!
//! Laws: the air near the robot is the room's, plus the dock's warmth falling
//! off as exp(−d/r) from the dock, plus a fraction of the body's own heating
//! (motors, cell, logic; first-order lag integrated in `power.rs`). The MCU die
//! is its own first-order lag over its dissipation; its on-chip sensor has a
//! fixed per-chip offset and noise.
//!
//! Must not know: ADC codes. Invariant: finite for finite inputs.

use super::SenseContext;
use crate::world::config::{McuTemperatureParams, MountPose, TemperatureParams};
use crate::world::detmath as dm;
use crate::world::noise::NoiseStream;

#[derive(Debug, Clone)]
pub(super) struct AirTemperature {
    p: TemperatureParams,
}

/// Air temperature at a point without the robot's own heating, °C.
pub fn local_air_c(ambient_c: f32, warmth_c: f32, warmth_radius_m: f32, dist_m: f32) -> f32 {
    ambient_c + warmth_c * dm::exp(-dist_m / warmth_radius_m)
}

impl AirTemperature {
    pub(super) fn new(p: &TemperatureParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> f32 {
        let at = ctx.mount_pose(mount).translation;
        let d = (at - ctx.dock.warm_spot).length();
        let air = local_air_c(
            ctx.ambient_c,
            ctx.lures.warmth_c,
            ctx.lures.warmth_radius_m,
            d,
        );
        air + self.p.self_heating_coupling * ctx.body_rise_k + ctx.noise(s, self.p.noise_c)
    }
}

#[derive(Debug, Clone)]
pub(super) struct McuTemperature {
    p: McuTemperatureParams,
    offset_c: f32,
}

impl McuTemperature {
    pub(super) fn new(p: &McuTemperatureParams, s: &mut NoiseStream) -> Self {
        Self {
            p: p.clone(),
            offset_c: s.normal(p.offset_sigma_c),
        }
    }

    pub(super) fn read(&mut self, ctx: &SenseContext<'_>, s: &mut NoiseStream) -> f32 {
        let offset = if ctx.noise_on { self.offset_c } else { 0.0 };
        ctx.mcu_temp_c + offset + ctx.noise(s, self.p.noise_c)
    }
}
