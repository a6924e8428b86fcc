//! Poses the configuration places things with.

use serde::Deserialize;

/// A pose on the floor plane (z up, yaw counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanarPose {
    /// x position, metres.
    pub x_m: f32,
    /// y position, metres.
    pub y_m: f32,
    /// Heading, degrees counter-clockwise from +x.
    pub yaw_deg: f32,
}

impl Default for PlanarPose {
    fn default() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }
}

impl PlanarPose {
    /// A pose from its parts.
    pub const fn new(x_m: f32, y_m: f32, yaw_deg: f32) -> Self {
        Self { x_m, y_m, yaw_deg }
    }
    pub(super) fn is_finite(&self) -> bool {
        self.x_m.is_finite() && self.y_m.is_finite() && self.yaw_deg.is_finite()
    }
}

/// Where a sensor sits on the chassis, in the robot frame (x forward, y left,
/// z up from the floor under the chassis centre).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MountPose {
    /// Forward offset, metres.
    pub x_m: f32,
    /// Leftward offset, metres.
    pub y_m: f32,
    /// Height above the floor, metres.
    pub z_m: f32,
    /// Yaw of the sensor axis, degrees (0 = forward).
    pub yaw_deg: f32,
    /// Pitch of the sensor axis, degrees (positive tilts the axis up).
    pub pitch_deg: f32,
}

impl Default for MountPose {
    fn default() -> Self {
        Self {
            x_m: 0.0,
            y_m: 0.0,
            z_m: 0.05,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
        }
    }
}

impl MountPose {
    pub(super) fn is_finite(&self) -> bool {
        [self.x_m, self.y_m, self.z_m, self.yaw_deg, self.pitch_deg]
            .iter()
            .all(|v| v.is_finite())
    }
}
