//! The world's configuration: arena, robot, dock, power and sensor mounts.
//!
//! What it does: plain serde-deserialisable data with a sensible default for every
//! field (a scenario file only states what it changes), plus `validate`, which
//! turns physically impossible values into a typed [`ConfigError`] before any
//! body is built.
//!
//! What it must not know: rapier, the firmware's channels or couplings. Sensor ids
//! here are the twin's own names; mapping them to firmware channels is the rig's job.
//!
//! Invariants: `WorldConfig::default()` validates; every length is metres, every
//! angle in a `_deg` field is degrees, every mass kilograms; `validate` never
//! panics, whatever the numbers.

use serde::Deserialize;

use super::detmath as dm;
use super::dock_outline::DockOutline;
use super::error::ConfigError;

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
    fn is_finite(&self) -> bool {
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
    fn is_finite(&self) -> bool {
        [self.x_m, self.y_m, self.z_m, self.yaw_deg, self.pitch_deg]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// Everything the world is built from.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Integration settings.
    pub physics: PhysicsConfig,
    /// Room, obstacles and ambient light.
    pub arena: ArenaConfig,
    /// The robot body.
    pub robot: RobotConfig,
    /// The charging dock.
    pub dock: DockConfig,
    /// Battery, loads and brownout thresholds.
    pub power: PowerConfig,
    /// Sensor mounts; the channel order of a sensor frame follows this list.
    pub sensors: SensorsConfig,
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics substep rate. 240 Hz resolves wheel contact and pin springs well.
    pub physics_hz: f32,
    /// Solver iterations per substep.
    pub solver_iterations: u32,
    /// Gravity magnitude, m/s².
    pub gravity_m_s2: f32,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            physics_hz: 240.0,
            solver_iterations: 4,
            gravity_m_s2: 9.81,
        }
    }
}

/// The room.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaConfig {
    /// Inner size along x, metres (the room is centred on the origin).
    pub size_x_m: f32,
    /// Inner size along y, metres.
    pub size_y_m: f32,
    /// Wall height, metres.
    pub wall_height_m: f32,
    /// Floor friction coefficient.
    pub floor_friction: f32,
    /// Wall friction coefficient.
    pub wall_friction: f32,
    /// Obstacles present at start.
    pub obstacles: Vec<ObstacleConfig>,
    /// Ambient light sources.
    pub lights: Vec<LightConfig>,
    /// Day/night cycle driving windows.
    pub day: DayCycleConfig,
    /// Air temperature far from any heat source, °C.
    pub ambient_temp_c: f32,
    /// Background sound level, dB SPL.
    pub background_noise_db_spl: f32,
    /// Diffuse light reaching every surface regardless of direction, lux.
    pub diffuse_light_lux: f32,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        Self {
            size_x_m: 3.0,
            size_y_m: 2.0,
            wall_height_m: 0.3,
            floor_friction: 0.8,
            wall_friction: 0.3,
            obstacles: vec![
                ObstacleConfig {
                    id: "crate".into(),
                    shape: ObstacleShape::Box {
                        size_x_m: 0.25,
                        size_y_m: 0.20,
                        height_m: 0.2,
                    },
                    pose: PlanarPose::new(-0.6, 0.5, 20.0),
                    friction: 0.5,
                },
                ObstacleConfig {
                    id: "bin".into(),
                    shape: ObstacleShape::Cylinder {
                        radius_m: 0.12,
                        height_m: 0.3,
                    },
                    pose: PlanarPose::new(0.2, -0.55, 0.0),
                    friction: 0.5,
                },
            ],
            lights: vec![
                LightConfig {
                    id: "lamp".into(),
                    kind: LightKind::Lamp,
                    x_m: -1.0,
                    y_m: -0.7,
                    z_m: 1.2,
                    facing_yaw_deg: 0.0,
                    intensity_cd: 80.0,
                    on: true,
                },
                LightConfig {
                    id: "window".into(),
                    kind: LightKind::Window,
                    x_m: 0.0,
                    y_m: 1.0,
                    z_m: 0.9,
                    facing_yaw_deg: -90.0,
                    intensity_cd: 2000.0,
                    on: true,
                },
            ],
            day: DayCycleConfig::default(),
            ambient_temp_c: 21.0,
            background_noise_db_spl: 35.0,
            diffuse_light_lux: 5.0,
        }
    }
}

