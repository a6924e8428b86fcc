//! Test helpers over the twin's scripted driver
//! ([`emergent_twin::world::scripted`]): the same harness, failing the test
//! on an error instead of returning it.

// Each test binary uses its own subset of these.
#![allow(dead_code, unused_imports)]

use core::ops::ControlFlow;

use emergent_twin::world::config::Fidelity;
use emergent_twin::world::scripted::StraightDriver;
use emergent_twin::world::{ActuatorCommand, GroundTruth, World, WorldConfig};

pub use emergent_twin::world::scripted::{SUBSTEPS_PER_TICK, approach_pose};

/// The default world at `fidelity`.
pub fn config_at(fidelity: Fidelity) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.physics.fidelity = fidelity;
    cfg
}

/// Builds a world or fails the test with the error.
pub fn world(cfg: WorldConfig, seed: u64) -> World {
    match World::new(cfg, seed) {
        Ok(w) => w,
        Err(e) => panic!("world: {e}"),
    }
}

/// Sets duties or fails the test.
pub fn drive(w: &mut World, left: f32, right: f32) {
    if let Err(e) = w.set_actuators(ActuatorCommand {
        left_duty: left,
        right_duty: right,
        led_level: 0.0,
    }) {
        panic!("actuators: {e}");
    }
}

/// Drives straight at `speed_m_s` for `seconds` with the scripted driver,
/// duty capped at `max_duty`.
pub fn drive_straight(w: &mut World, speed_m_s: f32, seconds: f32, max_duty: f32) -> GroundTruth {
    let driver = StraightDriver {
        speed_m_s,
        max_duty,
    };
    match driver.drive(w, seconds, |_| ControlFlow::Continue(())) {
        Ok(t) => t,
        Err(e) => panic!("drive: {e}"),
    }
}
