//! `[robot]`: the body, its bumper and its contact pads.

use serde::Deserialize;

use super::checks::{check, non_negative, positive};
use super::pose::PlanarPose;
use crate::world::error::ConfigError;

/// The robot body.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Chassis radius, metres (round body).
    pub chassis_radius_m: f32,
    /// Chassis shell height, metres.
    pub chassis_height_m: f32,
    /// Gap between floor and chassis bottom, metres.
    pub ground_clearance_m: f32,
    /// Total mass including wheels, kilograms.
    pub mass_kg: f32,
    /// Centre of mass forward of the chassis centre, metres.
    pub com_offset_x_m: f32,
    /// Wheel radius, metres.
    pub wheel_radius_m: f32,
    /// Distance between wheel contact points, metres.
    pub wheel_track_m: f32,
    /// Wheel axle position forward of the chassis centre, metres. Negative (axle
    /// behind the centre) makes a wall's normal force yaw the robot to follow the
    /// wall, which is what lets a funnel steer a round differential-drive robot.
    pub axle_offset_x_m: f32,
    /// Mass of one wheel, kilograms.
    pub wheel_mass_kg: f32,
    /// Tyre friction coefficient.
    pub wheel_friction: f32,
    /// Gearbox static friction at the wheel, N·m; it also holds a parked robot
    /// against the dock's pin springs.
    pub gearbox_friction_nm: f32,
    /// Caster ball radius, metres.
    pub caster_radius_m: f32,
    /// Caster position forward of the chassis centre, metres.
    pub caster_offset_x_m: f32,
    /// Caster friction coefficient (a low-friction ball).
    pub caster_friction: f32,
    /// Chassis shell friction coefficient. The default is a smooth shell
    /// (0.05, PTFE-like, as a robot vacuum's bumper): a robot that meets a
    /// wall at an angle slides along it instead of standing pressed on it.
    pub shell_friction: f32,
    /// Front bumper switch.
    pub bumper: BumperConfig,
    /// Charging pads on the nose.
    pub pads: PadConfig,
    /// Start pose (of the only robot, when `[[world.robots]]` places none).
    pub start: PlanarPose,
    /// Luminous intensity of the status LED at full level, candela: what
    /// another robot's light sensor sees of it.
    pub led_intensity_cd: f32,
    /// Height of the status LED above the floor, metres (it sits on the
    /// shell's top, on the robot's axis).
    pub led_height_m: f32,
}

/// One robot of a population: its name and where it starts. Every robot
/// has the `[robot]` body.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotPlacement {
    /// The robot's name: letters, digits, `-` and `_`; unique in the world.
    pub id: String,
    /// Start pose.
    pub start: PlanarPose,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            chassis_radius_m: 0.08,
            chassis_height_m: 0.05,
            ground_clearance_m: 0.012,
            mass_kg: 0.6,
            com_offset_x_m: 0.0,
            wheel_radius_m: 0.02,
            wheel_track_m: 0.13,
            axle_offset_x_m: -0.035,
            wheel_mass_kg: 0.025,
            wheel_friction: 1.0,
            gearbox_friction_nm: 0.006,
            caster_radius_m: 0.008,
            caster_offset_x_m: 0.05,
            caster_friction: 0.02,
            shell_friction: 0.05,
            bumper: BumperConfig::default(),
            pads: PadConfig::default(),
            start: PlanarPose::new(0.6, 0.0, 180.0),
            led_intensity_cd: 0.5,
            led_height_m: 0.075,
        }
    }
}

/// The front bumper: a switch that closes above a contact force.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BumperConfig {
    /// Force on the front shell above which the switch closes, newtons.
    pub threshold_n: f32,
    /// Half-angle of the front arc covered by the bumper shell, degrees.
    pub half_arc_deg: f32,
}

impl Default for BumperConfig {
    fn default() -> Self {
        Self {
            threshold_n: 2.0,
            half_arc_deg: 80.0,
        }
    }
}