/// An obstacle resting on the floor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstacleConfig {
    /// Name used by perturbations (`move_obstacle`, `remove_obstacle`).
    pub id: String,
    /// Geometry.
    pub shape: ObstacleShape,
    /// Where it stands.
    pub pose: PlanarPose,
    /// Friction coefficient.
    pub friction: f32,
}

impl Default for ObstacleConfig {
    fn default() -> Self {
        Self {
            id: "obstacle".into(),
            shape: ObstacleShape::Box {
                size_x_m: 0.2,
                size_y_m: 0.2,
                height_m: 0.2,
            },
            pose: PlanarPose::default(),
            friction: 0.5,
        }
    }
}

/// Obstacle geometry. Both are convex primitives: cheap contacts, exact ray casts.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleShape {
    /// An upright box.
    Box {
        /// Extent along its own x, metres.
        size_x_m: f32,
        /// Extent along its own y, metres.
        size_y_m: f32,
        /// Height, metres.
        height_m: f32,
    },
    /// An upright cylinder.
    Cylinder {
        /// Radius, metres.
        radius_m: f32,
        /// Height, metres.
        height_m: f32,
    },
}

/// Which kind of ambient source a light is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    /// Isotropic point source of constant intensity.
    #[default]
    Lamp,
    /// Lambertian source facing into the room, scaled by daylight.
    Window,
}

/// An ambient light source.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightConfig {
    /// Name used by `set_light`.
    pub id: String,
    /// Lamp or window.
    pub kind: LightKind,
    /// Position x, metres.
    pub x_m: f32,
    /// Position y, metres.
    pub y_m: f32,
    /// Height, metres.
    pub z_m: f32,
    /// For a window: direction its normal points into the room, degrees.
    pub facing_yaw_deg: f32,
    /// Luminous intensity (peak, for a window at noon), candela.
    pub intensity_cd: f32,
    /// Switched on at start.
    pub on: bool,
}

impl Default for LightConfig {
    fn default() -> Self {
        Self {
            id: "light".into(),
            kind: LightKind::Lamp,
            x_m: 0.0,
            y_m: 0.0,
            z_m: 1.0,
            facing_yaw_deg: 0.0,
            intensity_cd: 50.0,
            on: true,
        }
    }
}

/// Day/night cycle for windows.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DayCycleConfig {
    /// Length of one day in virtual seconds (shorten it to test night behaviour).
    pub day_length_s: f32,
    /// Time of day at t = 0, hours.
    pub start_hour: f32,
    /// Sunrise, hours.
    pub sunrise_hour: f32,
    /// Sunset, hours.
    pub sunset_hour: f32,
}

impl Default for DayCycleConfig {
    fn default() -> Self {
        Self {
            day_length_s: 86_400.0,
            start_hour: 10.0,
            sunrise_hour: 6.0,
            sunset_hour: 20.0,
        }
    }
}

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
    /// Chassis shell friction coefficient.
    pub shell_friction: f32,
    /// Front bumper switch.
    pub bumper: BumperConfig,
    /// Charging pads on the nose.
    pub pads: PadConfig,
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
            shell_friction: 0.2,
            bumper: BumperConfig::default(),
            pads: PadConfig::default(),
            start: PlanarPose::new(0.6, 0.0, 180.0),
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

/// Battery and electrical loads.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerConfig {
    /// Cell capacity, ampere-hours.
    pub capacity_ah: f32,
    /// Cell internal resistance including protection FETs, ohms.
    pub internal_resistance_ohm: f32,
    /// State of charge at start, 0..1.
    pub initial_soc: f32,
    /// Terminal voltage below which the MCU browns out, volts.
    pub brownout_v: f32,
    /// Terminal voltage at which a browned-out MCU boots again, volts.
    pub restart_v: f32,
    /// MCU and sensors when running, amperes.
    pub logic_current_a: f32,
    /// Robot LED at full brightness, amperes.
    pub led_current_a: f32,
    /// Thermal resistance MCU to air, K/W.
    pub mcu_thermal_resistance_k_per_w: f32,
    /// MCU thermal time constant, seconds.
    pub mcu_thermal_tau_s: f32,
    /// Body (shell air) heating per watt dissipated inside, K/W.
    pub body_thermal_resistance_k_per_w: f32,
    /// Body thermal time constant, seconds.
    pub body_thermal_tau_s: f32,
}

