//! Directional beacon receiver: one infrared channel per dock beam.
//!
//! Laws: beam `b` has a flat sector of half-width `half_width_deg` around its
//! centre angle from the dock axis, rolling off as cos² over `edge_deg`, so a
//! receiver sees a beam only from within its sector: left, centre and right
//! beams partition the approach and give a gradient into the mouth. Received
//! irradiance is `I·g(β)·cos θ / d²` (inverse square, cosine at the receiver),
//! zero outside the receiver's field of view, behind the dock, or when a fixed
//! body blocks the line of sight. Noise is relative.
//!
//! Must not know: demodulation or codes. Invariant: readings ≥ 0, one per beam.

use crate::world::detmath as dm;
use rapier3d::prelude::*;

use super::SenseContext;
use crate::world::config::{BeaconParams, BeamConfig, MountPose};
use crate::world::noise::NoiseStream;

#[derive(Debug, Clone)]
pub(super) struct BeaconReceiver {
    p: BeaconParams,
}

/// Angular gain of a beam at `beta_deg` from the dock axis, 0..1.
pub(super) fn beam_gain(b: &BeamConfig, beta_deg: f32) -> f32 {
    let off = (beta_deg - b.centre_deg).abs() - b.half_width_deg;
    if off <= 0.0 {
        1.0
    } else if off >= b.edge_deg {
        0.0
    } else {
        let c = dm::cos(0.5 * core::f32::consts::PI * off / b.edge_deg);
        c * c
    }
}

impl BeaconReceiver {
    pub(super) fn new(p: &BeaconParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
        out: &mut Vec<f32>,
    ) {
        let pose = ctx.mount_pose(mount);
        let at = pose.translation;
        let normal = pose.rotation * Vector::X;
        let src = ctx.dock.emitter;
        let d = src - at;
        let dist2 = d.length_squared().max(1.0e-4);
        let cos_inc = normal.dot(d) / dist2.sqrt();
        let in_fov = cos_inc > dm::cos(self.p.half_fov_deg.to_radians());
        let rel = ctx.dock.frame.local(at) - ctx.dock.frame.local(src);
        let beta_deg = dm::atan2(rel.y, rel.x).to_degrees();
        let visible =
            in_fov && rel.x > 0.0 && ctx.emission.beams_level > 0.0 && ctx.line_of_sight(at, src);
        for b in &ctx.lures.beams {
            let e = if visible {
                b.intensity_mw_sr * ctx.emission.beams_level * beam_gain(b, beta_deg) * cos_inc
                    / dist2
            } else {
                0.0
            };
            out.push((e * (1.0 + ctx.noise(s, self.p.relative_noise))).max(0.0));
        }
    }
}
