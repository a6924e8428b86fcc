//! `[dock]`: the dock's walls, pins, soft stop, magnet and lures.

use serde::Deserialize;

use super::checks::{check, non_negative, positive};
use super::pose::PlanarPose;
use super::robot::RobotConfig;
use crate::world::error::ConfigError;

/// The charging dock.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DockConfig {
    /// Where the docked robot's centre sits; yaw is the direction the mouth faces.
    pub pose: PlanarPose,
    /// Opening of the funnel at its outer end, metres.
    pub mouth_width_m: f32,
    /// Angle of each funnel wall to the dock axis, degrees.
    pub funnel_half_angle_deg: f32,
    /// Width of the pocket between its parallel side walls, metres.
    pub throat_width_m: f32,
    /// Length of the parallel pocket walls ahead of the docked centre, metres.
    pub pocket_length_m: f32,
    /// Angle from the nose at which the V-back touches a centred chassis, degrees.
    pub v_back_contact_deg: f32,
    /// Wall height, metres.
    pub wall_height_m: f32,
    /// Wall thickness, metres.
    pub wall_thickness_m: f32,
    /// Dock wall friction coefficient (smooth plastic so the chassis slides).
    pub wall_friction: f32,
    /// Length of the flared chamfer at each funnel tip, metres.
    pub chamfer_length_m: f32,
    /// Extra outward flare of the chamfer beyond the funnel angle, degrees.
    pub chamfer_flare_deg: f32,
    /// Rise of the pocket floor above the room floor, metres.
    pub ramp_height_m: f32,
    /// Length of the ramp up to the pocket, metres.
    pub ramp_length_m: f32,
    /// Sprung contacts.
    pub pins: PinConfig,
    /// Compliant stop at the back of the pocket.
    pub soft_stop: SoftStopConfig,
    /// Holding magnet behind the contacts.
    pub magnet: MagnetConfig,
    /// Attractors.
    pub lures: LureConfig,
}

impl Default for DockConfig {
    fn default() -> Self {
        Self {
            pose: PlanarPose::new(-1.2, 0.0, 0.0),
            mouth_width_m: 0.46,
            funnel_half_angle_deg: 30.0,
            throat_width_m: 0.19,
            pocket_length_m: 0.06,
            v_back_contact_deg: 55.0,
            wall_height_m: 0.06,
            wall_thickness_m: 0.012,
            wall_friction: 0.05,
            chamfer_length_m: 0.04,
            chamfer_flare_deg: 30.0,
            ramp_height_m: 0.005,
            ramp_length_m: 0.12,
            pins: PinConfig::default(),
            soft_stop: SoftStopConfig::default(),
            magnet: MagnetConfig::default(),
            lures: LureConfig::default(),
        }
    }
}

/// Spring-loaded pogo pins, pointing at the docked robot's centre.
///
/// The defaults are a common charging pogo pin: 3 mm of stroke, worked at
/// 2 mm, 0.3 N at first touch rising to 0.54 N at the working compression
/// and 0.66 N at full stroke.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PinConfig {
    /// Angle of each pin from the dock axis, seen from the docked centre, degrees.
    pub angle_from_axis_deg: f32,
    /// Spring rate, N/m.
    pub stiffness_n_per_m: f32,
    /// Spring force at zero compression, newtons.
    pub preload_n: f32,
    /// Stroke before the pin bottoms out, metres.
    pub travel_m: f32,
    /// Compression of each pin when a centred robot rests against the V-back, metres.
    pub nominal_compression_m: f32,
    /// Viscous damping of the plunger, N·s/m.
    pub damping_n_s_per_m: f32,
    /// Compression below which the contact is not electrical, metres.
    pub min_contact_compression_m: f32,
    /// Contact resistance at full travel (the floor of the law), ohms.
    pub resistance_min_ohm: f32,
    /// Contact resistance at the minimum contact compression, ohms.
    pub resistance_max_ohm: f32,
}

impl Default for PinConfig {
    fn default() -> Self {
        Self {
            angle_from_axis_deg: 35.0,
            stiffness_n_per_m: 120.0,
            preload_n: 0.3,
            travel_m: 0.003,
            nominal_compression_m: 0.002,
            damping_n_s_per_m: 2.0,
            min_contact_compression_m: 0.0004,
            resistance_min_ohm: 0.03,
            resistance_max_ohm: 0.4,
        }
    }
}