impl Default for PowerConfig {
    fn default() -> Self {
        Self {
            capacity_ah: 2.0,
            internal_resistance_ohm: 0.07,
            initial_soc: 0.8,
            brownout_v: 3.0,
            restart_v: 3.3,
            logic_current_a: 0.06,
            led_current_a: 0.02,
            mcu_thermal_resistance_k_per_w: 60.0,
            mcu_thermal_tau_s: 30.0,
            body_thermal_resistance_k_per_w: 8.0,
            body_thermal_tau_s: 300.0,
        }
    }
}

/// The sensor suite.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorsConfig {
    /// Master switch for all phenomenon noise (an ablation and a test aid).
    pub noise_enabled: bool,
    /// Mounted sensors, in channel order.
    pub mounts: Vec<SensorMount>,
}

impl Default for SensorsConfig {
    fn default() -> Self {
        let m = |id: &str, kind: SensorKind, pose: MountPose| SensorMount {
            id: id.into(),
            kind,
            pose,
        };
        let at = |x_m: f32, y_m: f32, z_m: f32, yaw_deg: f32, pitch_deg: f32| MountPose {
            x_m,
            y_m,
            z_m,
            yaw_deg,
            pitch_deg,
        };
        Self {
            noise_enabled: true,
            mounts: vec![
                m(
                    "tof_front",
                    SensorKind::Tof(TofParams::default()),
                    at(0.082, 0.0, 0.045, 0.0, 0.0),
                ),
                m(
                    "tof_left",
                    SensorKind::Tof(TofParams::default()),
                    at(0.058, 0.058, 0.045, 45.0, 0.0),
                ),
                m(
                    "tof_right",
                    SensorKind::Tof(TofParams::default()),
                    at(0.058, -0.058, 0.045, -45.0, 0.0),
                ),
                m("bumper", SensorKind::Bumper, MountPose::default()),
                m(
                    "imu",
                    SensorKind::Imu(ImuParams::default()),
                    at(0.0, 0.0, 0.03, 0.0, 0.0),
                ),
                m(
                    "light_left",
                    SensorKind::Light(LightParams::default()),
                    at(0.03, 0.05, 0.064, 60.0, 45.0),
                ),
                m(
                    "light_right",
                    SensorKind::Light(LightParams::default()),
                    at(0.03, -0.05, 0.064, -60.0, 45.0),
                ),
                m(
                    "beacon",
                    SensorKind::Beacon(BeaconParams::default()),
                    at(0.07, 0.0, 0.06, 0.0, 10.0),
                ),
                m(
                    "ir_left",
                    SensorKind::Infrared(InfraredParams::default()),
                    at(0.061, 0.051, 0.06, 40.0, 0.0),
                ),
                m(
                    "ir_right",
                    SensorKind::Infrared(InfraredParams::default()),
                    at(0.061, -0.051, 0.06, -40.0, 0.0),
                ),
                m("rssi", SensorKind::Rssi, at(0.0, 0.0, 0.06, 0.0, 0.0)),
                m(
                    "mic",
                    SensorKind::Microphone(MicParams::default()),
                    at(0.0, 0.03, 0.064, 0.0, 90.0),
                ),
                m(
                    "temp",
                    SensorKind::Temperature(TemperatureParams::default()),
                    at(-0.05, 0.0, 0.064, 0.0, 0.0),
                ),
                m(
                    "battery",
                    SensorKind::PowerMonitor(PowerMonitorParams::default()),
                    at(-0.03, 0.0, 0.03, 0.0, 0.0),
                ),
                m(
                    "mcu_temp",
                    SensorKind::McuTemperature(McuTemperatureParams::default()),
                    at(0.0, 0.0, 0.03, 0.0, 0.0),
                ),
            ],
        }
    }
}

/// One mounted sensor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorMount {
    /// Twin sensor id; also the channel name prefix.
    pub id: String,
    /// What it measures, with its phenomenon parameters.
    pub kind: SensorKind,
    /// Mount pose on the chassis.
    pub pose: MountPose,
}

impl Default for SensorMount {
    fn default() -> Self {
        Self {
            id: "sensor".into(),
            kind: SensorKind::Bumper,
            pose: MountPose::default(),
        }
    }
}

