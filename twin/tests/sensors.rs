//! Sensor synthesis against the physical laws it implements.

mod common;

use common::{SUBSTEPS_PER_TICK, drive, world};
use emergent_twin::world::config::{
    InfraredParams, LightKind, LightParams, MountPose, SensorKind, SensorMount, TofParams,
};
use emergent_twin::world::{ObstacleConfig, PlanarPose, World, WorldConfig};

/// A room with no obstacles and no noise.
fn quiet() -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.arena.obstacles.clear();
    cfg.sensors.noise_enabled = false;
    cfg
}

fn place(w: &mut World, pose: PlanarPose) {
    if let Err(e) = w.teleport_robot(pose) {
        panic!("{e}");
    }
    let _ = w.step(SUBSTEPS_PER_TICK * 4);
    w.sense();
}

fn reading(w: &World, name: &str) -> f32 {
    match w.reading(name) {
        Some(v) => v,
        None => panic!("no channel {name}"),
    }
}

#[test]
fn tof_reads_a_wall_at_its_distance() {
    // Law: a time-of-flight range is the straight-line distance from the sensor
    // to the first surface along its axis.
    let cfg = quiet();
    let wall_x = 0.5 * cfg.arena.size_x_m;
    let mount_x = match cfg.sensors.mounts.iter().find(|m| m.id == "tof_front") {
        Some(m) => m.pose.x_m,
        None => panic!("no tof_front"),
    };
    let mut w = world(cfg, 1);
    for x in [0.4f32, 0.8, 1.1] {
        place(&mut w, PlanarPose::new(x, 0.3, 0.0));
        let expected = wall_x - x - mount_x;
        let got = reading(&w, "tof_front");
        assert!(
            (got - expected).abs() < 0.002,
            "at x={x}: read {got}, wall at {expected}"
        );
    }
    // A sensor yawed 45° on a robot facing the wall meets it obliquely, at
    // (wall − sensor x) / cos 45°, well before the side wall.
    place(&mut w, PlanarPose::new(1.0, 0.0, 0.0));
    let tof_left = reading(&w, "tof_left");
    let expected = (wall_x - 1.058) / core::f32::consts::FRAC_1_SQRT_2;
    assert!(
        (tof_left - expected).abs() < 0.003,
        "tof_left {tof_left} vs {expected}"
    );
}

#[test]
fn tof_noise_grows_with_range_and_out_of_range_reads_max() {
    // Law: ToF range noise σ = σ0 + k·d; with no return the sensor reports its maximum.
    let mut cfg = WorldConfig::default();
    cfg.arena.obstacles.clear();
    cfg.sensors.mounts = vec![SensorMount {
        id: "tof".into(),
        kind: SensorKind::Tof(TofParams {
            max_range_m: 0.5,
            ..TofParams::default()
        }),
        pose: MountPose {
            x_m: 0.082,
            z_m: 0.045,
            ..MountPose::default()
        },
    }];
    let mut w = world(cfg, 4);
    place(&mut w, PlanarPose::new(0.0, 0.0, 0.0));
    assert_eq!(reading(&w, "tof"), 0.5);
    let spread = |w: &mut World| {
        let xs: Vec<f32> = (0..200)
            .map(|_| {
                let _ = w.step(1);
                w.sense().values[0]
            })
            .collect();
        let m = xs.iter().sum::<f32>() / xs.len() as f32;
        (xs.iter().map(|x| (x - m) * (x - m)).sum::<f32>() / xs.len() as f32).sqrt()
    };
    place(&mut w, PlanarPose::new(1.3, 0.0, 0.0));
    let near = spread(&mut w);
    place(&mut w, PlanarPose::new(1.0, 0.0, 0.0));
    let far = spread(&mut w);
    assert!(far > near && near > 0.0, "near σ {near}, far σ {far}");
}

