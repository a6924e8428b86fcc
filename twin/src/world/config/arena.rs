//! `[arena]`: the room, its obstacles, lights and day.

use serde::Deserialize;

use super::checks::{check, non_negative, positive};
use super::pose::PlanarPose;
use crate::world::error::ConfigError;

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

impl ArenaConfig {
    /// Checks the room, its obstacles and lights; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(self.size_x_m, "arena.size_x_m")?;
        positive(self.size_y_m, "arena.size_y_m")?;
        positive(self.wall_height_m, "arena.wall_height_m")?;
        non_negative(self.floor_friction, "arena.floor_friction")?;
        non_negative(self.wall_friction, "arena.wall_friction")?;
        non_negative(self.diffuse_light_lux, "arena.diffuse_light_lux")?;
        check(
            self.ambient_temp_c.is_finite(),
            "arena.ambient_temp_c",
            "must be finite",
        )?;
        check(
            self.background_noise_db_spl.is_finite(),
            "arena.background_noise_db_spl",
            "must be finite",
        )?;
        positive(self.day.day_length_s, "arena.day.day_length_s")?;
        check(
            self.day.start_hour.is_finite()
                && self.day.sunrise_hour.is_finite()
                && self.day.sunset_hour.is_finite()
                && self.day.sunrise_hour < self.day.sunset_hour,
            "arena.day",
            "hours must be finite and sunrise before sunset",
        )?;
        for o in &self.obstacles {
            o.validate()?;
        }
        for l in &self.lights {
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