/// The sensor families.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SensorKind {
    /// Time-of-flight range finder: metres.
    Tof(TofParams),
    /// Front bumper switch: 0 open, 1 closed.
    Bumper,
    /// Accelerometer (m/s²) and gyroscope (rad/s), body axes.
    Imu(ImuParams),
    /// Ambient light sensor: lux.
    Light(LightParams),
    /// Directional beacon receiver: mW/m² per beam.
    Beacon(BeaconParams),
    /// Demodulating infrared receiver: the dock's beams' carrier, summed, mW/m².
    Infrared(InfraredParams),
    /// RF received signal strength of the dock's beacon: dBm.
    Rssi,
    /// Microphone sound energy: dB SPL.
    Microphone(MicParams),
    /// Air temperature at the shell: °C.
    Temperature(TemperatureParams),
    /// Battery voltage (V) and current (A, positive discharging) at the monitor shunt.
    PowerMonitor(PowerMonitorParams),
    /// MCU die temperature: °C.
    McuTemperature(McuTemperatureParams),
}

/// ToF phenomenon parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TofParams {
    /// Longest range returned; no return reads as this value, metres.
    pub max_range_m: f32,
    /// Range noise at zero distance, metres.
    pub sigma_m: f32,
    /// Additional noise per metre of range.
    pub sigma_per_m: f32,
}

impl Default for TofParams {
    fn default() -> Self {
        Self {
            max_range_m: 2.0,
            sigma_m: 0.003,
            sigma_per_m: 0.01,
        }
    }
}

/// IMU parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuParams {
    /// Accelerometer bias standard deviation (drawn once per world), m/s².
    pub accel_bias_sigma_m_s2: f32,
    /// Accelerometer white noise, m/s².
    pub accel_noise_m_s2: f32,
    /// Gyro bias standard deviation (drawn once per world), rad/s.
    pub gyro_bias_sigma_rad_s: f32,
    /// Gyro white noise, rad/s.
    pub gyro_noise_rad_s: f32,
    /// Extra accelerometer noise per ampere of motor current (vibration), m/s².
    pub motor_vibration_m_s2_per_a: f32,
}

impl Default for ImuParams {
    fn default() -> Self {
        Self {
            accel_bias_sigma_m_s2: 0.05,
            accel_noise_m_s2: 0.02,
            gyro_bias_sigma_rad_s: 0.005,
            gyro_noise_rad_s: 0.002,
            motor_vibration_m_s2_per_a: 0.3,
        }
    }
}

/// Light sensor parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightParams {
    /// Relative noise (flicker, shot noise), fraction of the reading.
    pub relative_noise: f32,
}

impl Default for LightParams {
    fn default() -> Self {
        Self {
            relative_noise: 0.01,
        }
    }
}

/// Beacon receiver parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeaconParams {
    /// Receiver half field of view, degrees; outside it nothing is received.
    pub half_fov_deg: f32,
    /// Relative noise of each beam reading.
    pub relative_noise: f32,
}

impl Default for BeaconParams {
    fn default() -> Self {
        Self {
            half_fov_deg: 70.0,
            relative_noise: 0.03,
        }
    }
}

/// Demodulating infrared receiver parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InfraredParams {
    /// Exponent `m` of the angular response `cosᵐ θ` (1: a bare photodiode's
    /// cosine, half sensitivity at 60°; larger is narrower).
    pub response_exponent: f32,
    /// Relative noise of the carrier strength.
    pub relative_noise: f32,
    /// Standard deviation of the receiver's own additive noise, mW/m².
    pub noise_floor_mw_m2: f32,
}

impl Default for InfraredParams {
    fn default() -> Self {
        Self {
            response_exponent: 1.0,
            relative_noise: 0.02,
            noise_floor_mw_m2: 0.02,
        }
    }
}

/// Microphone parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MicParams {
    /// Own motor noise at 1 A total motor current, dB SPL at the microphone.
    pub motor_noise_db_spl_at_1a: f32,
    /// Level fluctuation per reading, dB.
    pub fluctuation_db: f32,
}

impl Default for MicParams {
    fn default() -> Self {
        Self {
            motor_noise_db_spl_at_1a: 62.0,
            fluctuation_db: 1.0,
        }
    }
}

/// Air temperature sensor parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TemperatureParams {
    /// Fraction of the body's self-heating that reaches this sensor.
    pub self_heating_coupling: f32,
    /// Reading noise, °C.
    pub noise_c: f32,
}

impl Default for TemperatureParams {
    fn default() -> Self {
        Self {
            self_heating_coupling: 0.5,
            noise_c: 0.05,
        }
    }
}

/// Power monitor phenomenon parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerMonitorParams {
    /// Supply ripple seen on the bus voltage, volts.
    pub voltage_ripple_v: f32,
    /// Current ripple per ampere of motor current (PWM and commutation), A/A.
    pub motor_current_ripple: f32,
}