#[test]
fn rssi_falls_with_distance_from_the_dock() {
    // Law: log-distance path loss: received power falls by 10·n·log10(d2/d1) dB.
    let cfg = quiet();
    let n = cfg.dock.lures.rf_path_loss_exponent;
    let dock = cfg.dock.pose;
    let mut w = world(cfg, 1);
    let mut last: Option<(f32, f32)> = None;
    for d in [0.5f32, 1.0, 2.0] {
        place(&mut w, PlanarPose::new(dock.x_m + d, dock.y_m, 180.0));
        let rssi = reading(&w, "rssi");
        if let Some((d0, r0)) = last {
            // The antenna sits behind the docked centre; compare against its distance.
            let expected = 10.0 * n * ((d + 0.16) / (d0 + 0.16)).log10();
            assert!(
                r0 > rssi,
                "rssi did not fall: {r0} at {d0} m, {rssi} at {d} m"
            );
            assert!(
                (r0 - rssi - expected).abs() < 0.6,
                "drop {} dB, expected {expected}",
                r0 - rssi
            );
        }
        last = Some((d, rssi));
    }
}

#[test]
fn rssi_shadowing_is_spatially_correlated_and_fading_averages_out() {
    // Law: log-normal shadowing is a property of the place (repeatable there),
    // fast fading is per reading with zero mean.
    let mut cfg = WorldConfig::default();
    cfg.arena.obstacles.clear();
    let dock = cfg.dock.pose;
    let mut w = world(cfg, 11);
    let mean_at = |w: &mut World, x: f32| {
        place(w, PlanarPose::new(dock.x_m + x, dock.y_m, 180.0));
        (0..400)
            .map(|_| {
                let _ = w.step(1);
                w.sense();
                reading(w, "rssi")
            })
            .sum::<f32>()
            / 400.0
    };
    let a = mean_at(&mut w, 1.0);
    let b = mean_at(&mut w, 2.0);
    let a_again = mean_at(&mut w, 1.0);
    assert!(
        (a - a_again).abs() < 0.5,
        "same place, different mean: {a} vs {a_again}"
    );
    assert!(a > b, "mean rssi should fall with distance: {a} vs {b}");
}

#[test]
fn light_follows_the_inverse_square_and_cosine_laws_and_is_occluded() {
    // Law: illuminance from a point source is E = I·cos θ / d² (Lambert's cosine
    // law at the sensor, inverse square in distance), and zero behind an opaque body.
    let mut cfg = quiet();
    cfg.arena.diffuse_light_lux = 0.0;
    cfg.dock.lures.led_intensity_cd = 0.0;
    cfg.arena.lights.retain(|l| l.kind == LightKind::Lamp);
    let lamp = cfg.arena.lights[0].clone();
    let mount = |id: &str, pitch_deg: f32| SensorMount {
        id: id.into(),
        kind: SensorKind::Light(LightParams::default()),
        pose: MountPose {
            x_m: 0.0,
            y_m: 0.0,
            z_m: 0.07,
            yaw_deg: 0.0,
            pitch_deg,
        },
    };
    cfg.sensors.mounts = vec![
        mount("up", 90.0),
        mount("tilt60", 30.0),
        mount("tilt30", 60.0),
    ];
    let mut w = world(cfg, 1);
    // Directly under the lamp: the upward sensor sees θ = 0; a sensor tilted by
    // 60° from vertical reads cos 60° of it.
    place(&mut w, PlanarPose::new(lamp.x_m, lamp.y_m, 0.0));
    let h = lamp.z_m - 0.07;
    let up = reading(&w, "up");
    let expected = lamp.intensity_cd / (h * h);
    assert!(
        (up - expected).abs() / expected < 0.02,
        "up {up} vs {expected}"
    );
    let t60 = reading(&w, "tilt60") / up;
    let t30 = reading(&w, "tilt30") / up;
    assert!((t60 - 0.5).abs() < 0.02, "tilt 60° ratio {t60}");
    assert!(
        (t30 - 30f32.to_radians().cos()).abs() < 0.02,
        "tilt 30° ratio {t30}"
    );
    // Off to the side by the lamp's height: cos θ = 1/√2 and d² = 2h², so E/E0 = 1/(2√2).
    place(&mut w, PlanarPose::new(lamp.x_m + h, lamp.y_m, 0.0));
    let side = reading(&w, "up") / expected;
    assert!(
        (side - 1.0 / (2.0 * 2f32.sqrt())).abs() < 0.02,
        "off-axis ratio {side}"
    );
    // An obstacle between lamp and sensor casts a shadow.
    let added = w.add_obstacle(ObstacleConfig {
        id: "shade".into(),
        pose: PlanarPose::new(lamp.x_m + 0.5 * h, lamp.y_m, 0.0),
        shape: emergent_twin::world::config::ObstacleShape::Box {
            size_x_m: 0.1,
            size_y_m: 0.3,
            height_m: 0.9,
        },
        friction: 0.5,
    });
    assert!(added.is_ok());
    place(&mut w, PlanarPose::new(lamp.x_m + h, lamp.y_m, 0.0));
    assert_eq!(reading(&w, "up"), 0.0);
    // Switching the lamp off darkens the room.
    assert!(w.set_light("lamp", false).is_ok());
    assert!(w.remove_obstacle("shade").is_ok());
    place(&mut w, PlanarPose::new(lamp.x_m, lamp.y_m, 0.0));
    assert_eq!(reading(&w, "up"), 0.0);
}