/// Foam stop at the apex of the V-back: softens arrival.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SoftStopConfig {
    /// Compression of the foam when a centred robot rests against the V-back, metres.
    pub rest_compression_m: f32,
    /// Stiffness, N/m.
    pub stiffness_n_per_m: f32,
    /// Damping, N·s/m.
    pub damping_n_s_per_m: f32,
    /// Half-width of the foam pad across the axis, metres.
    pub half_width_m: f32,
}

impl Default for SoftStopConfig {
    fn default() -> Self {
        Self {
            rest_compression_m: 0.0005,
            stiffness_n_per_m: 200.0,
            damping_n_s_per_m: 4.0,
            half_width_m: 0.03,
        }
    }
}

/// The holding magnet: a magnet behind the V-back apex, level with the
/// pads, and a steel striker band curved along the inside of the robot's
/// nose, in its bumper shell. The part of the band nearest the magnet is
/// the part it pulls: on a round nose that faces the magnet whatever the
/// robot's yaw, within the band's arc. This is how magnetic pogo-pin chargers hold a device on their
/// contacts: the springs alone push a resting robot off the pins; the
/// magnet's pull, stronger than the springs' push at the seat and falling
/// steeply with distance, holds it there until the motors pull it away.
///
/// The pull follows the inverse square of the magnet–striker distance `D`,
/// tapered to zero at `range_m` so it has no step:
/// `F = F_seat·((g/D)² − (g/R)²) / (1 − (g/R)²)` for `g <= D < R`, where
/// `g` is `seated_gap_m` and `R` is `range_m`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagnetConfig {
    /// Pull on the striker of a seated robot, newtons; zero means no magnet.
    pub seated_pull_n: f32,
    /// Magnet–striker distance of a seated robot (the dock's face plate and
    /// the robot's shell lie between them), metres.
    pub seated_gap_m: f32,
    /// Magnet–striker distance from which on there is no pull, metres.
    pub range_m: f32,
    /// Half the arc of the striker band, either side of the nose, degrees.
    pub striker_half_arc_deg: f32,
}

impl Default for MagnetConfig {
    fn default() -> Self {
        Self {
            // Above the default pins' and soft stop's 0.99 N push at the seat,
            // well below the wheels' traction: 40 % reverse duty breaks away at
            // once (twin/tests/docking.rs).
            seated_pull_n: 1.6,
            seated_gap_m: 0.004,
            range_m: 0.04,
            // The funnel leaves a docked robot within about ±20° of the axis.
            striker_half_arc_deg: 40.0,
        }
    }
}

/// One infrared beam of the dock (all beams share one modulated carrier).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeamConfig {
    /// Name; beacon receivers report one channel per beam, `<sensor>.<beam>`.
    pub name: String,
    /// Beam centre relative to the dock axis, degrees (positive = dock's left).
    pub centre_deg: f32,
    /// Half-width of the sector, degrees; the edge rolls off over `edge_deg`.
    pub half_width_deg: f32,
    /// Soft edge width, degrees.
    pub edge_deg: f32,
    /// On-axis radiant intensity, mW/sr.
    pub intensity_mw_sr: f32,
}

impl Default for BeamConfig {
    fn default() -> Self {
        Self {
            name: "centre".into(),
            centre_deg: 0.0,
            half_width_deg: 8.0,
            edge_deg: 4.0,
            intensity_mw_sr: 20.0,
        }
    }
}

/// The dock's attractors.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LureConfig {
    /// Omnidirectional LED beacon on a mast, candela at full brightness.
    pub led_intensity_cd: f32,
    /// Mast height, metres.
    pub led_height_m: f32,
    /// Infrared beams, emitted from the mast about the dock axis: a wide
    /// flood that reaches the whole room and narrow sectors that mark the
    /// approach.
    pub beams: Vec<BeamConfig>,
    /// RF beacon transmit power, dBm.
    pub rf_tx_power_dbm: f32,
    /// Path loss at 1 m, dB.
    pub rf_loss_at_1m_db: f32,
    /// Log-distance path loss exponent (2 = free space, ~3 indoors).
    pub rf_path_loss_exponent: f32,
    /// Shadowing standard deviation, dB.
    pub rf_shadowing_sigma_db: f32,
    /// Shadowing correlation length, metres.
    pub rf_shadowing_length_m: f32,
    /// Fast fading standard deviation per reading, dB.
    pub rf_fading_sigma_db: f32,
    /// Antenna gain along the dock axis, dBi.
    pub rf_front_gain_db: f32,
    /// Antenna gain behind the dock, dBi.
    pub rf_back_gain_db: f32,
    /// Transformer hum level at 1 m, dB SPL.
    pub hum_db_spl_at_1m: f32,
    /// Relay click level at 1 m, dB SPL (peak energy spread over one sensor period).
    pub click_db_spl_at_1m: f32,
    /// Air warming at the dock mouth, °C above ambient.
    pub warmth_c: f32,
    /// Distance over which the warmth falls to 1/e, metres.
    pub warmth_radius_m: f32,
}

