//! Dock mechanics and electrical contact, driven by a scripted test driver.

mod common;

use common::{SUBSTEPS_PER_TICK, approach_pose, config_at, drive, drive_straight, world};
use emergent_station::StationState;
use emergent_twin::world::config::{Fidelity, ObstacleConfig, ObstacleShape};
use emergent_twin::world::dock_outline::docked_pose;
use emergent_twin::world::{GroundTruth, PlanarPose, WorldConfig};

/// The default world at each fidelity: the fast model must keep the dock's
/// mechanics (README, "Fidelity").
fn configs() -> [WorldConfig; 2] {
    [Fidelity::Reference, Fidelity::Fast].map(config_at)
}

/// Pose of a robot facing straight into the dock with its centre at `x_m` along
/// the dock axis (0 = fully docked), `y_m` across it.
fn on_axis(cfg: &WorldConfig, x_m: f32, y_m: f32) -> PlanarPose {
    let d = &cfg.dock.pose;
    let yaw = d.yaw_deg.to_radians();
    PlanarPose::new(
        d.x_m + x_m * yaw.cos() - y_m * yaw.sin(),
        d.y_m + x_m * yaw.sin() + y_m * yaw.cos(),
        docked_pose(d).yaw_deg,
    )
}

#[test]
fn a_robot_driven_into_the_mouth_off_axis_and_off_centre_ends_on_both_pins() {
    // Law: a wall's normal force on a round chassis acts through its centre; with
    // the wheel axle behind the centre it yaws the robot to follow the wall, so
    // the funnel turns any heading within ±20° into the throat, and the V-back's
    // two normals balance only on the dock axis, centring the body onto the pins.
    let mut failures = Vec::new();
    // Offsets reach the mouth's half-width less the chassis radius: the whole
    // body enters the mouth.
    let starts = [-0.15f32, -0.08, 0.0, 0.08, 0.15]
        .into_iter()
        .flat_map(|o| [-20.0f32, -10.0, 0.0, 10.0, 20.0].map(|a| (o, a)));
    for (offset_m, angle_deg) in starts {
        for cfg in configs() {
            let fidelity = cfg.physics.fidelity;
            let start = approach_pose(&cfg, offset_m, angle_deg, 0.3);
            let mut w = world(cfg, 7);
            if let Err(e) = w.teleport_robot(start) {
                panic!("{e}");
            }
            let _ = w.step(SUBSTEPS_PER_TICK * 3);
            let t = drive_straight(&mut w, 0.2, 8.0, 1.0);
            let ok = t.circuit_closed && t.pins.iter().all(|p| p.electrical);
            if !ok {
                failures.push(format!(
                    "{fidelity:?}: offset {offset_m} m, angle {angle_deg}°: at {:?} yaw {:.1}°, pins {:?}",
                    t.dock_frame_position_m, t.dock_relative_yaw_deg, t.pins
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "did not dock:\n{}",
        failures.join("\n")
    );
}

#[test]
fn a_docked_robot_stays_on_the_pins_when_its_motors_stop() {
    // Law: static equilibrium: the pins' and soft stop's spring forces are below
    // what the gearbox's dry friction holds at the wheels, so a parked robot does
    // not roll back off the contacts.
    for cfg in configs() {
        let start = approach_pose(&cfg, 0.05, 10.0, 0.3);
        let mut w = world(cfg, 3);
        if let Err(e) = w.teleport_robot(start) {
            panic!("{e}");
        }
        drive_straight(&mut w, 0.2, 6.0, 1.0);
        drive(&mut w, 0.0, 0.0);
        let _ = w.step(240 * 3);
        let t = w.ground_truth();
        assert!(t.circuit_closed, "lost contact at rest: {:?}", t.pins);
        // It climbed the ramp: its body stands on the raised pocket floor.
        let cfg = WorldConfig::default();
        let level = cfg.robot.ground_clearance_m + 0.5 * cfg.robot.chassis_height_m;
        assert!(
            t.height_m > level + 0.8 * cfg.dock.ramp_height_m,
            "height {} vs level {level}",
            t.height_m
        );
    }
}

/// The default pins' working force band, newtons.
fn working_band_n() -> std::ops::RangeInclusive<f32> {
    let pins = WorldConfig::default().dock.pins;
    pins.preload_n + pins.stiffness_n_per_m * pins.min_contact_compression_m
        ..=pins.preload_n + pins.stiffness_n_per_m * pins.travel_m
}

/// Whether the robot is on the pins as a seat must hold it: the circuit
/// closed and both pins in their working force `band_n`.
fn seated(t: &GroundTruth, band_n: &std::ops::RangeInclusive<f32>) -> bool {
    t.circuit_closed && t.pins.iter().all(|p| band_n.contains(&p.force_n))
}

#[test]
fn a_seated_robot_with_its_motors_off_stays_on_the_pins_for_ten_minutes_and_charges() {
    // Law: static equilibrium in a potential well: at the seat the magnet's pull
    // on the striker (1.6 N) exceeds the pins' and soft stop's push (≈ 1 N), so
    // the net force presses the shell into the V-back; any creep outward meets a
    // net inward force, because the pull falls off more slowly than the springs
    // unload over their stroke. The pull depends on position alone, so the seat
    // holds the same at 120 Hz as at 240 Hz. Seated by hand (as a caretaker does)
    // or driven in off-axis and stopped with a yaw, the robot rests there with
    // the circuit closed and both pins in their working force band, and feeds.
    let band_n = working_band_n();
    let runs = configs().into_iter().flat_map(|cfg| {
        let lowest = cfg.physics.fidelity.min_seated_physics_hz();
        [
            (240.0f32, "by hand"),
            (120.0, "by hand"),
            (lowest, "by hand"),
            (240.0, "driven"),
        ]
        .map(|(hz, how)| (cfg.clone(), hz, how))
    });
    for (mut cfg, hz, how) in runs {
        cfg.physics.physics_hz = hz;
        let how = format!("{how} ({:?})", cfg.physics.fidelity);
        let mut w = world(cfg.clone(), 11);
        if how.starts_with("by hand") {
            if let Err(e) = w.teleport_robot(on_axis(&cfg, 0.0, 0.0)) {
                panic!("{e}");
            }
        } else {
            if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.09, 15.0, 0.3)) {
                panic!("{e}");
            }
            drive_straight(&mut w, 0.2, 6.0, 1.0);
        }
        if let Err(e) = w.set_soc(0.5) {
            panic!("{e}");
        }
        drive(&mut w, 0.0, 0.0);
        let start = w.ground_truth();
        let substeps = (hz * 600.0) as u32;
        for i in 0..substeps {
            let _ = w.step(1);
            let t = w.ground_truth();
            assert!(
                seated(&t, &band_n),
                "{how} at {hz} Hz: contact lost after {:.2} s at {:?} yaw {:.1}°: {:?}",
                (i + 1) as f32 / hz,
                t.dock_frame_position_m,
                t.dock_relative_yaw_deg,
                t.pins
            );
        }
        let end = w.ground_truth();
        assert_eq!(
            end.station,
            Some(StationState::Charging),
            "{how} at {hz} Hz"
        );
        assert!(
            end.soc > start.soc + 0.03,
            "{how} at {hz} Hz: SoC {} → {} in 10 min",
            start.soc,
            end.soc
        );
    }
}

#[test]
fn a_robot_picked_up_from_against_an_obstacle_and_seated_by_hand_stays_on_the_pins() {
    // Law: a caretaker's robot is at rest where it is put; where it was
    // before, and what it touched there, no longer pushes it.
    let band_n = working_band_n();
    for cfg in configs() {
        let fidelity = cfg.physics.fidelity;
        let mut w = world(cfg.clone(), 5);
        let pail = ObstacleConfig {
            id: "pail".into(),
            shape: ObstacleShape::Cylinder {
                radius_m: 0.12,
                height_m: 0.3,
            },
            pose: PlanarPose::new(0.8, 0.3, 0.0),
            friction: 0.5,
        };
        if let Err(e) = w.add_obstacle(pail) {
            panic!("{e}");
        }
        if let Err(e) = w.teleport_robot(PlanarPose::new(0.4, 0.3, 0.0)) {
            panic!("{e}");
        }
        // Pressed into the pail at full duty, then dark.
        drive(&mut w, 1.0, 1.0);
        let _ = w.step(240 * 3);
        assert!(
            w.ground_truth().bumper_force_n > 2.0,
            "{fidelity:?}: against the pail"
        );
        drive(&mut w, 0.0, 0.0);
        if let Err(e) = w.teleport_robot(on_axis(&cfg, 0.0, 0.0)) {
            panic!("{e}");
        }
        for i in 0..240 * 60 {
            let _ = w.step(1);
            let t = w.ground_truth();
            assert!(
                seated(&t, &band_n),
                "{fidelity:?}: contact lost after {:.3} s at {:?} yaw {:.1}°: {:?}",
                (i + 1) as f32 / 240.0,
                t.dock_frame_position_m,
                t.dock_relative_yaw_deg,
                t.pins
            );
        }
    }
}

#[test]
fn below_its_lowest_seated_rate_a_seated_robot_loses_the_pins() {
    // The other side of `min_seated_physics_hz`, which `rig check` enforces:
    // 20 Hz lower, the spring and magnet forces over one long substep
    // overshoot, and the seat does not hold even a tenth of a second.
    let band_n = working_band_n();
    for mut cfg in configs() {
        let hz = cfg.physics.fidelity.min_seated_physics_hz() - 20.0;
        cfg.physics.physics_hz = hz;
        let mut w = world(cfg.clone(), 11);
        if let Err(e) = w.teleport_robot(on_axis(&cfg, 0.0, 0.0)) {
            panic!("{e}");
        }
        drive(&mut w, 0.0, 0.0);
        let held = (0..(hz * 0.1).ceil() as u32).all(|_| {
            let _ = w.step(1);
            seated(&w.ground_truth(), &band_n)
        });
        assert!(!held, "{:?} at {hz} Hz held the seat", cfg.physics.fidelity);
    }
}

#[test]
fn a_docked_robot_that_reverses_both_motors_leaves_the_dock() {
    // Law: the magnet's pull falls with the inverse square of the gap, so once
    // the wheels' reverse traction plus the springs' push exceed the pull at the
    // seat, the net force outward only grows as the robot backs off: a modest
    // reverse duty breaks contact within seconds and carries the body out of
    // the mouth, with nothing left pulling it back.
    for cfg in configs() {
        let mut w = world(cfg.clone(), 12);
        if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.0, 0.0, 0.2)) {
            panic!("{e}");
        }
        let t = drive_straight(&mut w, 0.2, 5.0, 1.0);
        assert!(t.circuit_closed, "did not dock: {:?}", t.pins);
        drive(&mut w, 0.0, 0.0);
        let _ = w.step(240);
        assert!(w.ground_truth().circuit_closed, "lost contact at rest");
        drive(&mut w, -0.4, -0.4);
        let mut broke_s = None;
        for i in 0..240 * 10 {
            let _ = w.step(1);
            if broke_s.is_none() && !w.ground_truth().circuit_closed {
                broke_s = Some((i + 1) as f32 / 240.0);
            }
        }
        let Some(broke_s) = broke_s else {
            panic!("still on the pins after 10 s of reverse");
        };
        assert!(broke_s < 3.0, "contact broke only after {broke_s:.2} s");
        let mouth_x_m = cfg.dock_outline().mouth_x_m;
        let t = w.ground_truth();
        assert!(
            t.dock_frame_position_m[0] > mouth_x_m + cfg.robot.chassis_radius_m,
            "ended at {:?}, mouth at {mouth_x_m:.3} m",
            t.dock_frame_position_m
        );
        assert!(!t.circuit_closed && t.pins.iter().all(|p| !p.touching));
        eprintln!(
            "reverse at 40 % duty: contact broke after {broke_s:.2} s; after 10 s the centre is {:.2} m out (mouth at {mouth_x_m:.2} m)",
            t.dock_frame_position_m[0]
        );
    }
}

