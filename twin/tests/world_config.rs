//! Scenario files fill `WorldConfig` partially; everything unstated keeps its default.

use emergent_twin::world::config::{ObstacleShape, SensorKind};
use emergent_twin::world::{World, WorldConfig};

fn parse(text: &str) -> WorldConfig {
    match toml::from_str::<WorldConfig>(text) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn an_empty_scenario_is_the_default_world() {
    assert_eq!(parse(""), WorldConfig::default());
}

#[test]
fn a_partial_scenario_overrides_only_what_it_states() {
    let cfg = parse(
        r#"
        [dock]
        funnel_half_angle_deg = 25.0
        mouth_width_m = 0.5
        [dock.pins]
        stiffness_n_per_m = 80.0
        [[dock.lures.beams]]
        name = "only"
        half_width_deg = 30.0

        [arena]
        size_x_m = 4.0
        [[arena.obstacles]]
        id = "pillar"
        pose = { x_m = 0.5, y_m = 0.5 }
        shape = { shape = "cylinder", radius_m = 0.05, height_m = 0.4 }

        [sensors]
        noise_enabled = false
        [[sensors.mounts]]
        id = "front"
        kind = { type = "tof", max_range_m = 1.2 }
        pose = { x_m = 0.08, z_m = 0.04 }
        [[sensors.mounts]]
        id = "bump"
        kind = { type = "bumper" }
        "#,
    );
    let d = WorldConfig::default();
    assert_eq!(cfg.dock.funnel_half_angle_deg, 25.0);
    assert_eq!(cfg.dock.pins.stiffness_n_per_m, 80.0);
    assert_eq!(cfg.dock.pins.preload_n, d.dock.pins.preload_n);
    assert_eq!(cfg.dock.throat_width_m, d.dock.throat_width_m);
    assert_eq!(cfg.dock.lures.beams.len(), 1);
    assert_eq!(cfg.arena.size_y_m, d.arena.size_y_m);
    assert!(
        matches!(cfg.arena.obstacles[0].shape, ObstacleShape::Cylinder { radius_m, .. } if radius_m == 0.05)
    );
    assert!(
        matches!(&cfg.sensors.mounts[0].kind, SensorKind::Tof(p) if p.max_range_m == 1.2 && p.sigma_m == 0.003)
    );
    let w = match World::new(cfg, 1) {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    };
    let names: Vec<&str> = w.channels().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["front", "bump"]);
}

#[test]
fn a_misspelt_key_is_refused() {
    assert!(toml::from_str::<WorldConfig>("[dock]\nfunel_half_angle_deg = 25.0\n").is_err());
    assert!(
        toml::from_str::<WorldConfig>(
            "[[sensors.mounts]]\nid = \"x\"\nkind = { type = \"tof\", range = 1.0 }\n"
        )
        .is_err()
    );
}
