//! Several robots in one world: they collide, see each other's LEDs and
//! share the one dock, and a world that places one robot is the world of
//! one.

mod common;

use common::{SUBSTEPS_PER_TICK, world};
use emergent_twin::world::config::{Fidelity, RobotPlacement};
use emergent_twin::world::dock_outline::docked_pose;
use emergent_twin::world::{
    ActuatorCommand, ConfigError, GroundTruth, PlanarPose, World, WorldConfig, WorldError,
};

fn placed(robots: &[(&str, PlanarPose)]) -> WorldConfig {
    WorldConfig {
        robots: robots
            .iter()
            .map(|(id, start)| RobotPlacement {
                id: (*id).into(),
                start: *start,
            })
            .collect(),
        ..WorldConfig::default()
    }
}

fn command(w: &mut World, robot: usize, left: f32, right: f32, led: f32) {
    let cmd = ActuatorCommand {
        left_duty: left,
        right_duty: right,
        led_level: led,
    };
    if let Err(e) = w.set_actuators_of(robot, cmd) {
        panic!("actuators of {robot}: {e}");
    }
}

fn truth(w: &World, robot: usize) -> GroundTruth {
    match w.ground_truth_of(robot) {
        Ok(t) => t,
        Err(e) => panic!("truth of {robot}: {e}"),
    }
}

/// Pose facing straight into the dock with the centre `x_m` out along its axis.
fn on_axis(cfg: &WorldConfig, x_m: f32) -> PlanarPose {
    let d = &cfg.dock.pose;
    let yaw = d.yaw_deg.to_radians();
    PlanarPose::new(
        d.x_m + x_m * yaw.cos(),
        d.y_m + x_m * yaw.sin(),
        docked_pose(d).yaw_deg,
    )
}

#[test]
fn a_world_that_places_one_robot_is_the_world_of_one() {
    let start = WorldConfig::default().robot.start;
    let mut alone = world(WorldConfig::default(), 5);
    let mut placed_one = world(placed(&[("solo", start)]), 5);
    for tick in 0..600u32 {
        for w in [&mut alone, &mut placed_one] {
            let turn = if tick % 200 < 100 { 0.3 } else { -0.2 };
            command(w, 0, 0.6, 0.6 - turn, 0.5);
            let _ = w.step(SUBSTEPS_PER_TICK);
            let _ = w.sense();
        }
    }
    assert_eq!(placed_one.robot_ids().collect::<Vec<_>>(), ["solo"]);
    assert_eq!(alone.state_hash(), placed_one.state_hash());
    assert_eq!(alone.frame(), placed_one.frame());
}

#[test]
fn two_robots_driven_head_on_never_overlap_and_each_feels_the_other() {
    let cfg = placed(&[
        ("west", PlanarPose::new(-0.2, 0.7, 0.0)),
        ("east", PlanarPose::new(0.4, 0.7, 180.0)),
    ]);
    let min_gap_m = 2.0 * cfg.robot.chassis_radius_m - 0.004;
    let threshold_n = cfg.robot.bumper.threshold_n;
    let mut w = world(cfg, 3);
    let mut felt = [0.0f32; 2];
    let mut closest_m = f32::INFINITY;
    for _ in 0..(6 * 30) {
        command(&mut w, 0, 0.6, 0.6, 0.0);
        command(&mut w, 1, 0.6, 0.6, 0.0);
        for _ in 0..SUBSTEPS_PER_TICK {
            let _ = w.step(1);
            let (a, b) = (truth(&w, 0), truth(&w, 1));
            let d = (a.pose.x_m - b.pose.x_m).hypot(a.pose.y_m - b.pose.y_m);
            closest_m = closest_m.min(d);
            felt[0] = felt[0].max(a.bumper_force_n);
            felt[1] = felt[1].max(b.bumper_force_n);
        }
    }
    assert!(
        closest_m >= min_gap_m,
        "the shells overlapped: centres {closest_m:.4} m apart"
    );
    assert!(
        felt.iter().all(|f| *f > threshold_n),
        "each bumper feels the other robot: peaks {felt:?} N"
    );
}