#[test]
fn the_directional_beacon_is_seen_only_inside_its_sector() {
    // Law: each beam radiates into a sector about the dock axis; outside its
    // sector (plus the soft edge) a receiver gets nothing from it.
    let cfg = quiet();
    let dock = cfg.dock.pose;
    let mut w = world(cfg, 1);
    let at_angle = |w: &mut World, deg: f32| {
        let r = 0.8;
        let a = deg.to_radians();
        place(
            w,
            PlanarPose::new(dock.x_m + r * a.cos(), dock.y_m + r * a.sin(), 180.0 + deg),
        );
        [
            reading(w, "beacon.left"),
            reading(w, "beacon.centre"),
            reading(w, "beacon.right"),
        ]
    };
    let centre = at_angle(&mut w, 0.0);
    assert!(
        centre[1] > 0.0 && centre[0] == 0.0 && centre[2] == 0.0,
        "on axis: {centre:?}"
    );
    let left = at_angle(&mut w, 20.0);
    assert!(
        left[0] > 0.0 && left[1] == 0.0 && left[2] == 0.0,
        "left sector: {left:?}"
    );
    let right = at_angle(&mut w, -20.0);
    assert!(
        right[2] > 0.0 && right[1] == 0.0 && right[0] == 0.0,
        "right sector: {right:?}"
    );
    let outside = at_angle(&mut w, 60.0);
    assert_eq!(outside, [0.0; 3], "outside all sectors");
}

/// The beams' summed intensity on the dock axis, mW/sr.
fn on_axis_intensity_mw_sr(cfg: &WorldConfig) -> f32 {
    cfg.dock
        .lures
        .beams
        .iter()
        .filter(|b| b.centre_deg.abs() <= b.half_width_deg)
        .map(|b| b.intensity_mw_sr)
        .sum()
}

/// A pose `r` metres from the dock at bearing `deg` off its axis, facing the
/// dock turned by `turn_deg` (positive turns the robot left, which puts the
/// dock on its right).
fn facing_dock(cfg: &WorldConfig, r: f32, deg: f32, turn_deg: f32) -> PlanarPose {
    let dock = cfg.dock.pose;
    let a = (dock.yaw_deg + deg).to_radians();
    PlanarPose::new(
        dock.x_m + r * a.cos(),
        dock.y_m + r * a.sin(),
        dock.yaw_deg + deg + 180.0 + turn_deg,
    )
}

fn ir_pair(w: &World) -> (f32, f32) {
    (reading(w, "ir_left"), reading(w, "ir_right"))
}