impl Default for PowerMonitorParams {
    fn default() -> Self {
        Self {
            voltage_ripple_v: 0.004,
            motor_current_ripple: 0.05,
        }
    }
}

/// MCU temperature parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct McuTemperatureParams {
    /// Fixed offset of this die's sensor (drawn once per world), °C standard deviation.
    pub offset_sigma_c: f32,
    /// Reading noise, °C.
    pub noise_c: f32,
}

impl Default for McuTemperatureParams {
    fn default() -> Self {
        Self {
            offset_sigma_c: 1.0,
            noise_c: 0.3,
        }
    }
}

fn check(ok: bool, key: &'static str, reason: &'static str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid { key, reason })
    }
}

fn positive(v: f32, key: &'static str) -> Result<(), ConfigError> {
    check(
        v.is_finite() && v > 0.0,
        key,
        "must be a finite number above zero",
    )
}

fn non_negative(v: f32, key: &'static str) -> Result<(), ConfigError> {
    check(
        v.is_finite() && v >= 0.0,
        key,
        "must be a finite number, zero or more",
    )
}

impl WorldConfig {
    /// The dock's outline for this robot's chassis.
    pub fn dock_outline(&self) -> DockOutline {
        DockOutline::new(&self.dock, self.robot.chassis_radius_m)
    }

    /// Checks every value the builders rely on; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = &self.physics;
        positive(p.physics_hz, "physics.physics_hz")?;
        check(
            p.physics_hz <= 10_000.0,
            "physics.physics_hz",
            "must be at most 10000",
        )?;
        check(
            (1..=64).contains(&p.solver_iterations),
            "physics.solver_iterations",
            "must be between 1 and 64",
        )?;
        non_negative(p.gravity_m_s2, "physics.gravity_m_s2")?;

        let a = &self.arena;
        positive(a.size_x_m, "arena.size_x_m")?;
        positive(a.size_y_m, "arena.size_y_m")?;
        positive(a.wall_height_m, "arena.wall_height_m")?;
        non_negative(a.floor_friction, "arena.floor_friction")?;
        non_negative(a.wall_friction, "arena.wall_friction")?;
        non_negative(a.diffuse_light_lux, "arena.diffuse_light_lux")?;
        check(
            a.ambient_temp_c.is_finite(),
            "arena.ambient_temp_c",
            "must be finite",
        )?;
        check(
            a.background_noise_db_spl.is_finite(),
            "arena.background_noise_db_spl",
            "must be finite",
        )?;
        positive(a.day.day_length_s, "arena.day.day_length_s")?;
        check(
            a.day.start_hour.is_finite()
                && a.day.sunrise_hour.is_finite()
                && a.day.sunset_hour.is_finite()
                && a.day.sunrise_hour < a.day.sunset_hour,
            "arena.day",
            "hours must be finite and sunrise before sunset",
        )?;
        for o in &a.obstacles {
            o.validate()?;
        }
        for l in &a.lights {
            check(
                l.x_m.is_finite()
                    && l.y_m.is_finite()
                    && l.z_m.is_finite()
                    && l.facing_yaw_deg.is_finite(),
                "arena.lights.position",
                "must be finite",
            )?;
            non_negative(l.intensity_cd, "arena.lights.intensity_cd")?;
        }