impl LureConfig {
    /// The beams' names, in order: what the sensor suite calls them.
    pub fn beam_names(&self) -> Vec<String> {
        self.beams.iter().map(|b| b.name.clone()).collect()
    }
}

impl Default for LureConfig {
    fn default() -> Self {
        Self {
            led_intensity_cd: 3.0,
            led_height_m: 0.12,
            beams: vec![
                // Five 940 nm LEDs fanned over the front, driven with the
                // 38 kHz carrier: flat over ±60°, half power at ±90°.
                BeamConfig {
                    name: "flood".into(),
                    centre_deg: 0.0,
                    half_width_deg: 60.0,
                    edge_deg: 60.0,
                    intensity_mw_sr: 100.0,
                },
                BeamConfig {
                    name: "left".into(),
                    centre_deg: 20.0,
                    ..BeamConfig::default()
                },
                BeamConfig::default(),
                BeamConfig {
                    name: "right".into(),
                    centre_deg: -20.0,
                    ..BeamConfig::default()
                },
            ],
            rf_tx_power_dbm: 0.0,
            rf_loss_at_1m_db: 40.0,
            rf_path_loss_exponent: 2.5,
            rf_shadowing_sigma_db: 3.0,
            rf_shadowing_length_m: 0.5,
            rf_fading_sigma_db: 2.0,
            rf_front_gain_db: 3.0,
            rf_back_gain_db: -6.0,
            hum_db_spl_at_1m: 42.0,
            click_db_spl_at_1m: 60.0,
            warmth_c: 3.0,
            warmth_radius_m: 0.25,
        }
    }
}