#[test]
fn the_dock_seats_one_robot_at_a_time() {
    let base = WorldConfig::default();
    let first = on_axis(&base, 0.3);
    let queued = on_axis(&base, 0.55);
    let mut w = world(placed(&[("first", first), ("queued", queued)]), 11);
    let mut both = 0;
    for _ in 0..(12 * 30) {
        command(&mut w, 0, 0.4, 0.4, 0.0);
        command(&mut w, 1, 0.4, 0.4, 0.0);
        let _ = w.step(SUBSTEPS_PER_TICK);
        if truth(&w, 0).circuit_closed && truth(&w, 1).circuit_closed {
            both += 1;
        }
    }
    let (a, b) = (truth(&w, 0), truth(&w, 1));
    assert_eq!(both, 0, "both robots on the pins for {both} ticks");
    assert!(
        a.circuit_closed && a.charge_current_a > 0.0,
        "the first robot charges: {a:?}"
    );
    assert!(
        !b.circuit_closed && b.charge_current_a == 0.0,
        "the robot behind it does not: {b:?}"
    );
}

#[test]
fn a_robot_sees_the_other_robot_and_its_lit_led() {
    let mut cfg = placed(&[
        ("looker", PlanarPose::new(0.0, 0.7, 0.0)),
        ("shown", PlanarPose::new(0.35, 0.7, 180.0)),
    ]);
    cfg.sensors.noise_enabled = false;
    let mut w = world(cfg.clone(), 2);
    let _ = w.step(SUBSTEPS_PER_TICK);
    let mut light = |led: f32| {
        command(&mut w, 1, 0.0, 0.0, led);
        let _ = w.sense();
        let read = |id: &str| w.reading(id).unwrap_or(f32::NAN);
        (read("light_left") + read("light_right"), read("tof_front"))
    };
    let (dark, tof) = light(0.0);
    let (lit, _) = light(1.0);
    assert!(
        lit > dark,
        "the other robot's LED lights this one: {dark} → {lit} lux"
    );
    let gap_m = 0.35 - 2.0 * cfg.robot.chassis_radius_m;
    assert!(
        tof < gap_m + 0.05,
        "the front range sensor sees the other robot's shell about {gap_m:.2} m away: {tof:.3} m"
    );
}

#[test]
fn several_robots_are_deterministic_and_have_their_own_noise() {
    let cfg = placed(&[
        ("a", PlanarPose::new(0.0, 0.7, 0.0)),
        ("b", PlanarPose::new(0.6, 0.7, 90.0)),
        ("c", PlanarPose::new(1.0, -0.7, 180.0)),
    ]);
    let run = || {
        let mut w = world(cfg.clone(), 9);
        let mut imu = Vec::new();
        for tick in 0..300u32 {
            for r in 0..3 {
                let turn = 0.1 * r as f32;
                command(&mut w, r, 0.5, 0.5 - turn, (tick % 2) as f32);
            }
            let _ = w.step(SUBSTEPS_PER_TICK);
            for r in 0..3 {
                match w.sense_of(r) {
                    Ok(f) => imu.push(f.values.clone()),
                    Err(e) => panic!("{e}"),
                }
            }
        }
        (w.state_hash(), imu)
    };
    let (hash, frames) = run();
    assert_eq!(run(), (hash, frames.clone()));
    // Robots at rest at the start would read alike but for their noise.
    assert_ne!(frames[0], frames[1], "each robot draws its own noise");
}

#[test]
fn a_bad_population_names_the_robots_key() {
    let r = WorldConfig::default().robot.chassis_radius_m;
    let here = PlanarPose::new(0.0, 0.7, 0.0);
    let mut fast = placed(&[("a", here), ("b", PlanarPose::new(0.5, 0.7, 0.0))]);
    fast.physics.fidelity = Fidelity::Fast;
    let crowd: Vec<(String, PlanarPose)> = (0..17)
        .map(|i| {
            let x = -1.2 + 0.17 * (i % 12) as f32;
            let y = if i < 12 { 0.7 } else { -0.7 };
            (format!("r{i}"), PlanarPose::new(x, y, 0.0))
        })
        .collect();
    let crowd: Vec<(&str, PlanarPose)> = crowd.iter().map(|(i, p)| (i.as_str(), *p)).collect();
    let cases = [
        (
            placed(&[("a", here), ("a", PlanarPose::new(0.5, 0.7, 0.0))]),
            "one id",
        ),
        (
            placed(&[("a", here), ("b", PlanarPose::new(r, 0.7, 0.0))]),
            "inside each other",
        ),
        (placed(&[("a b", here)]), "letters, digits"),
        (
            placed(&[("a", PlanarPose::new(1.49, 0.0, 0.0))]),
            "arena walls",
        ),
        (fast, "reference fidelity"),
        (placed(&crowd), "at most 16"),
    ];
    for (cfg, why) in cases {
        match World::new(cfg, 1) {
            Err(WorldError::Config(ConfigError::Invalid { key, reason })) => {
                assert_eq!(key, "robots", "{why}");
                assert!(reason.contains(why), "{why}: {reason}");
            }
            other => panic!("{why}: {other:?}"),
        }
    }
}