#[test]
fn infrared_strength_falls_with_the_inverse_square_of_distance() {
    // Law: irradiance from a point emitter is E = I / d² on its axis, so
    // 1/√E grows linearly with distance, with slope 1/√I.
    let mut cfg = quiet();
    let height_m = cfg.dock.lures.led_height_m;
    cfg.sensors.mounts.push(SensorMount {
        id: "ir_level".into(),
        kind: SensorKind::Infrared(InfraredParams::default()),
        pose: MountPose {
            z_m: height_m,
            ..MountPose::default()
        },
    });
    let intensity = on_axis_intensity_mw_sr(&cfg);
    let dock_x = cfg.dock.pose.x_m;
    let mut w = world(cfg.clone(), 1);
    let mut points = Vec::new();
    for d in [0.5f32, 1.0, 2.0] {
        place(&mut w, facing_dock(&cfg, d, 0.0, 0.0));
        let e = reading(&w, "ir_level");
        assert!(e > 0.0, "no signal at {d} m");
        points.push((dock_x + d, 1.0 / e.sqrt()));
    }
    let (x0, y0) = points[0];
    let (x2, y2) = points[2];
    let slope = (y2 - y0) / (x2 - x0);
    assert!(
        (slope * intensity.sqrt() - 1.0).abs() < 0.01,
        "slope {slope} vs 1/√I = {}",
        1.0 / intensity.sqrt()
    );
    let (x1, y1) = points[1];
    let on_line = y0 + slope * (x1 - x0);
    assert!(
        (y1 - on_line).abs() / y1 < 0.005,
        "1/√E at 1 m: {y1} vs {on_line}"
    );
    // With its noise on, the receiver stays within a few per cent of the law.
    cfg.sensors.noise_enabled = true;
    let mut w = world(cfg.clone(), 3);
    place(&mut w, facing_dock(&cfg, 1.0, 0.0, 0.0));
    let noisy = reading(&w, "ir_level");
    let law = 1.0 / (on_line * on_line);
    assert!((noisy - law).abs() / law < 0.1, "noisy {noisy} vs {law}");
}

#[test]
fn the_infrared_receiver_on_the_docks_side_reads_more() {
    // Law: each receiver's response falls with the cosine of the angle off
    // its axis; with the receivers yawed ±θ, the one turned towards the dock
    // sees it nearer its axis and reads more.
    let cfg = quiet();
    let mut w = world(cfg.clone(), 1);
    place(&mut w, facing_dock(&cfg, 1.0, 0.0, 0.0));
    let (l, r) = ir_pair(&w);
    assert!(
        l > 0.0 && (l - r).abs() / l < 0.05,
        "dock ahead: {l} vs {r}"
    );
    // Turned right, the dock is on the robot's left.
    place(&mut w, facing_dock(&cfg, 1.0, 0.0, -30.0));
    let (l, r) = ir_pair(&w);
    assert!(l > 1.5 * r, "dock on the left: left {l}, right {r}");
    place(&mut w, facing_dock(&cfg, 1.0, 0.0, 30.0));
    let (l, r) = ir_pair(&w);
    assert!(r > 1.5 * l, "dock on the right: left {l}, right {r}");
    // From off the axis too.
    place(&mut w, facing_dock(&cfg, 1.0, 45.0, -30.0));
    let (l, r) = ir_pair(&w);
    assert!(
        l > 1.5 * r,
        "off axis, dock on the left: left {l}, right {r}"
    );
}

