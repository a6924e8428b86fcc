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
