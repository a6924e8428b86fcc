//! Ambient light sensor (a photodiode with a cosine response).
//!
//! Laws: each point source contributes illuminance `E = I·cos θ / d²` (inverse
//! square and Lambert's cosine law at the sensor), zero when the source is
//! behind the sensor or occluded by a fixed body (ray cast). A window is a
//! Lambertian emitter: its intensity towards the sensor falls with the cosine of
//! the angle from its normal and follows the day/night cycle. The dock's LED
//! beacon is an isotropic source at the station's current LED level. Diffuse
//! room light adds more for an upward-facing sensor. Noise is relative.
//!
//! Must not know: ADC gain. Invariant: reading ≥ 0.

use crate::world::detmath as dm;
use rapier3d::prelude::*;

use super::SenseContext;
use crate::world::config::{LightKind, LightParams, MountPose};
use crate::world::noise::NoiseStream;

#[derive(Debug, Clone)]
pub(super) struct LightSensor {
    p: LightParams,
}

/// Illuminance from one point source of intensity `cd` at `src`, lux.
pub(super) fn point_lux(
    ctx: &SenseContext<'_>,
    at: Vector,
    normal: Vector,
    src: Vector,
    cd: f32,
) -> f32 {
    if cd <= 0.0 {
        return 0.0;
    }
    let d = src - at;
    let dist2 = d.length_squared().max(1.0e-4);
    let cos_inc = normal.dot(d) / dist2.sqrt();
    if cos_inc <= 0.0 || !ctx.line_of_sight(at, src) {
        return 0.0;
    }
    cd * cos_inc / dist2
}

impl LightSensor {
    pub(super) fn new(p: &LightParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> f32 {
        let pose = ctx.mount_pose(mount);
        let at = pose.translation;
        let normal = pose.rotation * Vector::X;
        let mut lux = ctx.diffuse_lux * (0.5 + 0.5 * normal.z);
        for light in &ctx.arena.lights {
            let mut cd = ctx.arena.intensity_cd(light, ctx.time_s);
            let c = &light.config;
            let src = Vector::new(c.x_m, c.y_m, c.z_m);
            if c.kind == LightKind::Window {
                let yaw = c.facing_yaw_deg.to_radians();
                let facing = Vector::new(dm::cos(yaw), dm::sin(yaw), 0.0);
                let to_sensor = (at - src).normalize_or_zero();
                cd *= facing.dot(to_sensor).max(0.0);
            }
            lux += point_lux(ctx, at, normal, src, cd);
        }
        let led_cd = ctx.lures.led_intensity_cd * ctx.emission.led_level;
        lux += point_lux(ctx, at, normal, ctx.dock.emitter, led_cd);
        for led in ctx.other_leds {
            lux += point_lux(ctx, at, normal, led.at, led.cd);
        }
        (lux * (1.0 + ctx.noise(s, self.p.relative_noise))).max(0.0)
    }
}