#[test]
fn room_lights_do_not_reach_the_infrared_receivers() {
    // Law: the receivers demodulate the dock's carrier; a lamp or a window
    // is not modulated at it, so switching them changes no infrared
    // reading, while the photodiodes see the change.
    let mut cfg = WorldConfig::default();
    cfg.arena.obstacles.clear();
    let mut lit = world(cfg.clone(), 5);
    let mut dark = world(cfg.clone(), 5);
    for id in ["lamp", "window"] {
        assert!(dark.set_light(id, false).is_ok());
    }
    for (r, deg, turn) in [(0.5, 0.0, 0.0), (1.0, 30.0, -20.0), (2.0, -20.0, 10.0)] {
        let pose = facing_dock(&cfg, r, deg, turn);
        place(&mut lit, pose);
        place(&mut dark, pose);
        let (a, b) = (ir_pair(&lit), ir_pair(&dark));
        assert!(a.0 > 0.0 && a.1 > 0.0, "no signal at {pose:?}");
        for (x, y) in [(a.0, b.0), (a.1, b.1)] {
            assert!(
                (x - y).abs() <= 1.0e-6 * x,
                "lights changed infrared at {pose:?}: {x} vs {y}"
            );
        }
        let light = |w: &World| reading(w, "light_left") + reading(w, "light_right");
        assert!(
            light(&lit) > light(&dark) + 1.0,
            "the photodiodes should see the lights at {pose:?}"
        );
    }
}

#[test]
fn an_obstacle_in_the_line_of_sight_blocks_the_infrared_beacon() {
    // Law: infrared does not pass through an opaque body: a box between the
    // dock's emitter and the receivers leaves them nothing.
    let cfg = quiet();
    let mut w = world(cfg.clone(), 1);
    let pose = facing_dock(&cfg, 1.2, 0.0, 0.0);
    place(&mut w, pose);
    let (l, r) = ir_pair(&w);
    assert!(l > 0.0 && r > 0.0, "open line of sight: {l}, {r}");
    let added = w.add_obstacle(ObstacleConfig {
        id: "screen".into(),
        pose: PlanarPose::new(cfg.dock.pose.x_m + 0.6, cfg.dock.pose.y_m, 0.0),
        shape: emergent_twin::world::config::ObstacleShape::Box {
            size_x_m: 0.05,
            size_y_m: 0.4,
            height_m: 0.3,
        },
        friction: 0.5,
    });
    assert!(added.is_ok());
    place(&mut w, pose);
    assert_eq!(ir_pair(&w), (0.0, 0.0));
}

#[test]
fn the_infrared_beacon_reaches_the_room_in_front_of_the_dock() {
    // Law: with a wide flood beam and the inverse square, every place in
    // front of the dock gets the carrier above the receivers' threshold
    // (0.1 mW/m²), and along any ray from the dock it falls with distance.
    let mut cfg = quiet();
    cfg.arena.size_x_m = 3.0;
    cfg.arena.size_y_m = 3.0;
    cfg.dock.pose = PlanarPose::new(-1.2, 0.0, 0.0);
    let mut w = world(cfg.clone(), 1);
    let strongest = |w: &World| {
        let (l, r) = ir_pair(w);
        l.max(r)
    };
    for deg in [-60.0f32, -30.0, 0.0, 30.0, 60.0] {
        let mut last = f32::INFINITY;
        for r in [0.4f32, 0.8, 1.2, 1.6] {
            let pose = facing_dock(&cfg, r, deg, 0.0);
            if pose.x_m.abs() > 1.35 || pose.y_m.abs() > 1.35 {
                continue;
            }
            place(&mut w, pose);
            let e = strongest(&w);
            assert!(e > 0.1, "{e} mW/m² at {r} m, {deg}°");
            assert!(e < last, "not falling at {r} m, {deg}°: {e} after {last}");
            last = e;
        }
    }
    // The far corners, facing the dock, still hear it.
    for (x, y) in [(1.3f32, 1.3f32), (1.3, -1.3), (0.0, 1.3)] {
        let dx = cfg.dock.pose.x_m - x;
        let dy = cfg.dock.pose.y_m - y;
        place(&mut w, PlanarPose::new(x, y, dy.atan2(dx).to_degrees()));
        let e = strongest(&w);
        assert!(e > 0.1, "{e} mW/m² at ({x}, {y})");
    }
}