#[test]
fn a_robot_past_the_last_is_an_error_not_a_panic() {
    let mut w = world(WorldConfig::default(), 1);
    let unknown = |e| matches!(e, WorldError::UnknownRobot { robot: 1, count: 1 });
    assert!(w.ground_truth_of(1).is_err_and(unknown));
    assert!(w.sense_of(1).err().is_some_and(unknown));
    assert!(
        w.set_actuators_of(1, ActuatorCommand::default())
            .is_err_and(unknown)
    );
    assert!(
        w.teleport_robot_of(1, PlanarPose::default())
            .is_err_and(unknown)
    );
    assert!(w.set_soc_of(1, 0.5).is_err_and(unknown));
}

#[test]
fn a_drawn_population_starts_on_free_floor_the_same_for_the_same_seed() {
    let cfg = WorldConfig {
        population: 8,
        ..WorldConfig::default()
    };
    let r = cfg.robot.chassis_radius_m;
    let starts = |seed| match cfg.placements(seed) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    let (a, b) = (starts(4), starts(5));
    assert_eq!(a, starts(4), "the same seed, the same starts");
    assert_ne!(a, b, "another seed, other starts");
    let ids: Vec<&str> = a.iter().map(|p| p.id.as_str()).collect();
    assert_eq!(ids, ["r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8"]);
    assert_eq!(
        a[0].start, cfg.robot.start,
        "the first where the only robot would be"
    );
    for (i, p) in a.iter().enumerate() {
        for q in &a[..i] {
            let d = (p.start.x_m - q.start.x_m).hypot(p.start.y_m - q.start.y_m);
            assert!(d > 2.0 * r, "{} and {} overlap ({d:.3} m)", p.id, q.id);
        }
        for o in &cfg.arena.obstacles {
            let d = (p.start.x_m - o.pose.x_m).hypot(p.start.y_m - o.pose.y_m);
            assert!(d > r + 0.1, "{} on obstacle {} ({d:.3} m)", p.id, o.id);
        }
        let d = (p.start.x_m - cfg.dock.pose.x_m).hypot(p.start.y_m - cfg.dock.pose.y_m);
        assert!(d > r, "{} in the dock", p.id);
    }
    // The drawn population is the world's, and settles without a collision.
    let mut w = world(cfg.clone(), 4);
    assert_eq!(w.robot_count(), 8);
    let _ = w.step(SUBSTEPS_PER_TICK * 10);
    for k in 0..8 {
        let t = truth(&w, k);
        assert!(
            t.bumper_force_n < 0.5,
            "robot {k} starts pressed on something: {t:?}"
        );
    }
}

#[test]
fn a_population_of_one_is_the_world_of_one_and_a_full_room_is_an_error() {
    let one = WorldConfig {
        population: 1,
        ..WorldConfig::default()
    };
    let (mut a, mut b) = (world(WorldConfig::default(), 6), world(one, 6));
    for w in [&mut a, &mut b] {
        command(w, 0, 0.5, 0.4, 1.0);
        let _ = w.step(SUBSTEPS_PER_TICK * 60);
        let _ = w.sense();
    }
    assert_eq!(a.state_hash(), b.state_hash());

    let mut crowded = WorldConfig {
        population: 16,
        ..WorldConfig::default()
    };
    crowded.arena.size_x_m = 0.8;
    crowded.arena.size_y_m = 0.8;
    crowded.dock.pose = PlanarPose::new(-0.2, 0.0, 0.0);
    crowded.robot.start = PlanarPose::new(0.25, 0.0, 180.0);
    crowded.arena.obstacles.clear();
    crowded.arena.lights.clear();
    let both = WorldConfig {
        population: 2,
        ..placed(&[("a", PlanarPose::new(0.0, 0.7, 0.0))])
    };
    for (cfg, why) in [(crowded, "no free floor"), (both, "leave it out")] {
        match World::new(cfg, 1) {
            Err(WorldError::Config(ConfigError::Invalid { key, reason })) => {
                assert_eq!(key, "population", "{why}");
                assert!(reason.contains(why), "{why}: {reason}");
            }
            other => panic!("{why}: {other:?}"),
        }
    }
}