        let r = &self.robot;
        positive(r.chassis_radius_m, "robot.chassis_radius_m")?;
        positive(r.chassis_height_m, "robot.chassis_height_m")?;
        positive(r.ground_clearance_m, "robot.ground_clearance_m")?;
        positive(r.wheel_radius_m, "robot.wheel_radius_m")?;
        positive(r.wheel_mass_kg, "robot.wheel_mass_kg")?;
        positive(r.caster_radius_m, "robot.caster_radius_m")?;
        check(
            r.mass_kg.is_finite() && r.mass_kg > 2.0 * r.wheel_mass_kg,
            "robot.mass_kg",
            "must exceed the mass of both wheels",
        )?;
        check(
            r.wheel_track_m.is_finite()
                && r.wheel_track_m > 0.0
                && r.wheel_track_m < 2.0 * r.chassis_radius_m,
            "robot.wheel_track_m",
            "must be above zero and narrower than the chassis",
        )?;
        check(
            r.wheel_radius_m > r.ground_clearance_m,
            "robot.wheel_radius_m",
            "must exceed the ground clearance so the wheels reach the floor",
        )?;
        check(
            r.caster_radius_m * 2.0 > r.ground_clearance_m,
            "robot.caster_radius_m",
            "the caster ball must reach from the chassis to the floor",
        )?;
        check(
            r.axle_offset_x_m.abs() < r.chassis_radius_m * 0.6
                && r.caster_offset_x_m.abs() < r.chassis_radius_m
                && r.com_offset_x_m.abs() < r.chassis_radius_m * 0.6,
            "robot.axle_offset_x_m",
            "axle, caster and centre of mass must lie well inside the chassis",
        )?;
        check(
            (r.caster_offset_x_m - r.axle_offset_x_m).abs() > 0.01,
            "robot.caster_offset_x_m",
            "the caster must be away from the wheel axle or the robot tips",
        )?;
        for (v, k) in [
            (r.wheel_friction, "robot.wheel_friction"),
            (r.caster_friction, "robot.caster_friction"),
            (r.shell_friction, "robot.shell_friction"),
            (r.gearbox_friction_nm, "robot.gearbox_friction_nm"),
            (r.bumper.threshold_n, "robot.bumper.threshold_n"),
        ] {
            non_negative(v, k)?;
        }
        check(
            r.bumper.half_arc_deg.is_finite() && (0.0..=180.0).contains(&r.bumper.half_arc_deg),
            "robot.bumper.half_arc_deg",
            "must be between 0 and 180",
        )?;
        check(
            r.pads.arc_min_deg.is_finite()
                && r.pads.arc_max_deg.is_finite()
                && 0.0 <= r.pads.arc_min_deg
                && r.pads.arc_min_deg < r.pads.arc_max_deg
                && r.pads.arc_max_deg < 180.0,
            "robot.pads",
            "need 0 <= arc_min_deg < arc_max_deg < 180",
        )?;
        positive(r.pads.band_height_m, "robot.pads.band_height_m")?;
        non_negative(r.pads.centre_height_m, "robot.pads.centre_height_m")?;
        check(r.start.is_finite(), "robot.start", "must be finite")?;

