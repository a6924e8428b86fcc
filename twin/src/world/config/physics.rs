//! `[physics]`: the integration settings.

use serde::Deserialize;

use super::checks::{check, non_negative, positive};
use crate::world::error::ConfigError;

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
    /// How the wheels meet the floor.
    pub fidelity: Fidelity,
}

/// How the wheels meet the floor: the reference a dock is designed against, or
/// a cheaper model for long runs, held to the reference by the fidelity tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// Wheel bodies on revolute joints: rapier resolves tyre grip and the
    /// gearbox's friction with the rest of the contacts.
    #[default]
    Reference,
    /// The wheels are colliders of the chassis and their grip is solved
    /// analytically: one body instead of three and no joints.
    Fast,
}

impl Fidelity {
    /// The lowest physics rate at which a robot seated on the dock with its
    /// motors off keeps contact (its ten-minute test, `tests/docking.rs`);
    /// one step of 20 Hz lower, the pins leave their working force band
    /// within 0.1 s (tested too).
    /// The reference holds from 80 Hz, the fast model from 40 Hz.
    pub const fn min_seated_physics_hz(self) -> f32 {
        match self {
            Fidelity::Reference => 80.0,
            Fidelity::Fast => 40.0,
        }
    }
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            physics_hz: 240.0,
            solver_iterations: 4,
            gravity_m_s2: 9.81,
            fidelity: Fidelity::Reference,
        }
    }
}

impl PhysicsConfig {
    /// Checks the integration settings; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(self.physics_hz, "physics.physics_hz")?;
        check(
            self.physics_hz <= 10_000.0,
            "physics.physics_hz",
            "must be at most 10000",
        )?;
        check(
            (1..=64).contains(&self.solver_iterations),
            "physics.solver_iterations",
            "must be between 1 and 64",
        )?;
        non_negative(self.gravity_m_s2, "physics.gravity_m_s2")?;
        Ok(())
    }
}