#[test]
fn a_gentle_push_centres_an_off_centre_robot_in_the_pocket() {
    // Law: in a V-back the two wall normals pass through a round chassis' centre;
    // their lateral components cancel only on the bisector, so a forward push
    // slides the body onto the dock axis.
    for cfg in configs() {
        for (y_m, yaw_deg) in [(0.012f32, 0.0f32), (-0.012, 8.0), (0.008, -8.0)] {
            let mut w = world(cfg.clone(), 4);
            let mut pose = on_axis(&cfg, 0.05, y_m);
            pose.yaw_deg += yaw_deg;
            if let Err(e) = w.teleport_robot(pose) {
                panic!("{e}");
            }
            drive(&mut w, 0.5, 0.5);
            let _ = w.step(240 * 3);
            let t = w.ground_truth();
            assert!(
                t.dock_frame_position_m[1].abs() < 0.002,
                "not centred from y={y_m}: {:?}",
                t.dock_frame_position_m
            );
            assert!(
                t.circuit_closed,
                "no contact from y={y_m}, yaw {yaw_deg}: {:?}",
                t.pins
            );
        }
    }
}

#[test]
fn pins_touch_only_with_compression_and_conduct_only_beyond_the_minimum() {
    // Law: a pogo pin is a spring along its stroke: contact exists only where the
    // shell has pushed the tip back (compression > 0), the force is
    // preload + k·compression, and the contact is electrical only from the
    // minimum compression on.
    let cfg = WorldConfig::default();
    let pin = cfg.dock.pins.clone();
    let mut w = world(cfg.clone(), 1);
    let mut saw_touch = false;
    let mut saw_electrical = false;
    let mut saw_free = false;
    // Sweep the robot from 8 mm out to fully docked, one substep at each place.
    for i in 0..=40 {
        let x = 0.008 - 0.0002 * i as f32;
        if let Err(e) = w.teleport_robot(on_axis(&cfg, x, 0.0)) {
            panic!("{e}");
        }
        let _ = w.step(1);
        let t = w.ground_truth();
        for p in &t.pins {
            assert_eq!(
                p.touching,
                p.compression_m > 0.0,
                "touching without compression at x={x}: {p:?}"
            );
            if p.electrical {
                assert!(
                    p.compression_m >= pin.min_contact_compression_m,
                    "electrical below minimum: {p:?}"
                );
                assert!(p.resistance_ohm.is_finite() && p.resistance_ohm > 0.0);
            }
            if p.touching {
                let elastic = pin.preload_n + pin.stiffness_n_per_m * p.compression_m;
                assert!(p.force_n >= 0.0);
                assert!(
                    (p.force_n - elastic).abs() < 0.05 + pin.damping_n_s_per_m * 0.3,
                    "force {p:?} vs {elastic}"
                );
            } else {
                assert_eq!(p.force_n, 0.0);
                assert!(!p.electrical);
            }
            saw_touch |= p.touching;
            saw_electrical |= p.electrical;
            saw_free |= !p.touching;
        }
        if !t.circuit_closed {
            assert_eq!(
                t.charge_current_a, 0.0,
                "charging current without contact at x={x}"
            );
        }
    }
    assert!(saw_touch && saw_electrical && saw_free);
}

