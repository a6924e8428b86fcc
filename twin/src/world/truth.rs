//! Ground truth for observers (reports, assertions, caretakers), never for the
//! firmware.
//!
//! What it does: a plain snapshot type, separate from sensor readings, so that a
//! reading can never be confused with the truth it was synthesised from.
//!
//! What it must not know: how it is displayed or recorded.
//!
//! Invariants: plain data; building one does not change the world.

use super::config::PlanarPose;
use super::pins::PinState;
use emergent_station::StationState;

/// The world's true state after the last substep.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Virtual time, seconds.
    pub time_s: f64,
    /// Robot pose on the floor.
    pub pose: PlanarPose,
    /// Chassis height of its body origin, metres (rises on the dock ramp).
    pub height_m: f32,
    /// Forward speed, m/s.
    pub forward_speed_m_s: f32,
    /// Yaw rate, rad/s.
    pub yaw_rate_rad_s: f32,
    /// Wheel speeds relative to the chassis (left, right), rad/s.
    pub wheel_speed_rad_s: [f32; 2],
    /// State of charge, 0..1.
    pub soc: f32,
    /// Cell terminal voltage, volts.
    pub battery_v: f32,
    /// Cell current, amperes (positive discharging).
    pub battery_current_a: f32,
    /// Current from the dock into the robot, amperes.
    pub charge_current_a: f32,
    /// Whether the robot's electronics are powered.
    pub rail_on: bool,
    /// Brownouts so far.
    pub brownouts: u32,
    /// Boots after a brownout so far.
    pub recoveries: u32,
    /// Dock pins: positive (dock's left), negative (dock's right).
    pub pins: [PinState; 2],
    /// Whether the charging circuit is closed (both pins on their pads).
    pub circuit_closed: bool,
    /// Loop contact resistance when closed, ohms.
    pub contact_resistance_ohm: Option<f32>,
    /// Soft stop compression, metres.
    pub soft_stop_compression_m: f32,
    /// Soft stop force, newtons.
    pub soft_stop_force_n: f32,
    /// Force on the bumper arc in the last substep, newtons.
    pub bumper_force_n: f32,
    /// The station controller's state; `None` while mains is cut.
    pub station: Option<StationState>,
    /// Robot centre in the dock frame (x along the axis out of the mouth), metres.
    pub dock_frame_position_m: [f32; 2],
    /// Robot heading relative to facing straight into the dock, degrees.
    pub dock_relative_yaw_deg: f32,
    /// MCU die temperature, °C.
    pub mcu_temp_c: f32,
}
