//! Bad input is a typed error, never a panic.

use emergent_twin::world::{
    ActuatorCommand, ConfigError, ObstacleConfig, PlanarPose, World, WorldConfig, WorldError,
};

#[test]
fn a_bad_config_is_a_typed_error_naming_its_key() {
    let mut cfg = WorldConfig::default();
    cfg.dock.mouth_width_m = 0.1;
    match World::new(cfg, 1) {
        Err(WorldError::Config(ConfigError::Invalid { key, .. })) => {
            assert_eq!(key, "dock.mouth_width_m")
        }
        other => panic!("expected a config error, got {other:?}"),
    }
    let mut cfg = WorldConfig::default();
    cfg.physics.physics_hz = f32::INFINITY;
    assert!(World::new(cfg, 1).is_err());
}

#[test]
fn non_finite_commands_and_perturbations_are_refused_and_change_nothing() {
    let mut w = match World::new(WorldConfig::default(), 1) {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    };
    let before = w.state_hash();
    let nan = ActuatorCommand {
        left_duty: f32::NAN,
        ..ActuatorCommand::default()
    };
    assert!(matches!(
        w.set_actuators(nan),
        Err(WorldError::NonFiniteCommand {
            field: "left_duty",
            ..
        })
    ));
    assert!(
        w.teleport_robot(PlanarPose::new(f32::NAN, 0.0, 0.0))
            .is_err()
    );
    assert!(w.set_soc(1.5).is_err());
    assert!(matches!(
        w.remove_obstacle("nope"),
        Err(WorldError::UnknownObstacle { .. })
    ));
    assert!(matches!(
        w.set_light("nope", true),
        Err(WorldError::UnknownLight { .. })
    ));
    let dup = ObstacleConfig {
        id: "crate".into(),
        ..ObstacleConfig::default()
    };
    assert!(matches!(
        w.add_obstacle(dup),
        Err(WorldError::DuplicateObstacle(_))
    ));
    assert_eq!(before, w.state_hash());
}

#[test]
fn duties_beyond_the_range_are_saturated() {
    let mut w = match World::new(WorldConfig::default(), 1) {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    };
    let cmd = ActuatorCommand {
        left_duty: 5.0,
        right_duty: -5.0,
        led_level: 2.0,
    };
    assert!(w.set_actuators(cmd).is_ok());
    let _ = w.step(24);
    assert!(
        w.ground_truth().yaw_rate_rad_s < 0.0,
        "full right turn expected"
    );
}