#[test]
fn contact_resistance_falls_as_the_pins_compress() {
    // Law: a harder-pressed contact has a larger real contact area, so its
    // resistance R = R_min + (R_max − R_min)·c_min/c falls with compression c.
    let cfg = WorldConfig::default();
    let mut w = world(cfg.clone(), 1);
    let mut last: Option<(f32, f32)> = None;
    for x in [0.0012f32, 0.0008, 0.0004, 0.0] {
        if let Err(e) = w.teleport_robot(on_axis(&cfg, x, 0.0)) {
            panic!("{e}");
        }
        let _ = w.step(1);
        let t = w.ground_truth();
        let p = t.pins[0];
        assert!(p.electrical, "not electrical at x={x}: {p:?}");
        if let Some((c, r)) = last {
            assert!(
                p.compression_m > c,
                "compression should grow as the robot moves in"
            );
            assert!(
                p.resistance_ohm < r,
                "resistance should fall: {} then {}",
                r,
                p.resistance_ohm
            );
        }
        last = Some((p.compression_m, p.resistance_ohm));
    }
}

#[test]
fn charging_current_flows_only_while_the_pins_make_contact() {
    // Law: the charger's current closes through the pins: with the circuit open
    // no current flows whatever the station does; with it closed the station
    // detects the cell and drives a positive current into it.
    let cfg = WorldConfig::default();
    let far = PlanarPose::new(0.8, 0.0, 0.0);
    let mut w = world(cfg.clone(), 5);
    if let Err(e) = w.teleport_robot(far) {
        panic!("{e}");
    }
    for _ in 0..60 {
        let _ = w.step(SUBSTEPS_PER_TICK);
        let t = w.ground_truth();
        assert!(!t.circuit_closed);
        assert_eq!(t.charge_current_a, 0.0);
    }
    if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.0, 0.0, 0.2)) {
        panic!("{e}");
    }
    drive_straight(&mut w, 0.2, 5.0, 1.0);
    // Stop pushing: stalled motors would draw more than the charger gives.
    drive(&mut w, 0.0, 0.0);
    let _ = w.step(SUBSTEPS_PER_TICK * 3);
    let t = w.ground_truth();
    assert!(t.circuit_closed, "did not dock: {:?}", t.pins);
    assert_eq!(t.station, Some(StationState::Charging));
    assert!(
        t.charge_current_a > 0.1,
        "charge current {}",
        t.charge_current_a
    );
    assert!(
        t.battery_current_a < 0.0,
        "the cell should be charging: {}",
        t.battery_current_a
    );

    // Pulled off the dock: contact opens and the current stops at once.
    if let Err(e) = w.teleport_robot(far) {
        panic!("{e}");
    }
    drive(&mut w, 0.0, 0.0);
    let _ = w.step(1);
    let t = w.ground_truth();
    assert!(!t.circuit_closed);
    assert_eq!(t.charge_current_a, 0.0);
}

