//! The room: floor, four walls, movable obstacles and ambient light sources.
//!
//! What it does: builds fixed colliders from [`ArenaConfig`], keeps obstacles
//! addressable by id for perturbations, and gives each light's current intensity
//! (lamps switch; windows follow the day/night cycle).
//!
//! What it must not know: the robot, the dock, sensors.
//!
//! Invariants: the floor's top surface is z = 0; obstacle ids are unique; every
//! obstacle is a fixed body of its own, so moving one never disturbs another.

use super::detmath as dm;
use rapier3d::prelude::*;

use super::config::{
    ArenaConfig, DayCycleConfig, LightConfig, LightKind, ObstacleConfig, ObstacleShape, PlanarPose,
};
use super::error::WorldError;
use super::robot::{GROUP_STATIC, floor_groups, planar_to_pose, upright};

/// A placed obstacle.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// Its configuration (pose kept current).
    pub config: ObstacleConfig,
    /// Its fixed body.
    pub body: RigidBodyHandle,
}

/// An ambient light and its switch.
#[derive(Debug, Clone)]
pub struct AmbientLight {
    /// Its configuration.
    pub config: LightConfig,
    /// Switched on.
    pub on: bool,
}

/// The room's state.
#[derive(Debug, Clone)]
pub struct Arena {
    /// The fixed body carrying floor, walls and the dock.
    pub ground: RigidBodyHandle,
    /// Obstacles, in insertion order.
    pub obstacles: Vec<Obstacle>,
    /// Lights, in configuration order.
    pub lights: Vec<AmbientLight>,
    day: DayCycleConfig,
}

fn static_groups() -> InteractionGroups {
    InteractionGroups::new(GROUP_STATIC, Group::ALL, InteractionTestMode::And)
}

impl Arena {
    /// Builds floor, walls, obstacles; validates obstacles' ids.
    pub fn build(cfg: &ArenaConfig, world: &mut PhysicsWorld) -> Result<Self, WorldError> {
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let (hx, hy) = (0.5 * cfg.size_x_m, 0.5 * cfg.size_y_m);
        let floor_th = 0.05;
        world.insert_collider(
            ColliderBuilder::cuboid(hx + 0.2, hy + 0.2, floor_th)
                .translation(Vector::new(0.0, 0.0, -floor_th))
                .friction(cfg.floor_friction)
                .collision_groups(floor_groups()),
            Some(ground),
        );
        let t = 0.05;
        let hz = 0.5 * cfg.wall_height_m;
        for (c, half) in [
            (
                Vector::new(hx + t, 0.0, hz),
                Vector::new(t, hy + 2.0 * t, hz),
            ),
            (
                Vector::new(-hx - t, 0.0, hz),
                Vector::new(t, hy + 2.0 * t, hz),
            ),
            (Vector::new(0.0, hy + t, hz), Vector::new(hx, t, hz)),
            (Vector::new(0.0, -hy - t, hz), Vector::new(hx, t, hz)),
        ] {
            world.insert_collider(
                ColliderBuilder::cuboid(half.x, half.y, half.z)
                    .translation(c)
                    .friction(cfg.wall_friction)
                    .collision_groups(static_groups()),
                Some(ground),
            );
        }
        let mut arena = Self {
            ground,
            obstacles: Vec::new(),
            lights: cfg
                .lights
                .iter()
                .map(|l| AmbientLight {
                    config: l.clone(),
                    on: l.on,
                })
                .collect(),
            day: cfg.day.clone(),
        };
        for o in &cfg.obstacles {
            arena.add_obstacle(o.clone(), world)?;
        }
        Ok(arena)
    }

