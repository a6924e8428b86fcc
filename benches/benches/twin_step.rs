//! The twin's physics step and sensor synthesis: one 240 Hz substep, one full
//! 1/30 s control period (8 substeps, station stepping each, then one sensor
//! frame), the frame alone, and a period spent charging on the dock.
//!
//! Prints the real-time factor of a control period (virtual seconds per wall
//! second on one core): the twin alone must stay at or above 150×.

use criterion::{Criterion, criterion_group, criterion_main};
use emergent_twin::world::{ActuatorCommand, World, WorldConfig};
use std::hint::black_box;
use std::time::Instant;

const SUBSTEPS_PER_PERIOD: u32 = 8;

fn world() -> World {
    match World::new(WorldConfig::default(), 1) {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    }
}

/// A wandering drive pattern so contacts, wheels and rays all do real work.
fn wander(w: &mut World, tick: u32) {
    let phase = tick as f32 * 0.02;
    let cmd = ActuatorCommand {
        left_duty: 0.7 + 0.3 * phase.sin(),
        right_duty: 0.7 + 0.3 * (1.3 * phase).cos(),
        led_level: 0.5,
    };
    if let Err(e) = w.set_actuators(cmd) {
        panic!("{e}");
    }
}

/// A world with the robot pushed onto the dock's pins and charging.
fn docked() -> World {
    let cfg = WorldConfig::default();
    let d = cfg.dock.pose;
    let mut w = world();
    let yaw = d.yaw_deg.to_radians();
    let start = emergent_twin::world::PlanarPose::new(
        d.x_m + 0.5 * yaw.cos(),
        d.y_m + 0.5 * yaw.sin(),
        emergent_twin::world::dock_outline::docked_pose(&d).yaw_deg,
    );
    if let Err(e) = w.teleport_robot(start) {
        panic!("{e}");
    }
    let push = ActuatorCommand {
        left_duty: 0.8,
        right_duty: 0.8,
        led_level: 0.0,
    };
    if let Err(e) = w.set_actuators(push) {
        panic!("{e}");
    }
    let _ = w.step(240 * 5);
    if let Err(e) = w.set_actuators(ActuatorCommand::default()) {
        panic!("{e}");
    }
    let _ = w.step(240);
    w
}

fn real_time_factor(mut w: World, label: &str, wander_on: bool) {
    let periods = 3000u32;
    let start = Instant::now();
    for tick in 0..periods {
        if wander_on {
            wander(&mut w, tick);
        }
        let _ = w.step(SUBSTEPS_PER_PERIOD);
        black_box(w.sense());
    }
    let wall_s = start.elapsed().as_secs_f64();
    let sim_s = f64::from(periods) / 30.0;
    println!(
        "twin {label}: {:.1} µs per 1/30 s control period (8 substeps + sensor frame), real-time factor {:.0}×",
        wall_s / f64::from(periods) * 1.0e6,
        sim_s / wall_s
    );
}

fn bench(c: &mut Criterion) {
    real_time_factor(world(), "wandering", true);
    real_time_factor(docked(), "docked and charging", false);

    let mut w = world();
    let mut tick = 0u32;
    c.bench_function("twin/substep_240hz", |b| {
        b.iter(|| {
            tick = tick.wrapping_add(1);
            if tick.is_multiple_of(SUBSTEPS_PER_PERIOD) {
                wander(&mut w, tick / SUBSTEPS_PER_PERIOD);
            }
            black_box(w.step(1))
        })
    });

    let mut w = world();
    let mut tick = 0u32;
    c.bench_function("twin/control_period_30hz", |b| {
        b.iter(|| {
            tick = tick.wrapping_add(1);
            wander(&mut w, tick);
            let _ = w.step(SUBSTEPS_PER_PERIOD);
            black_box(w.sense().values.len())
        })
    });

    let mut w = world();
    let _ = w.step(SUBSTEPS_PER_PERIOD);
    c.bench_function("twin/sensor_frame", |b| {
        b.iter(|| black_box(w.sense().values.len()))
    });

    let mut w = docked();
    c.bench_function("twin/control_period_docked", |b| {
        b.iter(|| {
            let _ = w.step(SUBSTEPS_PER_PERIOD);
            black_box(w.sense().values.len())
        })
    });

    let w = world();
    c.bench_function("twin/state_hash", |b| b.iter(|| black_box(w.state_hash())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
