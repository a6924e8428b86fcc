//! `population`: robots the world places itself, for sweeps over how many
//! live together.
//!
//! What it does: the first robot stands at `robot.start`, as the only
//! robot would; each other starts at a pose drawn from the world's seed on
//! free floor: inside the walls, clear of the obstacles' bounding circles,
//! of the dock's footprint and of every robot placed before it.
//!
//! Invariants: the same config and seed give the same starts; drawn starts
//! never overlap one another, an obstacle or the dock; a room too full to
//! place them is a [`ConfigError`], never a loop without end.

use super::robot::RobotPlacement;
use super::{ObstacleShape, WorldConfig};
use crate::world::detmath as dm;
use crate::world::error::ConfigError;
use crate::world::noise::NoiseStream;

/// Free space kept around a drawn start, beyond touching, metres.
const CLEARANCE_M: f32 = 0.05;

/// Draws per robot before the room counts as full.
const ATTEMPTS: usize = 10_000;

/// The id of the `n`-th robot (from 1) of a population.
pub(super) fn id(n: usize) -> String {
    format!("r{n}")
}

/// The starts of `cfg.population` robots under `seed`.
pub(super) fn draw(cfg: &WorldConfig, seed: u64) -> Result<Vec<RobotPlacement>, ConfigError> {
    let r = cfg.robot.chassis_radius_m;
    let (hx, hy) = (
        0.5 * cfg.arena.size_x_m - r - CLEARANCE_M,
        0.5 * cfg.arena.size_y_m - r - CLEARANCE_M,
    );
    // The dock as a circle around its footprint's centre.
    let outline = cfg.dock_outline();
    let corners = outline.footprint(&cfg.dock);
    let (cx, cy) = (
        corners.iter().map(|c| c.0).sum::<f32>() / 4.0,
        corners.iter().map(|c| c.1).sum::<f32>() / 4.0,
    );
    let dock_r = corners
        .iter()
        .map(|c| (c.0 - cx).hypot(c.1 - cy))
        .fold(0.0f32, f32::max);
    let d = &cfg.dock.pose;
    let yaw = d.yaw_deg.to_radians();
    let dock = (
        d.x_m + cx * dm::cos(yaw) - cy * dm::sin(yaw),
        d.y_m + cx * dm::sin(yaw) + cy * dm::cos(yaw),
        dock_r,
    );
    let mut keep_out: Vec<(f32, f32, f32)> = cfg
        .arena
        .obstacles
        .iter()
        .map(|o| {
            let reach = match o.shape {
                ObstacleShape::Box {
                    size_x_m, size_y_m, ..
                } => 0.5 * size_x_m.hypot(size_y_m),
                ObstacleShape::Cylinder { radius_m, .. } => radius_m,
            };
            (o.pose.x_m, o.pose.y_m, reach)
        })
        .collect();
    keep_out.push(dock);
    let free = |x: f32, y: f32, placed: &[RobotPlacement]| {
        keep_out
            .iter()
            .all(|(ox, oy, reach)| (x - ox).hypot(y - oy) > reach + r + CLEARANCE_M)
            && placed
                .iter()
                .all(|p| (x - p.start.x_m).hypot(y - p.start.y_m) > 2.0 * r + CLEARANCE_M)
    };
    let mut stream = NoiseStream::named(seed, "population");
    let mut placed = vec![RobotPlacement {
        id: id(1),
        start: cfg.robot.start,
    }];
    for n in 2..=cfg.population as usize {
        let start = (0..ATTEMPTS).find_map(|_| {
            let x = (2.0 * stream.uniform() - 1.0) * hx;
            let y = (2.0 * stream.uniform() - 1.0) * hy;
            let yaw_deg = 360.0 * stream.uniform() - 180.0;
            free(x, y, &placed).then(|| super::PlanarPose::new(x, y, yaw_deg))
        });
        let Some(start) = start else {
            return Err(ConfigError::Invalid {
                key: "population",
                reason: "finds no free floor for that many robots in this room",
            });
        };
        placed.push(RobotPlacement { id: id(n), start });
    }
    Ok(placed)
}
