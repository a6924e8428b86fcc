//! The world's configuration: arena, robot, dock, power and sensor mounts.
//!
//! What it does: plain serde-deserialisable data with a sensible default for every
//! field (a scenario file only states what it changes), plus `validate`, which
//! turns physically impossible values into a typed [`ConfigError`] before any
//! body is built. Each section lives in its own file and validates itself;
//! [`WorldConfig::validate`] runs them in file order and then checks where the
//! sections meet (the dock and the robot's start inside the room).
//!
//! What it must not know: rapier, the firmware's channels or couplings. Sensor ids
//! here are the twin's own names; mapping them to firmware channels is the rig's job.
//!
//! Invariants: `WorldConfig::default()` validates; every length is metres, every
//! angle in a `_deg` field is degrees, every mass kilograms; `validate` never
//! panics, whatever the numbers.

mod arena;
mod checks;
mod dock;
mod physics;
mod population;
mod pose;
mod power;
mod robot;
mod sensors;

pub use arena::{
    ArenaConfig, DayCycleConfig, LightConfig, LightKind, ObstacleConfig, ObstacleShape,
};
pub use dock::{BeamConfig, DockConfig, LureConfig, MagnetConfig, PinConfig, SoftStopConfig};
pub use physics::{Fidelity, PhysicsConfig};
pub use pose::{MountPose, PlanarPose};
pub use power::PowerConfig;
pub use robot::{BumperConfig, PadConfig, RobotConfig, RobotPlacement};
pub use sensors::{
    BeaconParams, ImuParams, InfraredParams, LightParams, McuTemperatureParams, MicParams,
    PowerMonitorParams, SensorKind, SensorMount, SensorsConfig, TemperatureParams, TofParams,
};

use serde::Deserialize;

use super::detmath as dm;
use super::dock_outline::DockOutline;
use super::error::ConfigError;
use checks::check;

/// Everything the world is built from.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Integration settings.
    pub physics: PhysicsConfig,
    /// Room, obstacles and ambient light.
    pub arena: ArenaConfig,
    /// The robot body (every robot's).
    pub robot: RobotConfig,
    /// The robots and their starts (`[[world.robots]]`); none places one
    /// robot, [`ONLY_ROBOT`], at `robot.start`, unless `population` does.
    pub robots: Vec<RobotPlacement>,
    /// Robots the world places itself (instead of `robots`): `r1` at
    /// `robot.start`, `r2`… at starts drawn from the world's seed on free
    /// floor; 0 places none.
    pub population: u32,
    /// The charging dock.
    pub dock: DockConfig,
    /// Battery, loads and brownout thresholds.
    pub power: PowerConfig,
    /// Sensor mounts; the channel order of a sensor frame follows this list.
    pub sensors: SensorsConfig,
}

/// Robots one world holds at most.
pub const MAX_ROBOTS: usize = 16;

/// The name of the only robot of a world that places none.
pub const ONLY_ROBOT: &str = "robot";

impl WorldConfig {
    /// Whether the world places its robots (`robots` or `population`),
    /// rather than holding the only robot.
    pub fn places_robots(&self) -> bool {
        !self.robots.is_empty() || self.population > 0
    }

    /// The robots' ids, in order.
    pub fn robot_ids(&self) -> Vec<String> {
        if !self.robots.is_empty() {
            self.robots.iter().map(|r| r.id.clone()).collect()
        } else if self.population > 0 {
            (1..=self.population as usize).map(population::id).collect()
        } else {
            vec![ONLY_ROBOT.into()]
        }
    }

    /// The robots this world holds under `seed`, in order: `robots`, the
    /// `population` it draws, or the only robot at `robot.start`.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] on `population` if the room has no free
    /// floor for so many.
    pub fn placements(&self, seed: u64) -> Result<Vec<RobotPlacement>, ConfigError> {
        if !self.robots.is_empty() {
            Ok(self.robots.clone())
        } else if self.population > 0 {
            population::draw(self, seed)
        } else {
            Ok(vec![RobotPlacement {
                id: ONLY_ROBOT.into(),
                start: self.robot.start,
            }])
        }
    }

    /// The dock's outline for this robot's chassis.
    pub fn dock_outline(&self) -> DockOutline {
        DockOutline::new(&self.dock, self.robot.chassis_radius_m)
    }

    /// Checks every value the builders rely on; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.physics.validate()?;
        self.arena.validate()?;
        self.robot.validate()?;
        self.dock.validate(&self.robot)?;
        self.validate_placement()?;
        self.power.validate()?;
        self.sensors.validate()
    }

    /// Checks where the sections meet: the dock and the robot's start must
    /// stand inside the room.
    fn validate_placement(&self) -> Result<(), ConfigError> {
        let (a, d, r) = (&self.arena, &self.dock, &self.robot);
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
            self.robots.is_empty() || self.population == 0,
            "population",
            "places robots itself: leave it out where [[world.robots]] places them",
        )?;
        let count = self.robot_ids().len();
        let key = if self.population > 0 {
            "population"
        } else {
            "robots"
        };
        check(count <= MAX_ROBOTS, key, "at most 16 robots share a world")?;
        check(
            count == 1 || self.physics.fidelity == Fidelity::Reference,
            key,
            "several robots need the reference fidelity: the fast model solves a robot's \
             contacts against fixed things only",
        )?;
        // Drawn starts are free by construction; the seed draws them.
        let placements = if self.population > 0 {
            vec![RobotPlacement {
                id: population::id(1),
                start: self.robot.start,
            }]
        } else {
            self.placements(0)?
        };
        for (i, p) in placements.iter().enumerate() {
            check(
                p.start.is_finite(),
                "robots",
                "must give every robot a finite start",
            )?;
            check(
                p.start.x_m.abs() + rr <= hx && p.start.y_m.abs() + rr <= hy,
                if self.robots.is_empty() {
                    "robot.start"
                } else {
                    "robots"
                },
                "the robot must start inside the arena walls",
            )?;
            check(
                !p.id.is_empty()
                    && p.id
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'),
                "robots",
                "must name each robot with letters, digits, `-` and `_`",
            )?;
            for q in &placements[..i] {
                check(q.id != p.id, "robots", "must not give two robots one id")?;
                check(
                    (p.start.x_m - q.start.x_m).hypot(p.start.y_m - q.start.y_m) >= 2.0 * rr,
                    "robots",
                    "must not start two robots inside each other",
                )?;
            }
        }
        Ok(())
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
