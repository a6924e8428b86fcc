//! The twin's physics step and sensor synthesis: one 240 Hz substep, one full
//! 1/30 s control period (8 substeps, station stepping each, then one sensor
//! frame), the frame alone, and a period spent charging on the dock.
//!
//! Prints the real-time factor of a control period (virtual seconds per wall
//! second on one core) at both fidelities, and the fast model's speed-up
//! over the reference measured in the same run, alternating the two so a
//! shared machine's load falls on both alike.

use criterion::{Criterion, criterion_group, criterion_main};
use emergent_twin::world::config::Fidelity;
use emergent_twin::world::{ActuatorCommand, World, WorldConfig};
use std::hint::black_box;
use std::time::Instant;

const SUBSTEPS_PER_PERIOD: u32 = 8;

fn world() -> World {
    world_at(Fidelity::Reference)
}

fn world_at(fidelity: Fidelity) -> World {
    let mut cfg = WorldConfig::default();
    cfg.physics.fidelity = fidelity;
    match World::new(cfg, 1) {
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
fn docked(fidelity: Fidelity) -> World {
    let cfg = WorldConfig::default();
    let d = cfg.dock.pose;
    let mut w = world_at(fidelity);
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

/// Wall seconds for `periods` control periods.
fn run_periods(w: &mut World, periods: u32, wander_on: bool, first: u32) -> f64 {
    let start = Instant::now();
    for tick in first..first + periods {
        if wander_on {
            wander(w, tick);
        }
        let _ = w.step(SUBSTEPS_PER_PERIOD);
        black_box(w.sense());
    }
    start.elapsed().as_secs_f64()
}

/// Both fidelities over the same drive, in alternating slices of 300 periods.
fn real_time_factors(label: &str, make: impl Fn(Fidelity) -> World, wander_on: bool) {
    let (mut reference, mut fast) = (make(Fidelity::Reference), make(Fidelity::Fast));
    let (slices, per_slice) = (10u32, 300u32);
    let (mut ref_s, mut fast_s) = (0.0, 0.0);
    for i in 0..slices {
        ref_s += run_periods(&mut reference, per_slice, wander_on, i * per_slice);
        fast_s += run_periods(&mut fast, per_slice, wander_on, i * per_slice);
    }
    let periods = f64::from(slices * per_slice);
    let sim_s = periods / 30.0;
    for (name, wall_s) in [("reference", ref_s), ("fast", fast_s)] {
        println!(
            "twin {label}, {name}: {:.1} µs per 1/30 s control period (8 substeps + sensor frame), real-time factor {:.0}×",
            wall_s / periods * 1.0e6,
            sim_s / wall_s
        );
    }
    println!(
        "twin {label}: fast over reference {:.2}× (same run)",
        ref_s / fast_s
    );
}

fn bench(c: &mut Criterion) {
    real_time_factors("wandering", world_at, true);
    real_time_factors("docked and charging", docked, false);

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

    for (name, fidelity) in [
        ("twin/control_period_30hz", Fidelity::Reference),
        ("twin/control_period_30hz_fast", Fidelity::Fast),
    ] {
        let mut w = world_at(fidelity);
        let mut tick = 0u32;
        c.bench_function(name, |b| {
            b.iter(|| {
                tick = tick.wrapping_add(1);
                wander(&mut w, tick);
                let _ = w.step(SUBSTEPS_PER_PERIOD);
                black_box(w.sense().values.len())
            })
        });
    }

    let mut w = world();
    let _ = w.step(SUBSTEPS_PER_PERIOD);
    c.bench_function("twin/sensor_frame", |b| {
        b.iter(|| black_box(w.sense().values.len()))
    });

    let mut w = docked(Fidelity::Reference);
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
