//! The power train inside the world: drain, brownout, recovery on the dock.

mod common;

use common::{SUBSTEPS_PER_TICK, approach_pose, drive, drive_straight, world};
use emergent_twin::world::{PlanarPose, WorldConfig};

#[test]
fn driving_drains_the_cell_faster_than_idling() {
    // Law: charge conservation: dQ = −I·dt, and the motors add their current to
    // the logic's.
    let mut idle = world(WorldConfig::default(), 1);
    let mut busy = world(WorldConfig::default(), 1);
    drive(&mut busy, -0.8, 0.8);
    for w in [&mut idle, &mut busy] {
        let _ = w.step(240 * 10);
    }
    let (a, b) = (idle.ground_truth(), busy.ground_truth());
    assert!(b.soc < a.soc, "busy soc {} vs idle {}", b.soc, a.soc);
    assert!(b.battery_current_a > a.battery_current_a);
    assert!(a.soc < 0.8, "idle logic should drain too");
}

#[test]
fn a_flat_cell_browns_out_the_robot_and_its_motors_coast() {
    // Law: under load the terminal voltage v = ocv − i·r falls below the
    // brownout threshold on a flat cell; a dead MCU leaves the bridge off, so the
    // wheels get no torque and the robot rolls to a stop.
    // A tiny cell so the run is short: it empties within seconds at full duty.
    let mut cfg = WorldConfig::default();
    cfg.power.capacity_ah = 0.003;
    cfg.power.initial_soc = 0.15;
    let mut w = world(cfg, 1);
    assert!(w.ground_truth().rail_on);
    // Circle in open floor, away from the dock (which would charge it).
    drive(&mut w, 1.0, 0.7);
    let mut brownouts = 0;
    for _ in 0..(30 * 20) {
        brownouts += w.step(SUBSTEPS_PER_TICK).brownouts;
        if brownouts > 0 {
            break;
        }
    }
    let t = w.ground_truth();
    assert_eq!(
        brownouts, 1,
        "no brownout: v = {}, soc = {}",
        t.battery_v, t.soc
    );
    assert_eq!(t.brownouts, 1);
    assert!(!t.rail_on);
    let _ = w.step(240);
    let t = w.ground_truth();
    assert!(
        t.forward_speed_m_s.abs() < 0.01,
        "a browned-out robot keeps driving: {}",
        t.forward_speed_m_s
    );
    assert_eq!(t.battery_current_a, 0.0);
}

#[test]
fn a_browned_out_robot_pushed_onto_the_dock_is_charged_and_boots() {
    // Law: the dock recognises the cell by the voltage it presents, charges it
    // through the pins, and the rail comes back once the terminal voltage passes
    // the recovery threshold.
    let cfg = WorldConfig::default();
    let mut w = world(cfg.clone(), 2);
    if let Err(e) = w.teleport_robot(approach_pose(&cfg, 0.0, 0.0, 0.2)) {
        panic!("{e}");
    }
    drive_straight(&mut w, 0.2, 5.0, 1.0);
    drive(&mut w, 0.0, 0.0);
    if let Err(e) = w.set_soc(0.05) {
        panic!("{e}");
    }
    let t = w.ground_truth();
    assert!(t.circuit_closed);
    let mut recovered = t.rail_on;
    for _ in 0..(30 * 120) {
        recovered |= w.step(SUBSTEPS_PER_TICK).recoveries > 0;
        if recovered {
            break;
        }
    }
    let t = w.ground_truth();
    assert!(
        recovered && t.rail_on,
        "did not boot: v {} soc {} station {:?}",
        t.battery_v,
        t.soc,
        t.station
    );
    assert!(t.charge_current_a > 0.0);
}

#[test]
fn windows_go_dark_at_night() {
    // Law: daylight through a window follows the sun: zero between sunset and sunrise.
    let mut cfg = WorldConfig::default();
    cfg.arena.day.day_length_s = 240.0;
    cfg.arena.day.start_hour = 12.0;
    cfg.arena.lights.retain(|l| l.id == "window");
    cfg.arena.diffuse_light_lux = 0.0;
    cfg.dock.lures.led_intensity_cd = 0.0;
    cfg.sensors.noise_enabled = false;
    let mut w = world(cfg, 1);
    if let Err(e) = w.teleport_robot(PlanarPose::new(0.0, 0.3, 90.0)) {
        panic!("{e}");
    }
    let _ = w.step(SUBSTEPS_PER_TICK);
    w.sense();
    let noon = w.reading("light_left").unwrap_or(0.0) + w.reading("light_right").unwrap_or(0.0);
    // Half a 240 s day later it is midnight.
    let _ = w.step(240 * 120);
    w.sense();
    let midnight = w.reading("light_left").unwrap_or(1.0) + w.reading("light_right").unwrap_or(1.0);
    assert!(noon > 10.0, "noon {noon}");
    assert_eq!(midnight, 0.0);
}
