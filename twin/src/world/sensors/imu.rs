//! IMU: accelerometer and gyroscope in the sensor's axes.
//!
//! Laws: the accelerometer measures specific force `f = a − g` (so a robot at
//! rest reads +g upwards), with `a` the acceleration of the mount point, taken
//! as the change of its velocity `v + ω × r` since the previous reading (what an
//! on-chip low-pass filter at the read rate passes). The gyro measures body
//! angular velocity. Both carry a fixed per-world bias, white noise and, for the
//! accelerometer, vibration noise proportional to motor current.
//!
//! Must not know: register scales. Invariant: at rest on a level floor with noise
//! off, accel reads (0, 0, g) + bias.

use rapier3d::prelude::*;

use super::SenseContext;
use crate::world::config::{ImuParams, MountPose};
use crate::world::noise::{Fnv1a64, NoiseStream};

#[derive(Debug, Clone)]
pub(super) struct Imu {
    p: ImuParams,
    accel_bias: Vector,
    gyro_bias: Vector,
    last_point_velocity: Option<Vector>,
}

impl Imu {
    pub(super) fn new(p: &ImuParams, s: &mut NoiseStream) -> Self {
        let mut v = |sigma: f32| Vector::new(s.normal(sigma), s.normal(sigma), s.normal(sigma));
        let accel_bias = v(p.accel_bias_sigma_m_s2);
        let gyro_bias = v(p.gyro_bias_sigma_rad_s);
        Self {
            p: p.clone(),
            accel_bias,
            gyro_bias,
            last_point_velocity: None,
        }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> [f32; 6] {
        let pose = ctx.mount_pose(mount);
        let r = pose.translation - ctx.chassis.translation;
        let v_point = ctx.linvel + ctx.angvel.cross(r);
        let accel = match self.last_point_velocity {
            Some(prev) if ctx.since_last_s > 0.0 => (v_point - prev) / ctx.since_last_s,
            _ => Vector::ZERO,
        };
        self.last_point_velocity = Some(v_point);
        let specific = accel + Vector::Z * ctx.gravity_m_s2;
        let inv = pose.rotation.inverse();
        let f = inv * specific;
        let w = inv * ctx.angvel;
        let motor_a: f32 = ctx.power.motor_current_a.iter().map(|i| i.abs()).sum();
        let sa = self.p.accel_noise_m_s2 + self.p.motor_vibration_m_s2_per_a * motor_a;
        let sg = self.p.gyro_noise_rad_s;
        let (ab, gb) = if ctx.noise_on {
            (self.accel_bias, self.gyro_bias)
        } else {
            (Vector::ZERO, Vector::ZERO)
        };
        [
            f.x + ab.x + ctx.noise(s, sa),
            f.y + ab.y + ctx.noise(s, sa),
            f.z + ab.z + ctx.noise(s, sa),
            w.x + gb.x + ctx.noise(s, sg),
            w.y + gb.y + ctx.noise(s, sg),
            w.z + gb.z + ctx.noise(s, sg),
        ]
    }

    pub(super) fn hash_into(&self, h: &mut Fnv1a64) {
        if let Some(v) = self.last_point_velocity {
            h.f32(v.x);
            h.f32(v.y);
            h.f32(v.z);
        }
    }
}
