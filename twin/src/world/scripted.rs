//! A scripted straight-line driver: an observer's harness for tests and dock
//! studies, not the organism.
//!
//! What it does: places the robot on a straight approach into the dock
//! ([`approach_pose`]) and drives it straight ahead at a set speed
//! ([`StraightDriver`]), holding each wheel's speed with a proportional
//! controller that reads the wheel speeds from ground truth. It never steers:
//! whatever turns the robot on the way in is the dock's walls.
//!
//! What it must not be: a model of the firmware. It reads ground truth, which
//! the organism never gets; its only purpose is to push the body through the
//! twin's physics the same way every time.
//!
//! Invariants: deterministic (no randomness, no clock); one controller
//! update per 1/30 s control tick at any physics rate, so a slower physics
//! rate does not also slow the driver.

use core::ops::ControlFlow;

use super::dock_outline::docked_pose;
use super::{ActuatorCommand, GroundTruth, PlanarPose, World, WorldConfig, WorldError};

/// Substeps per control tick: one 1/30 s control period at the default 240 Hz.
pub const SUBSTEPS_PER_TICK: u32 = 8;
/// The driver's control rate, Hz.
const CONTROL_HZ: f32 = 30.0;

/// Duty held at zero speed error: roughly what rolls the robot at
/// walking-pace speeds, so the P term only trims.
const FEEDFORWARD_DUTY: f32 = 0.35;
/// Duty per rad/s of wheel-speed error.
const GAIN_DUTY_PER_RAD_S: f32 = 0.08;

/// Drives straight ahead at a set forward speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightDriver {
    /// Target forward speed of each wheel's rim, m/s.
    pub speed_m_s: f32,
    /// Largest duty the controller commands, 0..1.
    pub max_duty: f32,
}

impl StraightDriver {
    /// The command for the next control tick, from the wheels' true speeds.
    pub fn command(&self, wheel_radius_m: f32, truth: &GroundTruth) -> ActuatorCommand {
        let target_rad_s = self.speed_m_s / wheel_radius_m;
        let duty = |omega: f32| {
            (FEEDFORWARD_DUTY + GAIN_DUTY_PER_RAD_S * (target_rad_s - omega))
                .clamp(-self.max_duty, self.max_duty)
        };
        ActuatorCommand {
            left_duty: duty(truth.wheel_speed_rad_s[0]),
            right_duty: duty(truth.wheel_speed_rad_s[1]),
            led_level: 0.0,
        }
    }

    /// Drives for `seconds` (whole control ticks), calling `observe` with
    /// the truth after every substep; `observe` breaking ends the drive
    /// early. Returns the truth at the end.
    ///
    /// # Errors
    /// [`WorldError::NonFiniteCommand`] if the speed or duty cap is not finite.
    pub fn drive(
        &self,
        world: &mut World,
        seconds: f32,
        mut observe: impl FnMut(&GroundTruth) -> ControlFlow<()>,
    ) -> Result<GroundTruth, WorldError> {
        let wheel_radius_m = world.config().robot.wheel_radius_m;
        let physics_hz = world.config().physics.physics_hz;
        let per_tick = ((physics_hz / CONTROL_HZ).round() as u32).max(1);
        let ticks = (seconds * physics_hz / per_tick as f32) as u32;
        let mut truth = world.ground_truth();
        for _ in 0..ticks {
            world.set_actuators(self.command(wheel_radius_m, &truth))?;
            for _ in 0..per_tick {
                let _ = world.step(1);
                truth = world.ground_truth();
                if observe(&truth).is_break() {
                    return Ok(truth);
                }
            }
        }
        Ok(truth)
    }
}

/// A pose `back_m` behind the point where a straight path with heading offset
/// `angle_deg` from the dock axis crosses the mouth at lateral offset
/// `offset_m` (both in the dock's frame, y to the dock's left).
pub fn approach_pose(cfg: &WorldConfig, offset_m: f32, angle_deg: f32, back_m: f32) -> PlanarPose {
    let d = &cfg.dock;
    let mouth_x = cfg.dock_outline().mouth_x_m;
    let heading_local = core::f32::consts::PI + angle_deg.to_radians();
    let (hx, hy) = (heading_local.cos(), heading_local.sin());
    let (sx, sy) = (mouth_x - hx * back_m, offset_m - hy * back_m);
    let yaw = d.pose.yaw_deg.to_radians();
    PlanarPose::new(
        d.pose.x_m + sx * yaw.cos() - sy * yaw.sin(),
        d.pose.y_m + sx * yaw.sin() + sy * yaw.cos(),
        docked_pose(&d.pose).yaw_deg + angle_deg,
    )
}