        let d = &self.dock;
        check(d.pose.is_finite(), "dock.pose", "must be finite")?;
        check(
            d.throat_width_m.is_finite() && d.throat_width_m > 2.0 * r.chassis_radius_m,
            "dock.throat_width_m",
            "must be wider than the robot",
        )?;
        check(
            d.mouth_width_m.is_finite() && d.mouth_width_m > d.throat_width_m,
            "dock.mouth_width_m",
            "must be wider than dock.throat_width_m",
        )?;
        check(
            d.funnel_half_angle_deg.is_finite()
                && d.funnel_half_angle_deg > 1.0
                && d.funnel_half_angle_deg < 80.0,
            "dock.funnel_half_angle_deg",
            "must be between 1 and 80",
        )?;
        check(
            d.v_back_contact_deg.is_finite()
                && d.v_back_contact_deg > 10.0
                && d.v_back_contact_deg < 85.0,
            "dock.v_back_contact_deg",
            "must be between 10 and 85",
        )?;
        positive(d.wall_height_m, "dock.wall_height_m")?;
        positive(d.wall_thickness_m, "dock.wall_thickness_m")?;
        non_negative(d.pocket_length_m, "dock.pocket_length_m")?;
        non_negative(d.wall_friction, "dock.wall_friction")?;
        non_negative(d.chamfer_length_m, "dock.chamfer_length_m")?;
        check(
            d.chamfer_flare_deg.is_finite() && (0.0..=60.0).contains(&d.chamfer_flare_deg),
            "dock.chamfer_flare_deg",
            "must be between 0 and 60",
        )?;
        non_negative(d.ramp_height_m, "dock.ramp_height_m")?;
        positive(d.ramp_length_m, "dock.ramp_length_m")?;
        check(
            d.ramp_height_m < r.ground_clearance_m && d.ramp_height_m < 0.3 * d.ramp_length_m,
            "dock.ramp_height_m",
            "must be below the robot's ground clearance and a gentle slope",
        )?;
        let pin = &d.pins;
        check(
            pin.angle_from_axis_deg.is_finite()
                && pin.angle_from_axis_deg > 0.0
                && pin.angle_from_axis_deg < d.v_back_contact_deg + 20.0,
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
        let s = &d.soft_stop;
        non_negative(s.rest_compression_m, "dock.soft_stop.rest_compression_m")?;
        non_negative(s.stiffness_n_per_m, "dock.soft_stop.stiffness_n_per_m")?;
        non_negative(s.damping_n_s_per_m, "dock.soft_stop.damping_n_s_per_m")?;
        non_negative(s.half_width_m, "dock.soft_stop.half_width_m")?;
        let m = &d.magnet;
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
        let l = &d.lures;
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

        // The dock must stand inside the room: a pocket poking through a wall
        // would put the wall where the pins should be.
        let (hx, hy) = (0.5 * a.size_x_m, 0.5 * a.size_y_m);
        let yaw = d.pose.yaw_deg.to_radians();
        let (c, s) = (dm::cos(yaw), dm::sin(yaw));
        for (x, y) in self.dock_outline().footprint(d) {
            let wx = d.pose.x_m + x * c - y * s;
            let wy = d.pose.y_m + x * s + y * c;
            check(
                wx.abs() <= hx && wy.abs() <= hy,
                "dock.pose",
                "the dock's footprint must lie inside the arena walls",
            )?;
        }
        let rr = r.chassis_radius_m;
        check(
            r.start.x_m.abs() + rr <= hx && r.start.y_m.abs() + rr <= hy,
            "robot.start",
            "the robot must start inside the arena walls",
        )?;

        let w = &self.power;
        check(
            w.initial_soc.is_finite() && (0.0..=1.0).contains(&w.initial_soc),
            "power.initial_soc",
            "must be between 0 and 1",
        )?;
        positive(w.brownout_v, "power.brownout_v")?;
        positive(w.capacity_ah, "power.capacity_ah")?;
        positive(w.internal_resistance_ohm, "power.internal_resistance_ohm")?;
        check(
            w.restart_v.is_finite() && w.restart_v > w.brownout_v,
            "power.restart_v",
            "must exceed power.brownout_v (hysteresis)",
        )?;
        non_negative(w.logic_current_a, "power.logic_current_a")?;
        non_negative(w.led_current_a, "power.led_current_a")?;
        non_negative(
            w.mcu_thermal_resistance_k_per_w,
            "power.mcu_thermal_resistance_k_per_w",
        )?;
        positive(w.mcu_thermal_tau_s, "power.mcu_thermal_tau_s")?;
        non_negative(
            w.body_thermal_resistance_k_per_w,
            "power.body_thermal_resistance_k_per_w",
        )?;
        positive(w.body_thermal_tau_s, "power.body_thermal_tau_s")?;

        let mut seen: Vec<&str> = Vec::new();
        for m in &self.sensors.mounts {
            check(!m.id.is_empty(), "sensors.mounts.id", "must not be empty")?;
            if seen.contains(&m.id.as_str()) {
                return Err(ConfigError::DuplicateSensor(m.id.clone()));
            }
            seen.push(&m.id);
            check(m.pose.is_finite(), "sensors.mounts.pose", "must be finite")?;
            m.kind.validate()?;
        }
        Ok(())
    }
}

impl ObstacleConfig {
    /// Checks the obstacle's geometry.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            self.pose.is_finite(),
            "arena.obstacles.pose",
            "must be finite",
        )?;
        non_negative(self.friction, "arena.obstacles.friction")?;
        match self.shape {
            ObstacleShape::Box {
                size_x_m,
                size_y_m,
                height_m,
            } => {
                positive(size_x_m, "arena.obstacles.size_x_m")?;
                positive(size_y_m, "arena.obstacles.size_y_m")?;
                positive(height_m, "arena.obstacles.height_m")
            }
            ObstacleShape::Cylinder { radius_m, height_m } => {
                positive(radius_m, "arena.obstacles.radius_m")?;
                positive(height_m, "arena.obstacles.height_m")
            }
        }
    }
}

