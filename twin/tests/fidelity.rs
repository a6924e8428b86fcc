//! The fast fidelity against the reference at the same commit: what a dock
//! designer or a long life reads off the twin must not move with the model.
//! The capture envelope's comparison is in the rig's tests (it needs the
//! envelope runner); the README's "Fidelity" table has the full grids.

mod common;

use common::{config_at, drive, drive_straight, world};
use emergent_twin::world::config::Fidelity;
use emergent_twin::world::dock_outline::docked_pose;
use emergent_twin::world::{PlanarPose, World};

/// Relative difference of `fast` from `reference`.
fn off_by(fast: f64, reference: f64) -> f64 {
    (fast - reference).abs() / reference.abs()
}

/// Joules drawn from the cell per metre driven straight across open floor at
/// `speed_m_s` by the scripted driver.
fn energy_per_metre(fidelity: Fidelity, speed_m_s: f32) -> f64 {
    let cfg = config_at(fidelity);
    let mut w = world(cfg, 5);
    // The room's centre, heading for its far wall: 20 s at 0.2 m/s stays clear.
    if let Err(e) = w.teleport_robot(PlanarPose::new(-0.4, 0.0, 0.0)) {
        panic!("{e}");
    }
    let start = w.ground_truth();
    let mut joules = 0.0f64;
    let mut metres = 0.0f64;
    let mut last = start.pose;
    let dt = f64::from(w.substep_s());
    let driver = emergent_twin::world::scripted::StraightDriver {
        speed_m_s,
        max_duty: 1.0,
    };
    let drove = driver.drive(&mut w, 8.0, |t| {
        joules += f64::from(t.battery_v) * f64::from(t.battery_current_a) * dt;
        metres += f64::from((t.pose.x_m - last.x_m).hypot(t.pose.y_m - last.y_m));
        last = t.pose;
        core::ops::ControlFlow::Continue(())
    });
    if let Err(e) = drove {
        panic!("{e}");
    }
    assert!(
        metres > 0.5 * f64::from(speed_m_s) * 8.0,
        "{fidelity:?} drove only {metres} m"
    );
    joules / metres
}

#[test]
fn energy_per_metre_driven_is_the_same_at_both_fidelities() {
    for speed_m_s in [0.1f32, 0.2, 0.3] {
        let reference = energy_per_metre(Fidelity::Reference, speed_m_s);
        let fast = energy_per_metre(Fidelity::Fast, speed_m_s);
        eprintln!("{speed_m_s} m/s: reference {reference:.3} J/m, fast {fast:.3} J/m");
        assert!(
            off_by(fast, reference) < 0.05,
            "at {speed_m_s} m/s: reference {reference:.3} J/m, fast {fast:.3} J/m"
        );
    }
}

/// Seconds of charging current and the charge gained over `minutes` by a
/// robot seated by hand with its motors off.
fn charging(fidelity: Fidelity, minutes: f32) -> (f64, f64) {
    let cfg = config_at(fidelity);
    let seat = docked_pose(&cfg.dock.pose);
    let mut w: World = world(cfg, 9);
    if let Err(e) = w.teleport_robot(seat) {
        panic!("{e}");
    }
    if let Err(e) = w.set_soc(0.3) {
        panic!("{e}");
    }
    drive(&mut w, 0.0, 0.0);
    let start = w.ground_truth().soc;
    let substeps = (minutes * 60.0 / w.substep_s()) as u32;
    let mut charging_s = 0.0f64;
    for _ in 0..substeps {
        let _ = w.step(1);
        if w.ground_truth().charge_current_a > 0.0 {
            charging_s += f64::from(w.substep_s());
        }
    }
    (charging_s, f64::from(w.ground_truth().soc - start))
}

#[test]
fn a_seated_robot_charges_the_same_at_both_fidelities() {
    let (ref_s, ref_gain) = charging(Fidelity::Reference, 10.0);
    let (fast_s, fast_gain) = charging(Fidelity::Fast, 10.0);
    eprintln!(
        "10 min seated: reference {ref_s:.1} s charging, +{ref_gain:.4} SoC; fast {fast_s:.1} s, +{fast_gain:.4} SoC"
    );
    assert!(
        ref_s > 500.0,
        "the reference charged only {ref_s:.0} s of 600"
    );
    assert!(
        off_by(fast_s, ref_s) < 0.05 && off_by(fast_gain, ref_gain) < 0.05,
        "charging: reference {ref_s:.0} s, +{ref_gain:.4} SoC; fast {fast_s:.0} s, +{fast_gain:.4} SoC"
    );
}

#[test]
fn a_robot_driven_into_the_dock_seats_the_same_at_both_fidelities() {
    // Same start, same driver: both end on the pins with the same circuit.
    for fidelity in [Fidelity::Reference, Fidelity::Fast] {
        let cfg = config_at(fidelity);
        let start = common::approach_pose(&cfg, 0.0, 0.0, 0.3);
        let mut w = world(cfg, 2);
        if let Err(e) = w.teleport_robot(start) {
            panic!("{e}");
        }
        let t = drive_straight(&mut w, 0.2, 8.0, 1.0);
        assert!(
            t.circuit_closed && t.dock_frame_position_m[0].abs() < 0.002,
            "{fidelity:?}: ended at {:?}, pins {:?}",
            t.dock_frame_position_m,
            t.pins
        );
    }
}