/// Two conductive pads on the nose, symmetric about the robot's axis.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PadConfig {
    /// Inner edge of each pad, degrees from the nose (the gap between pads).
    pub arc_min_deg: f32,
    /// Outer edge of each pad, degrees from the nose.
    pub arc_max_deg: f32,
    /// Pad band centre height above the floor, metres.
    pub centre_height_m: f32,
    /// Pad band height, metres.
    pub band_height_m: f32,
}

impl Default for PadConfig {
    fn default() -> Self {
        Self {
            arc_min_deg: 4.0,
            arc_max_deg: 75.0,
            centre_height_m: 0.037,
            band_height_m: 0.02,
        }
    }
}

impl RobotConfig {
    /// Checks the body's dimensions, masses and frictions; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(self.chassis_radius_m, "robot.chassis_radius_m")?;
        positive(self.chassis_height_m, "robot.chassis_height_m")?;
        positive(self.ground_clearance_m, "robot.ground_clearance_m")?;
        positive(self.wheel_radius_m, "robot.wheel_radius_m")?;
        positive(self.wheel_mass_kg, "robot.wheel_mass_kg")?;
        positive(self.caster_radius_m, "robot.caster_radius_m")?;
        check(
            self.mass_kg.is_finite() && self.mass_kg > 2.0 * self.wheel_mass_kg,
            "robot.mass_kg",
            "must exceed the mass of both wheels",
        )?;
        check(
            self.wheel_track_m.is_finite()
                && self.wheel_track_m > 0.0
                && self.wheel_track_m < 2.0 * self.chassis_radius_m,
            "robot.wheel_track_m",
            "must be above zero and narrower than the chassis",
        )?;
        check(
            self.wheel_radius_m > self.ground_clearance_m,
            "robot.wheel_radius_m",
            "must exceed the ground clearance so the wheels reach the floor",
        )?;
        check(
            self.caster_radius_m * 2.0 > self.ground_clearance_m,
            "robot.caster_radius_m",
            "the caster ball must reach from the chassis to the floor",
        )?;
        check(
            self.axle_offset_x_m.abs() < self.chassis_radius_m * 0.6
                && self.caster_offset_x_m.abs() < self.chassis_radius_m
                && self.com_offset_x_m.abs() < self.chassis_radius_m * 0.6,
            "robot.axle_offset_x_m",
            "axle, caster and centre of mass must lie well inside the chassis",
        )?;
        check(
            (self.caster_offset_x_m - self.axle_offset_x_m).abs() > 0.01,
            "robot.caster_offset_x_m",
            "the caster must be away from the wheel axle or the robot tips",
        )?;
        for (v, k) in [
            (self.wheel_friction, "robot.wheel_friction"),
            (self.caster_friction, "robot.caster_friction"),
            (self.shell_friction, "robot.shell_friction"),
            (self.gearbox_friction_nm, "robot.gearbox_friction_nm"),
            (self.bumper.threshold_n, "robot.bumper.threshold_n"),
        ] {
            non_negative(v, k)?;
        }
        check(
            self.bumper.half_arc_deg.is_finite()
                && (0.0..=180.0).contains(&self.bumper.half_arc_deg),
            "robot.bumper.half_arc_deg",
            "must be between 0 and 180",
        )?;
        check(
            self.pads.arc_min_deg.is_finite()
                && self.pads.arc_max_deg.is_finite()
                && 0.0 <= self.pads.arc_min_deg
                && self.pads.arc_min_deg < self.pads.arc_max_deg
                && self.pads.arc_max_deg < 180.0,
            "robot.pads",
            "need 0 <= arc_min_deg < arc_max_deg < 180",
        )?;
        positive(self.pads.band_height_m, "robot.pads.band_height_m")?;
        non_negative(self.pads.centre_height_m, "robot.pads.centre_height_m")?;
        check(self.start.is_finite(), "robot.start", "must be finite")?;
        non_negative(self.led_intensity_cd, "robot.led_intensity_cd")?;
        positive(self.led_height_m, "robot.led_height_m")?;
        Ok(())
    }
}
