//! Typed errors of the world: configuration errors apart from runtime refusals.
//!
//! What it must not know: how a CLI prints them. Each variant says when it happens
//! and its message names the key or id at fault.
//!
//! Invariants: building or driving a world never panics on bad input; it returns one
//! of these.

use thiserror::Error;

use crate::battery::BatteryConfigError;
use crate::motor::MotorConfigError;
use emergent_station::StationConfigError;

/// A configuration value the world cannot be built from.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ConfigError {
    /// A numeric value is out of its physical range (negative size, NaN, ...).
    #[error("`{key}` {reason}")]
    Invalid {
        /// Dotted path of the offending key.
        key: &'static str,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// Two sensor mounts share an id, so channels would be ambiguous.
    #[error("sensor id `{0}` appears twice in `sensors.mounts`; ids must be unique")]
    DuplicateSensor(String),
}

/// A runtime request the world refuses.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WorldError {
    /// The configuration does not validate.
    #[error("invalid world configuration")]
    Config(#[from] ConfigError),
    /// The cell model refused the power parameters (or a perturbed charge).
    #[error(
        "`power`: the battery model refused the cell parameters; hint: check power.capacity_ah, power.internal_resistance_ohm and the brownout thresholds"
    )]
    Battery(#[source] BatteryConfigError),
    /// The gearmotor model refused its parameters.
    #[error("`robot.wheel_radius_m`: the motor model refused the gearmotor parameters")]
    Motor(#[source] MotorConfigError),
    /// The station controller refused its configuration.
    #[error("`dock`: the station controller refused its configuration ({0:?})")]
    Station(StationConfigError),
    /// An actuator command holds a non-finite value.
    #[error("actuator command `{field}` is not finite ({value})")]
    NonFiniteCommand {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f32,
    },
    /// A perturbation names an obstacle that does not exist.
    #[error("no obstacle with id `{id}`; known: {known}")]
    UnknownObstacle {
        /// The id asked for.
        id: String,
        /// Comma-separated valid ids.
        known: String,
    },
    /// An obstacle id is already in use.
    #[error("an obstacle with id `{0}` already exists")]
    DuplicateObstacle(String),
    /// A perturbation names a light that does not exist.
    #[error("no light with id `{id}`; known: {known}")]
    UnknownLight {
        /// The id asked for.
        id: String,
        /// Comma-separated valid ids.
        known: String,
    },
    /// A robot number past the world's robots.
    #[error("no robot {robot}: the world holds {count} (numbered from 0)")]
    UnknownRobot {
        /// The number asked for.
        robot: usize,
        /// How many robots there are.
        count: usize,
    },
    /// A perturbation value is out of range (non-finite pose, SoC outside 0..1).
    #[error("perturbation `{what}` out of range: {reason}")]
    BadPerturbation {
        /// Which perturbation.
        what: &'static str,
        /// Why.
        reason: &'static str,
    },
}