impl DockConfig {
    /// Checks the dock built for `robot`'s chassis; never panics.
    pub fn validate(&self, robot: &RobotConfig) -> Result<(), ConfigError> {
        check(self.pose.is_finite(), "dock.pose", "must be finite")?;
        check(
            self.throat_width_m.is_finite() && self.throat_width_m > 2.0 * robot.chassis_radius_m,
            "dock.throat_width_m",
            "must be wider than the robot",
        )?;
        check(
            self.mouth_width_m.is_finite() && self.mouth_width_m > self.throat_width_m,
            "dock.mouth_width_m",
            "must be wider than dock.throat_width_m",
        )?;
        check(
            self.funnel_half_angle_deg.is_finite()
                && self.funnel_half_angle_deg > 1.0
                && self.funnel_half_angle_deg < 80.0,
            "dock.funnel_half_angle_deg",
            "must be between 1 and 80",
        )?;
        check(
            self.v_back_contact_deg.is_finite()
                && self.v_back_contact_deg > 10.0
                && self.v_back_contact_deg < 85.0,
            "dock.v_back_contact_deg",
            "must be between 10 and 85",
        )?;
        positive(self.wall_height_m, "dock.wall_height_m")?;
        positive(self.wall_thickness_m, "dock.wall_thickness_m")?;
        non_negative(self.pocket_length_m, "dock.pocket_length_m")?;
        non_negative(self.wall_friction, "dock.wall_friction")?;
        non_negative(self.chamfer_length_m, "dock.chamfer_length_m")?;
        check(
            self.chamfer_flare_deg.is_finite() && (0.0..=60.0).contains(&self.chamfer_flare_deg),
            "dock.chamfer_flare_deg",
            "must be between 0 and 60",
        )?;
        non_negative(self.ramp_height_m, "dock.ramp_height_m")?;
        positive(self.ramp_length_m, "dock.ramp_length_m")?;
        check(
            self.ramp_height_m < robot.ground_clearance_m
                && self.ramp_height_m < 0.3 * self.ramp_length_m,
            "dock.ramp_height_m",
            "must be below the robot's ground clearance and a gentle slope",
        )?;
        let pin = &self.pins;
        check(
            pin.angle_from_axis_deg.is_finite()
                && pin.angle_from_axis_deg > 0.0
                && pin.angle_from_axis_deg < self.v_back_contact_deg + 20.0,
            "dock.pins.angle_from_axis_deg",
            "must be above zero and near the V-back",
        )?;
        non_negative(pin.stiffness_n_per_m, "dock.pins.stiffness_n_per_m")?;
        non_negative(pin.preload_n, "dock.pins.preload_n")?;
        positive(pin.travel_m, "dock.pins.travel_m")?;
        non_negative(pin.damping_n_s_per_m, "dock.pins.damping_n_s_per_m")?;
        check(
            pin.nominal_compression_m.is_finite()
                && pin.nominal_compression_m > 0.0
                && pin.nominal_compression_m < pin.travel_m,
            "dock.pins.nominal_compression_m",
            "must lie inside the pin travel",
        )?;
        check(
            pin.min_contact_compression_m.is_finite()
                && pin.min_contact_compression_m > 0.0
                && pin.min_contact_compression_m < pin.nominal_compression_m,
            "dock.pins.min_contact_compression_m",
            "must be above zero and below the nominal compression",
        )?;
        check(
            pin.resistance_min_ohm.is_finite()
                && pin.resistance_min_ohm > 0.0
                && pin.resistance_max_ohm >= pin.resistance_min_ohm,
            "dock.pins.resistance_min_ohm",
            "need 0 < resistance_min_ohm <= resistance_max_ohm",
        )?;
        let s = &self.soft_stop;
        non_negative(s.rest_compression_m, "dock.soft_stop.rest_compression_m")?;
        non_negative(s.stiffness_n_per_m, "dock.soft_stop.stiffness_n_per_m")?;
        non_negative(s.damping_n_s_per_m, "dock.soft_stop.damping_n_s_per_m")?;
        non_negative(s.half_width_m, "dock.soft_stop.half_width_m")?;
        let m = &self.magnet;
        non_negative(m.seated_pull_n, "dock.magnet.seated_pull_n")?;
        check(
            m.seated_pull_n <= 20.0,
            "dock.magnet.seated_pull_n",
            "must be at most 20 N: past that no motor of this robot pulls away",
        )?;
        positive(m.seated_gap_m, "dock.magnet.seated_gap_m")?;
        check(
            m.seated_gap_m <= 0.05,
            "dock.magnet.seated_gap_m",
            "must be at most 0.05 m: a holding magnet acts across millimetres",
        )?;
        check(
            m.range_m.is_finite() && m.range_m > m.seated_gap_m && m.range_m <= 0.5,
            "dock.magnet.range_m",
            "must be above dock.magnet.seated_gap_m and at most 0.5 m",
        )?;
        check(
            m.striker_half_arc_deg.is_finite() && (0.0..=90.0).contains(&m.striker_half_arc_deg),
            "dock.magnet.striker_half_arc_deg",
            "must be between 0 and 90 (the band lines the nose)",
        )?;
        let l = &self.lures;
        for (v, k) in [
            (l.led_intensity_cd, "dock.lures.led_intensity_cd"),
            (l.led_height_m, "dock.lures.led_height_m"),
            (l.rf_shadowing_sigma_db, "dock.lures.rf_shadowing_sigma_db"),
            (l.rf_fading_sigma_db, "dock.lures.rf_fading_sigma_db"),
            (l.warmth_c, "dock.lures.warmth_c"),
        ] {
            non_negative(v, k)?;
        }
        positive(l.rf_path_loss_exponent, "dock.lures.rf_path_loss_exponent")?;
        positive(l.rf_shadowing_length_m, "dock.lures.rf_shadowing_length_m")?;
        positive(l.warmth_radius_m, "dock.lures.warmth_radius_m")?;
        for (v, k) in [
            (l.rf_tx_power_dbm, "dock.lures.rf_tx_power_dbm"),
            (l.rf_loss_at_1m_db, "dock.lures.rf_loss_at_1m_db"),
            (l.rf_front_gain_db, "dock.lures.rf_front_gain_db"),
            (l.rf_back_gain_db, "dock.lures.rf_back_gain_db"),
            (l.hum_db_spl_at_1m, "dock.lures.hum_db_spl_at_1m"),
            (l.click_db_spl_at_1m, "dock.lures.click_db_spl_at_1m"),
        ] {
            check(v.is_finite(), k, "must be finite")?;
        }
        for b in &l.beams {
            check(
                b.centre_deg.is_finite()
                    && b.half_width_deg.is_finite()
                    && b.half_width_deg >= 0.0
                    && b.edge_deg.is_finite()
                    && b.edge_deg >= 0.0,
                "dock.lures.beams",
                "angles must be finite and widths zero or more",
            )?;
            non_negative(b.intensity_mw_sr, "dock.lures.beams.intensity_mw_sr")?;
            check(
                !b.name.is_empty(),
                "dock.lures.beams.name",
                "must not be empty",
            )?;
        }
        Ok(())
    }
}