#[test]
fn cutting_station_power_stops_charging_and_blocking_the_dock_prevents_contact() {
    // Law: no mains, no source: the pins may touch but carry no current; a box
    // across the pocket entrance stops the robot before its nose reaches the pins.
    let cfg = WorldConfig::default();
    let mut w = world(cfg.clone(), 9);
    if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.0, 0.0, 0.2)) {
        panic!("{e}");
    }
    let t = drive_straight(&mut w, 0.2, 5.0, 1.0);
    assert!(t.charge_current_a > 0.1);
    w.set_station_power(false);
    let _ = w.step(SUBSTEPS_PER_TICK * 3);
    let t = w.ground_truth();
    assert!(t.circuit_closed);
    assert_eq!(t.station, None);
    assert_eq!(t.charge_current_a, 0.0);

    let mut w = world(cfg.clone(), 9);
    w.block_dock(true);
    if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.0, 0.0, 0.2)) {
        panic!("{e}");
    }
    let t = drive_straight(&mut w, 0.2, 5.0, 1.0);
    assert!(
        t.pins.iter().all(|p| !p.touching),
        "blocked dock still touched: {:?}",
        t.pins
    );
}

#[test]
fn a_gentle_push_into_the_dock_is_not_a_bump_but_driving_into_a_wall_is() {
    // Law: the bumper is a switch closing above a force threshold; resting on the
    // pins and soft stop loads the nose below it, while a stalled full-duty push
    // against a wall loads it above.
    let cfg = WorldConfig::default();
    let mut w = world(cfg.clone(), 2);
    if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.0, 0.0, 0.2)) {
        panic!("{e}");
    }
    let t = drive_straight(&mut w, 0.2, 5.0, 1.0);
    assert!(t.circuit_closed);
    // Ease off to a gentle push and let the switch settle.
    drive(&mut w, 0.2, 0.2);
    let _ = w.step(60);
    w.sense();
    let _ = w.step(SUBSTEPS_PER_TICK);
    assert_eq!(w.sense().values.len(), w.channels().len());
    assert_eq!(
        w.reading("bumper"),
        Some(0.0),
        "gentle push read as a bump: {:?}",
        w.ground_truth().bumper_force_n
    );

    let mut w = world(cfg, 2);
    if let Err(e) = w.teleport_robot(PlanarPose::new(1.2, 0.0, 0.0)) {
        panic!("{e}");
    }
    drive(&mut w, 1.0, 1.0);
    let _ = w.step(240 * 3);
    w.sense();
    let _ = w.step(SUBSTEPS_PER_TICK);
    w.sense();
    assert_eq!(
        w.reading("bumper"),
        Some(1.0),
        "wall push not a bump: {}",
        w.ground_truth().bumper_force_n
    );
}

#[test]
fn a_dock_placed_anywhere_in_the_room_behaves_the_same() {
    // Law: the dock's mechanics are invariant under a rigid motion of the dock:
    // only its frame moves, so a mirrored approach in a rotated dock still docks.
    let mut cfg = WorldConfig::default();
    cfg.arena.obstacles.clear();
    cfg.dock.pose = PlanarPose::new(0.4, -0.75, 90.0);
    for (offset_m, angle_deg) in [(0.1f32, -20.0f32), (-0.1, 20.0)] {
        let start = approach_pose(&cfg, offset_m, angle_deg, 0.25);
        let mut w = world(cfg.clone(), 6);
        if let Err(e) = w.teleport_robot(start) {
            panic!("{e}");
        }
        let t = drive_straight(&mut w, 0.2, 8.0, 1.0);
        assert!(
            t.circuit_closed,
            "rotated dock, offset {offset_m}, angle {angle_deg}: {:?} {:?}",
            t.dock_frame_position_m, t.pins
        );
    }
}
