//! The dock's infrared beams and the two receivers that see them: a
//! decoding beacon receiver (one channel per beam) and a demodulating
//! receiver with an analogue strength output (one channel, all beams).
//!
//! Laws, shared by both: beam `b` has a flat sector of half-width
//! `half_width_deg` around its centre angle from the dock axis, rolling off
//! as cos² over `edge_deg`; a wide, flat "flood" beam covers the room and
//! narrow beams partition the approach into the mouth. A receiver at
//! distance `d` from the emitter, its axis at angle θ to the emitter, gets
//! `E_b = I_b·level·g_b(β)·r(θ) / d²` (inverse square; `r` the receiver's
//! angular response), and nothing from behind the dock, from behind the
//! receiver, or when a fixed body blocks the line of sight.
//! - The beacon receiver's response is `r = cos θ` inside its field of view
//!   and 0 outside; it reports each beam apart. Noise is relative.
//! - The strength receiver (a 38 kHz photodiode front end) demodulates the
//!   carrier all beams share, so it reports their sum, `Σ E_b`, with a
//!   cosine-like response `r = cosᵐ θ`. Noise is relative plus an additive
//!   floor (its own amplifier noise). Lamps, the window and the dock's LED
//!   are not modulated at the carrier and never enter it; the receiver's
//!   desensitisation by strong sunlight is not modelled.
//!
//! Must not know: codes, the receiver's log detector or its threshold (the
//! rig's body adapter owns those). Invariant: readings ≥ 0, one per beam
//! for the beacon receiver, one in all for the strength receiver; a
//! reading never depends on any light source but the dock's beams.

use crate::world::detmath as dm;
use rapier3d::prelude::*;

use super::SenseContext;
use crate::world::config::{BeaconParams, BeamConfig, InfraredParams, MountPose};
use crate::world::noise::NoiseStream;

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

/// The path from the dock's emitter to one receiver, which every beam
/// shares.
struct BeamPath {
    /// Cosine of the angle between the receiver's axis and the emitter.
    cos_inc: f32,
    /// Squared distance, m² (at least 1 cm²).
    dist2: f32,
    /// Bearing of the receiver from the dock axis, degrees.
    beta_deg: f32,
    /// In front of the dock and of the receiver, beams on, nothing fixed
    /// in between.
    open: bool,
}

impl BeamPath {
    fn new(ctx: &SenseContext<'_>, mount: &MountPose) -> Self {
        let pose = ctx.mount_pose(mount);
        let at = pose.translation;
        let normal = pose.rotation * Vector::X;
        let src = ctx.dock.emitter;
        let d = src - at;
        let dist2 = d.length_squared().max(1.0e-4);
        let cos_inc = normal.dot(d) / dist2.sqrt();
        let rel = ctx.dock.frame.local(at) - ctx.dock.frame.local(src);
        let beta_deg = dm::atan2(rel.y, rel.x).to_degrees();
        let open = cos_inc > 0.0
            && rel.x > 0.0
            && ctx.emission.beams_level > 0.0
            && ctx.line_of_sight(at, src);
        Self {
            cos_inc,
            dist2,
            beta_deg,
            open,
        }
    }

    /// Irradiance from beam `b` on a receiver whose response towards the
    /// emitter is `response`, mW/m².
    fn irradiance(&self, ctx: &SenseContext<'_>, b: &BeamConfig, response: f32) -> f32 {
        if !self.open {
            return 0.0;
        }
        b.intensity_mw_sr * ctx.emission.beams_level * beam_gain(b, self.beta_deg) * response
            / self.dist2
    }
}

/// A receiver that decodes which beam it sees.
#[derive(Debug, Clone)]
pub(super) struct BeaconReceiver {
    p: BeaconParams,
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
        let path = BeamPath::new(ctx, mount);
        let in_fov = path.cos_inc > dm::cos(self.p.half_fov_deg.to_radians());
        let response = if in_fov { path.cos_inc } else { 0.0 };
        for b in &ctx.lures.beams {
            let e = path.irradiance(ctx, b, response);
            out.push((e * (1.0 + ctx.noise(s, self.p.relative_noise))).max(0.0));
        }
    }
}

/// A demodulating receiver with an analogue strength output.
#[derive(Debug, Clone)]
pub(super) struct IrReceiver {
    p: InfraredParams,
}

impl IrReceiver {
    pub(super) fn new(p: &InfraredParams) -> Self {
        Self { p: p.clone() }
    }

    pub(super) fn read(
        &mut self,
        ctx: &SenseContext<'_>,
        mount: &MountPose,
        s: &mut NoiseStream,
    ) -> f32 {
        let path = BeamPath::new(ctx, mount);
        let response = dm::powf(path.cos_inc.max(0.0), self.p.response_exponent);
        let e: f32 = ctx
            .lures
            .beams
            .iter()
            .map(|b| path.irradiance(ctx, b, response))
            .sum();
        let relative = ctx.noise(s, self.p.relative_noise);
        let floor = ctx.noise(s, self.p.noise_floor_mw_m2);
        (e * (1.0 + relative) + floor).max(0.0)
    }
}
