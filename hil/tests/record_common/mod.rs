//! A synthetic run for the recording tests: a robot circling the arena,
//! docking in given tick ranges, with a brownout, a rescue and collisions.

#![allow(dead_code)]

use std::path::PathBuf;

use emergent_hil::record::RunMeta;
use emergent_hil::record::scene::Scene;
use emergent_hil::signals::{Event, EventKind, StationState, TickRecord, Truth};
use emergent_twin::world::config::WorldConfig;

pub const TICK_HZ: u32 = 20;

/// The synthetic run's scene: the default world, nothing perturbed.
pub fn scene() -> Scene {
    Scene::new(&WorldConfig::default(), &[], TICK_HZ)
}

/// Metadata of the synthetic run.
pub fn meta() -> RunMeta {
    RunMeta {
        scenario_toml: "name = \"synthetic\"\nseed = 7\n[run]\nticks = 400 # <&>\n".into(),
        scenario_name: "synthetic".into(),
        seed: 7,
        tick_hz: TICK_HZ,
        physics_hz: 240,
        fingerprint: 0xdead_beef,
        sensor_names: vec!["battery_mv".into(), "range_mm".into(), "light".into()],
        actuator_names: vec!["motor_left".into(), "motor_right".into()],
        initial_life: Some(vec![1, 2, 3, 0, 255]),
    }
}

/// Tick `i` of a run with dock contact during `docked` tick ranges and the
/// firmware unpowered during `off`.
pub fn record(i: u32, docked: &[std::ops::Range<u32>], off: &std::ops::Range<u32>) -> TickRecord {
    let contact = docked.iter().any(|r| r.contains(&i));
    let powered = !off.contains(&i);
    let a = i as f32 * 0.01;
    let phase = (i as f32 * 0.003).sin();
    TickRecord {
        tick: i,
        sim_s: f64::from(i) / f64::from(TICK_HZ),
        sensors: if powered {
            vec![3700 - (i % 500) as i16, (i % 2000) as i16, -3]
        } else {
            vec![]
        },
        actions: if powered {
            vec![(i % 255) as i16, -((i % 200) as i16)]
        } else {
            vec![]
        },
        physiology: [0.5 + 0.4 * phase, 0.2, 0.9, 0.1, 0.3, 0.4, 0.0],
        drives: [0.1 * phase.abs(), 0.0, 0.0, 0.05, 0.2, 0.1, 0.0],
        fuzz: 0.3,
        truth: Truth {
            x_m: 0.8 * a.cos(),
            y_m: 0.6 * a.sin(),
            yaw_deg: (a.to_degrees() + 90.0) % 360.0,
            soc: 0.9 - 0.5 * (i as f32 / 150_000.0) + if contact { 0.001 } else { 0.0 },
            contact,
            pin_compression_m: if contact { [0.002, 0.0021] } else { [0.0; 2] },
            pin_force_n: if contact { [0.8, 0.82] } else { [0.0; 2] },
            charge_current_a: if contact { 0.45 } else { 0.0 },
            battery_v: 3.9 - 0.1 * phase,
            station_state: if contact {
                StationState::Charging
            } else {
                StationState::Idle
            },
            powered,
            dock_distance_m: (0.8 * a.cos() + 1.2).hypot(0.6 * a.sin()),
        },
    }
}

/// Events of tick `i` in the synthetic run.
pub fn events(i: u32, docked: &[std::ops::Range<u32>], off: &std::ops::Range<u32>) -> Vec<Event> {
    let mut out = Vec::new();
    let ev = |kind| Event { tick: i, kind };
    if i == 0 {
        out.push(ev(EventKind::Boot { restored: false }));
    }
    if docked.iter().any(|r| r.start == i) {
        out.push(ev(EventKind::DockContact));
    }
    if docked.iter().any(|r| r.end == i) {
        out.push(ev(EventKind::DockRelease));
    }
    if off.start == i {
        out.push(ev(EventKind::Brownout));
    }
    if off.end == i {
        out.push(ev(EventKind::Rescue {
            how: "carried to the \"dock\" <fast>".into(),
        }));
        out.push(ev(EventKind::Boot { restored: true }));
    }
    if i % 97 == 50 {
        out.push(ev(EventKind::Collision));
    }
    if i == 10 {
        out.push(ev(EventKind::Perturbation {
            what: "lights off".into(),
        }));
    }
    out
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("emergent-record-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}