    fn obstacle_index(&self, id: &str) -> Result<usize, WorldError> {
        self.obstacles
            .iter()
            .position(|o| o.config.id == id)
            .ok_or_else(|| WorldError::UnknownObstacle {
                id: id.to_string(),
                known: self
                    .obstacles
                    .iter()
                    .map(|o| o.config.id.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn obstacle_pose(shape: &ObstacleShape, pose: &PlanarPose) -> Pose {
        let h = match *shape {
            ObstacleShape::Box { height_m, .. } | ObstacleShape::Cylinder { height_m, .. } => {
                height_m
            }
        };
        planar_to_pose(pose, 0.5 * h)
    }

    /// Adds an obstacle (a caretaker drops a box).
    pub fn add_obstacle(
        &mut self,
        cfg: ObstacleConfig,
        world: &mut PhysicsWorld,
    ) -> Result<(), WorldError> {
        cfg.validate()?;
        if self.obstacles.iter().any(|o| o.config.id == cfg.id) {
            return Err(WorldError::DuplicateObstacle(cfg.id));
        }
        let body = world.insert_body(
            RigidBodyBuilder::fixed().pose(Self::obstacle_pose(&cfg.shape, &cfg.pose)),
        );
        let builder = match cfg.shape {
            ObstacleShape::Box {
                size_x_m,
                size_y_m,
                height_m,
            } => ColliderBuilder::cuboid(0.5 * size_x_m, 0.5 * size_y_m, 0.5 * height_m),
            ObstacleShape::Cylinder { radius_m, height_m } => {
                ColliderBuilder::cylinder(0.5 * height_m, radius_m)
                    .rotation(upright().to_scaled_axis())
            }
        };
        world.insert_collider(
            builder
                .friction(cfg.friction)
                .collision_groups(static_groups()),
            Some(body),
        );
        self.obstacles.push(Obstacle { config: cfg, body });
        Ok(())
    }

    /// Moves an obstacle.
    pub fn move_obstacle(
        &mut self,
        id: &str,
        pose: PlanarPose,
        world: &mut PhysicsWorld,
    ) -> Result<(), WorldError> {
        let i = self.obstacle_index(id)?;
        let o = &mut self.obstacles[i];
        o.config.pose = pose;
        if let Some(b) = world.bodies.get_mut(o.body) {
            b.set_position(Self::obstacle_pose(&o.config.shape, &pose), true);
        }
        Ok(())
    }

    /// Removes an obstacle.
    pub fn remove_obstacle(
        &mut self,
        id: &str,
        world: &mut PhysicsWorld,
    ) -> Result<(), WorldError> {
        let i = self.obstacle_index(id)?;
        let o = self.obstacles.remove(i);
        world.remove_body_with_colliders(o.body, true);
        Ok(())
    }

    /// Switches a light.
    pub fn set_light(&mut self, id: &str, on: bool) -> Result<(), WorldError> {
        let known = self
            .lights
            .iter()
            .map(|l| l.config.id.clone())
            .collect::<Vec<_>>()
            .join(", ");
        let light = self
            .lights
            .iter_mut()
            .find(|l| l.config.id == id)
            .ok_or_else(|| WorldError::UnknownLight {
                id: id.to_string(),
                known,
            })?;
        light.on = on;
        Ok(())
    }

    /// Daylight factor 0..1 at virtual time `t_s`: a half-sine between sunrise and sunset.
    pub fn daylight(&self, t_s: f64) -> f32 {
        let d = &self.day;
        let hour = (f64::from(d.start_hour) + t_s / f64::from(d.day_length_s) * 24.0)
            .rem_euclid(24.0) as f32;
        if hour <= d.sunrise_hour || hour >= d.sunset_hour {
            0.0
        } else {
            dm::sin(
                core::f32::consts::PI * (hour - d.sunrise_hour) / (d.sunset_hour - d.sunrise_hour),
            )
        }
    }

    /// A light's current luminous intensity, candela.
    pub fn intensity_cd(&self, light: &AmbientLight, t_s: f64) -> f32 {
        if !light.on {
            return 0.0;
        }
        match light.config.kind {
            LightKind::Lamp => light.config.intensity_cd,
            LightKind::Window => light.config.intensity_cd * self.daylight(t_s),
        }
    }
}
