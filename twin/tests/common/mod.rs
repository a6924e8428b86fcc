//! A scripted test driver for the twin's physics tests: it steers by ground
//! truth (it is a test harness, not the organism) and holds wheel speed with a
//! proportional controller.

#![allow(dead_code)]

use emergent_twin::world::{ActuatorCommand, GroundTruth, PlanarPose, World, WorldConfig};

/// Substeps per 1/30 s control period at 240 Hz.
pub const SUBSTEPS_PER_TICK: u32 = 8;

/// Builds a world or fails the test with the error.
pub fn world(cfg: WorldConfig, seed: u64) -> World {
    match World::new(cfg, seed) {
        Ok(w) => w,
        Err(e) => panic!("world: {e}"),
    }
}

/// Sets duties or fails the test.
pub fn drive(w: &mut World, left: f32, right: f32) {
    if let Err(e) = w.set_actuators(ActuatorCommand {
        left_duty: left,
        right_duty: right,
        led_level: 0.0,
    }) {
        panic!("actuators: {e}");
    }
}

/// Drives straight at `speed_m_s` for `seconds` with a per-wheel P controller on
/// wheel speed, duty capped at `max_duty`, one update per control tick.
pub fn drive_straight(w: &mut World, speed_m_s: f32, seconds: f32, max_duty: f32) -> GroundTruth {
    let wheel_r = w.config().robot.wheel_radius_m;
    let target = speed_m_s / wheel_r;
    let ticks = (seconds * 30.0) as u32;
    for _ in 0..ticks {
        let t = w.ground_truth();
        let duty = |omega: f32| (0.35 + 0.08 * (target - omega)).clamp(-max_duty, max_duty);
        drive(
            w,
            duty(t.wheel_speed_rad_s[0]),
            duty(t.wheel_speed_rad_s[1]),
        );
        w.step(SUBSTEPS_PER_TICK);
    }
    w.ground_truth()
}

/// A pose `back_m` behind the point where a straight path with heading offset
/// `angle_deg` from the dock axis crosses the mouth at lateral offset `offset_m`.
pub fn approach_pose(cfg: &WorldConfig, offset_m: f32, angle_deg: f32, back_m: f32) -> PlanarPose {
    let d = &cfg.dock;
    let alpha = d.funnel_half_angle_deg.to_radians();
    let mouth_x =
        d.pocket_length_m + (0.5 * d.mouth_width_m - 0.5 * d.throat_width_m) / alpha.tan();
    let heading_local = core::f32::consts::PI + angle_deg.to_radians();
    let (hx, hy) = (heading_local.cos(), heading_local.sin());
    let (sx, sy) = (mouth_x - hx * back_m, offset_m - hy * back_m);
    let yaw = d.pose.yaw_deg.to_radians();
    PlanarPose::new(
        d.pose.x_m + sx * yaw.cos() - sy * yaw.sin(),
        d.pose.y_m + sx * yaw.sin() + sy * yaw.cos(),
        d.pose.yaw_deg + 180.0 + angle_deg,
    )
}
