//! Time-of-flight range finder: a ray cast along the sensor axis.
//!
//! Law: the reading is the distance to the first fixed surface along the axis,
//! with Gaussian noise growing linearly with range (`σ = σ0 + k·d`); with no
//! return inside `max_range_m` the sensor reports `max_range_m`.
//!
//! Must not know: ADC or I²C encoding. Invariant: 0 ≤ reading ≤ max range.

use rapier3d::prelude::*;

use super::SenseContext;
use crate::world::config::{MountPose, TofParams};
use crate::world::noise::NoiseStream;

#[derive(Debug, Clone)]
pub(super) struct Tof {
    p: TofParams,
}

impl Tof {
    pub(super) fn new(p: &TofParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> f32 {
        let pose = ctx.mount_pose(mount);
        let dir = pose.rotation * Vector::X;
        let ray = Ray::new(pose.translation, dir);
        match ctx
            .physics
            .cast_ray(&ray, self.p.max_range_m, true, ctx.sight())
        {
            Some((_, toi)) => {
                let sigma = self.p.sigma_m + self.p.sigma_per_m * toi;
                (toi + ctx.noise(s, sigma)).clamp(0.0, self.p.max_range_m)
            }
            None => self.p.max_range_m,
        }
    }
}