impl SensorKind {
    fn validate(&self) -> Result<(), ConfigError> {
        match self {
            SensorKind::Tof(p) => {
                positive(p.max_range_m, "sensors.tof.max_range_m")?;
                non_negative(p.sigma_m, "sensors.tof.sigma_m")?;
                non_negative(p.sigma_per_m, "sensors.tof.sigma_per_m")
            }
            SensorKind::Bumper | SensorKind::Rssi => Ok(()),
            SensorKind::Imu(p) => {
                for (v, k) in [
                    (p.accel_bias_sigma_m_s2, "sensors.imu.accel_bias_sigma_m_s2"),
                    (p.accel_noise_m_s2, "sensors.imu.accel_noise_m_s2"),
                    (p.gyro_bias_sigma_rad_s, "sensors.imu.gyro_bias_sigma_rad_s"),
                    (p.gyro_noise_rad_s, "sensors.imu.gyro_noise_rad_s"),
                    (
                        p.motor_vibration_m_s2_per_a,
                        "sensors.imu.motor_vibration_m_s2_per_a",
                    ),
                ] {
                    non_negative(v, k)?;
                }
                Ok(())
            }
            SensorKind::Light(p) => non_negative(p.relative_noise, "sensors.light.relative_noise"),
            SensorKind::Beacon(p) => {
                check(
                    p.half_fov_deg.is_finite() && p.half_fov_deg > 0.0 && p.half_fov_deg <= 90.0,
                    "sensors.beacon.half_fov_deg",
                    "must be between 0 and 90",
                )?;
                non_negative(p.relative_noise, "sensors.beacon.relative_noise")
            }
            SensorKind::Infrared(p) => {
                check(
                    p.response_exponent.is_finite()
                        && p.response_exponent > 0.0
                        && p.response_exponent <= 16.0,
                    "sensors.infrared.response_exponent",
                    "must be above 0 and at most 16",
                )?;
                non_negative(p.relative_noise, "sensors.infrared.relative_noise")?;
                non_negative(p.noise_floor_mw_m2, "sensors.infrared.noise_floor_mw_m2")
            }
            SensorKind::Microphone(p) => {
                check(
                    p.motor_noise_db_spl_at_1a.is_finite(),
                    "sensors.mic.motor_noise_db_spl_at_1a",
                    "must be finite",
                )?;
                non_negative(p.fluctuation_db, "sensors.mic.fluctuation_db")
            }
            SensorKind::Temperature(p) => {
                non_negative(
                    p.self_heating_coupling,
                    "sensors.temperature.self_heating_coupling",
                )?;
                non_negative(p.noise_c, "sensors.temperature.noise_c")
            }
            SensorKind::PowerMonitor(p) => {
                non_negative(p.voltage_ripple_v, "sensors.power_monitor.voltage_ripple_v")?;
                non_negative(
                    p.motor_current_ripple,
                    "sensors.power_monitor.motor_current_ripple",
                )
            }
            SensorKind::McuTemperature(p) => {
                non_negative(p.offset_sigma_c, "sensors.mcu_temperature.offset_sigma_c")?;
                non_negative(p.noise_c, "sensors.mcu_temperature.noise_c")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_world_validates() {
        assert_eq!(WorldConfig::default().validate(), Ok(()));
    }

    #[test]
    fn a_negative_chassis_radius_is_a_config_error() {
        let mut c = WorldConfig::default();
        c.robot.chassis_radius_m = -1.0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Invalid {
                key: "robot.chassis_radius_m",
                ..
            })
        ));
    }

    #[test]
    fn a_nan_physics_rate_is_a_config_error() {
        let mut c = WorldConfig::default();
        c.physics.physics_hz = f32::NAN;
        assert!(c.validate().is_err());
    }

    #[test]
    fn a_dock_through_a_wall_is_refused() {
        let mut c = WorldConfig::default();
        c.dock.pose = PlanarPose::new(0.4, -0.95, 90.0);
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Invalid {
                key: "dock.pose",
                ..
            })
        ));
    }

    #[test]
    fn a_magnet_out_of_its_physical_range_names_its_key() {
        type Spoil = fn(&mut MagnetConfig);
        let cases: [(Spoil, &str); 5] = [
            (|m| m.seated_pull_n = -0.1, "dock.magnet.seated_pull_n"),
            (|m| m.seated_pull_n = f32::NAN, "dock.magnet.seated_pull_n"),
            (|m| m.seated_gap_m = 0.0, "dock.magnet.seated_gap_m"),
            (|m| m.range_m = 0.003, "dock.magnet.range_m"),
            (
                |m| m.striker_half_arc_deg = 120.0,
                "dock.magnet.striker_half_arc_deg",
            ),
        ];
        for (spoil, want) in cases {
            let mut c = WorldConfig::default();
            spoil(&mut c.dock.magnet);
            match c.validate() {
                Err(ConfigError::Invalid { key, .. }) => assert_eq!(key, want),
                other => panic!("{want}: {other:?}"),
            }
        }
        let mut c = WorldConfig::default();
        c.dock.magnet.seated_pull_n = 0.0;
        assert_eq!(c.validate(), Ok(()), "a dock without a magnet is a dock");
    }

    #[test]
    fn duplicate_sensor_ids_are_refused() {
        let mut c = WorldConfig::default();
        let first = c.sensors.mounts[0].clone();
        c.sensors.mounts.push(first);
        assert!(matches!(c.validate(), Err(ConfigError::DuplicateSensor(_))));
    }
}
