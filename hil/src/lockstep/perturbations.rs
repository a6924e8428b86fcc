//! Scenario perturbations in a run: what each does to the twin or the body
//! adapter (the schedule of those not yet due is
//! [`crate::scenario::perturbation::Schedule`]).
//!
//! What it must not know: when a tick happens (the lockstep asks what is
//! due by a time). Invariant: each perturbation is applied once, in the
//! resolved order, at the first tick at or after its time.

use emergent_firmware::schema::BodySchema;
use emergent_twin::world::{PlanarPose, World};

use crate::body_adapter::{ACTUATORS, BodyAdapter, SENSORS};
use crate::error::RigError;
use crate::scenario::PerturbationAction;

/// Applies one perturbation to the world, or to the robot numbered
/// `robot` and its body adapter.
pub(super) fn apply(
    world: &mut World,
    robot: usize,
    adapter: &mut BodyAdapter,
    schema: &BodySchema<SENSORS, ACTUATORS>,
    action: &PerturbationAction,
) -> Result<(), RigError> {
    match action {
        PerturbationAction::MoveRobot { x_m, y_m, yaw_deg } => {
            world.teleport_robot_of(robot, PlanarPose::new(*x_m, *y_m, *yaw_deg))?
        }
        PerturbationAction::SetSoc { soc } => world.set_soc_of(robot, *soc)?,
        PerturbationAction::BlockDock { blocked } => world.block_dock(*blocked),
        PerturbationAction::SwitchLight { id, on } => world.set_light(id, *on)?,
        PerturbationAction::MaskChannel { channel, masked } => {
            let index = schema
                .sensors
                .iter()
                .position(|c| c.name == channel.as_str());
            let index = index
                .ok_or_else(|| RigError::Body(format!("no sensor channel `{channel}` to mask")))?;
            adapter.set_masked(index, *masked);
        }
        PerturbationAction::AddObstacle(o) => world.add_obstacle(o.clone())?,
        PerturbationAction::MoveObstacle {
            id,
            x_m,
            y_m,
            yaw_deg,
        } => world.move_obstacle(id, PlanarPose::new(*x_m, *y_m, *yaw_deg))?,
        PerturbationAction::RemoveObstacle { id } => world.remove_obstacle(id)?,
        PerturbationAction::StationPower { on } => world.set_station_power(*on),
    }
    Ok(())
}

/// A perturbation in words, for the event log.
pub(super) fn describe(action: &PerturbationAction) -> String {
    match action {
        PerturbationAction::MoveRobot { x_m, y_m, yaw_deg } => {
            format!("robot moved to ({x_m}, {y_m}) at {yaw_deg}°")
        }
        PerturbationAction::SetSoc { soc } => format!("state of charge set to {soc}"),
        PerturbationAction::BlockDock { blocked } => {
            format!("dock {}", if *blocked { "blocked" } else { "cleared" })
        }
        PerturbationAction::SwitchLight { id, on } => {
            format!("light `{id}` {}", if *on { "on" } else { "off" })
        }
        PerturbationAction::MaskChannel { channel, masked } => format!(
            "channel `{channel}` {}",
            if *masked { "masked" } else { "restored" }
        ),
        PerturbationAction::AddObstacle(o) => format!("obstacle `{}` added", o.id),
        PerturbationAction::MoveObstacle { id, .. } => format!("obstacle `{id}` moved"),
        PerturbationAction::RemoveObstacle { id } => format!("obstacle `{id}` removed"),
        PerturbationAction::StationPower { on } => {
            format!("station power {}", if *on { "on" } else { "off" })
        }
    }
}