#[test]
fn an_imu_at_rest_reads_gravity_and_a_turning_robot_reads_its_yaw_rate() {
    // Law: an accelerometer measures specific force a − g, so at rest it reads +g
    // upwards; a gyro measures the body's angular velocity.
    let cfg = quiet();
    let g = cfg.physics.gravity_m_s2;
    let mut w = world(cfg, 1);
    place(&mut w, PlanarPose::new(0.5, 0.0, 30.0));
    let _ = w.step(SUBSTEPS_PER_TICK);
    w.sense();
    let (ax, ay, az) = (
        reading(&w, "imu.ax"),
        reading(&w, "imu.ay"),
        reading(&w, "imu.az"),
    );
    let norm = (ax * ax + ay * ay + az * az).sqrt();
    assert!((norm - g).abs() < 0.02, "|f| {norm}");
    // The chassis sits a fraction of a degree off level on its wheels and caster.
    assert!(ax.abs() < 0.1 && ay.abs() < 0.1, "tilt: ax {ax}, ay {ay}");
    drive(&mut w, -0.6, 0.6);
    let _ = w.step(240);
    w.sense();
    let gz = reading(&w, "imu.gz");
    let truth = w.ground_truth().yaw_rate_rad_s;
    assert!(truth > 0.5, "robot should spin left: {truth}");
    assert!((gz - truth).abs() < 0.01, "gz {gz} vs {truth}");
}

#[test]
fn power_monitor_current_reverses_sign_when_charging_and_temperature_rises_at_the_dock() {
    // Law: the monitor's current is positive while the cell discharges and
    // negative while the dock charges it; the dock's warmth raises air
    // temperature near it, falling off with distance.
    let cfg = quiet();
    let mut w = world(cfg.clone(), 1);
    place(&mut w, PlanarPose::new(0.8, 0.0, 0.0));
    assert!(reading(&w, "battery.current") > 0.0);
    let far_temp = reading(&w, "temp");
    let start = common::approach_pose(&cfg, 0.0, 0.0, 0.2);
    place(&mut w, start);
    common::drive_straight(&mut w, 0.2, 5.0, 1.0);
    drive(&mut w, 0.0, 0.0);
    let _ = w.step(240);
    w.sense();
    assert!(w.ground_truth().circuit_closed);
    assert!(
        reading(&w, "battery.current") < 0.0,
        "current while charging {}",
        reading(&w, "battery.current")
    );
    assert!(
        reading(&w, "temp") > far_temp + 1.0,
        "dock warmth: {} vs {far_temp}",
        reading(&w, "temp")
    );
    let v = reading(&w, "battery.voltage");
    assert!((3.0..4.3).contains(&v), "voltage {v}");
}

#[test]
fn the_microphone_hears_the_hum_near_the_dock_and_its_own_motors() {
    // Law: incoherent sources add in power and a point source falls 20·log10(d).
    let cfg = quiet();
    let dock = cfg.dock.pose;
    let mut w = world(cfg, 1);
    place(&mut w, PlanarPose::new(dock.x_m + 0.4, dock.y_m, 180.0));
    let near = reading(&w, "mic");
    place(&mut w, PlanarPose::new(dock.x_m + 2.0, dock.y_m, 180.0));
    let far = reading(&w, "mic");
    assert!(near > far + 3.0, "hum near {near} vs far {far}");
    drive(&mut w, 0.8, 0.8);
    let _ = w.step(SUBSTEPS_PER_TICK * 4);
    w.sense();
    assert!(reading(&w, "mic") > far + 3.0, "motors should be audible");
}

#[test]
fn every_default_channel_is_finite_and_named_once() {
    // Law: readings are physical quantities: finite numbers, one per channel.
    let mut w = world(WorldConfig::default(), 8);
    drive(&mut w, 0.7, 0.4);
    for _ in 0..60 {
        let _ = w.step(SUBSTEPS_PER_TICK);
        let f = w.sense();
        assert!(f.values.iter().all(|v| v.is_finite()), "{:?}", f.values);
    }
    let names: Vec<&str> = w.channels().iter().map(|c| c.name.as_str()).collect();
    let mut unique = names.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), names.len());
    assert_eq!(w.frame().values.len(), names.len());
}
