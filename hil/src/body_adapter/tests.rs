use super::*;
use emergent_firmware::board::reference::IR_RECEIVER;
use emergent_firmware::board::{Axis, Output, reference_body};
use emergent_twin::world::Unit;
use emergent_twin::world::sensors::SensorSuite;
use emergent_twin::world::{World, WorldConfig};
use proptest::prelude::*;

type Body = emergent_firmware::board::ReferenceBody<SENSORS, ACTUATORS>;

fn body() -> Body {
    reference_body().expect("the reference body fits the native build")
}

/// The default twin's channels, without building its physics.
fn twin_channels() -> Vec<ChannelInfo> {
    let cfg = WorldConfig::default();
    SensorSuite::new(&cfg.sensors.mounts, &cfg.dock.lures.beam_names(), 1)
        .channels()
        .to_vec()
}

fn adapter() -> BodyAdapter {
    let b = body();
    BodyAdapter::new(&twin_channels(), &b.schema, &b.wiring).expect("the reference map fits")
}

/// A frame at rest with `set` values by twin channel name.
fn frame(channels: &[ChannelInfo], set: &[(&str, f32)]) -> emergent_twin::world::SensorFrame {
    let mut values: Vec<f32> = channels
        .iter()
        .map(|c| match c.unit {
            Unit::Celsius => 25.0,
            Unit::Dbm => -90.0,
            Unit::DbSpl => 30.0,
            Unit::Volts => 3.7,
            Unit::Metres => 2.0,
            _ => 0.0,
        })
        .collect();
    for (name, v) in set {
        let i = channels
            .iter()
            .position(|c| c.name == *name)
            .expect("a default twin channel");
        values[i] = *v;
    }
    emergent_twin::world::SensorFrame {
        time_s: 0.0,
        values,
    }
}

fn count(b: &Body, f: &SensorFrame<SENSORS>, reading: Reading) -> i16 {
    f.counts[b.wiring.sensor_channel(reading).expect("wired")]
}

#[test]
fn the_reference_map_resolves_every_reading_against_a_default_world() {
    let world = World::new(WorldConfig::default(), 7).expect("default world");
    let b = body();
    let a = BodyAdapter::new(world.channels(), &b.schema, &b.wiring).expect("fits");
    for (reading, source) in a.sources() {
        assert!(source.is_some(), "{reading:?} has no twin channel");
    }
    assert_eq!(a.clamped_inputs(), 0);
}

#[test]
fn a_known_physical_frame_yields_the_expected_counts() {
    let channels = twin_channels();
    let b = body();
    let mut a = adapter();
    a.present(&frame(
        &channels,
        &[
            ("battery.voltage", 3.9),
            ("battery.current", 0.5),
            ("tof_left", 0.5),
            ("tof_front", 1.234),
            ("tof_right", 1.999),
            ("bumper", 1.0),
            ("imu.ax", 0.0),
            ("imu.az", mpu6050_g()),
            ("imu.gz", 1.0),
            ("light_left", 1000.0),
            ("light_right", 0.0),
            ("ir_left", 10.0),
            ("ir_right", 0.0),
            ("rssi", -63.4),
            ("mic", 70.0),
            ("temp", 25.0),
        ],
    ));
    let f = a.sample(42);
    assert_eq!(f.tick, 42);
    assert_eq!(count(&b, &f, Reading::BatteryMillivolts), 3900);
    assert_eq!(
        count(&b, &f, Reading::BatteryMilliamps),
        500,
        "discharging is positive"
    );
    assert_eq!(count(&b, &f, Reading::RangeMm(0)), 500);
    assert_eq!(count(&b, &f, Reading::RangeMm(1)), 1234);
    assert_eq!(count(&b, &f, Reading::RangeMm(2)), 1999);
    assert_eq!(count(&b, &f, Reading::Bump(0)), 1);
    assert_eq!(count(&b, &f, Reading::Accel(Axis::X)), 0);
    // 1 rad/s = 57.296 °/s · 65.5 counts per °/s = 3752.9.
    assert!((count(&b, &f, Reading::Gyro(Axis::Z)) - 3753).abs() <= 1);
    assert_eq!(count(&b, &f, Reading::Light(0)), 500, "1000 of 2000 lux");
    assert_eq!(count(&b, &f, Reading::Light(1)), 0);
    // 10 mW/m² is 20 dB over the 0.1 mW/m² threshold.
    assert!((count(&b, &f, Reading::Infrared(0)) - 200).abs() <= 1);
    assert_eq!(count(&b, &f, Reading::Infrared(1)), 0, "no carrier");
    assert_eq!(count(&b, &f, Reading::RfPower), -63);
    // 70 dB SPL is 20 dB under full swing: a tenth of it.
    assert!((count(&b, &f, Reading::Sound) - 100).abs() <= 1);
    assert_eq!(count(&b, &f, Reading::Temperature(0)), 250);
    assert_eq!(a.clamped_inputs(), 0);
}

#[test]
fn infrared_strength_reaches_the_frame_in_decibels_within_its_range() {
    let channels = twin_channels();
    let b = body();
    let mut a = adapter();
    let (l, r) = (
        b.wiring
            .sensor_channel(Reading::Infrared(0))
            .expect("wired"),
        b.wiring
            .sensor_channel(Reading::Infrared(1))
            .expect("wired"),
    );
    let span = (b.schema.sensors[l].min, b.schema.sensors[l].max);
    assert_eq!(span, (0, IR_RECEIVER.span_deci_db));
    assert_eq!(span, (b.schema.sensors[r].min, b.schema.sensors[r].max));
    // Each tenfold step in irradiance is 10 dB: 100 counts.
    let mut last = None;
    for (mw_m2, expected) in [(0.1, 0), (1.0, 100), (31.6, 250), (1000.0, 400)] {
        a.present(&frame(
            &channels,
            &[("ir_left", mw_m2), ("ir_right", mw_m2)],
        ));
        let f = a.sample(1);
        for c in [l, r] {
            assert!(
                (i32::from(f.counts[c]) - expected).abs() <= 1,
                "{mw_m2} mW/m² read {}, expected {expected}",
                f.counts[c]
            );
        }
        assert!(last.is_none_or(|p| f.counts[l] > p));
        last = Some(f.counts[l]);
    }
    assert_eq!(a.clamped_inputs(), 0);
    // Past saturation the part tops out and the value is counted; a
    // negative or non-finite irradiance reads no carrier.
    for (mw_m2, expected) in [(1.0e6, span.1), (-1.0, 0), (f32::NAN, 0)] {
        a.present(&frame(&channels, &[("ir_left", mw_m2)]));
        let f = a.sample(2);
        assert_eq!(f.counts[l], expected, "{mw_m2} mW/m²");
    }
    assert_eq!(a.clamped_inputs(), 3);
}

fn mpu6050_g() -> f32 {
    crate::peripherals::mpu6050::STANDARD_GRAVITY_M_S2
}

#[test]
fn charging_current_reads_negative_and_a_released_bumper_reads_zero() {
    let channels = twin_channels();
    let b = body();
    let mut a = adapter();
    a.present(&frame(
        &channels,
        &[("battery.current", -1.2), ("bumper", 0.0)],
    ));
    let f = a.sample(1);
    assert_eq!(count(&b, &f, Reading::BatteryMilliamps), -1200);
    assert_eq!(count(&b, &f, Reading::Bump(0)), 0);
}

#[test]
fn nothing_in_range_reads_as_open_space() {
    let channels = twin_channels();
    let b = body();
    let mut a = adapter();
    a.present(&frame(
        &channels,
        &[("tof_front", 7.5), ("tof_left", f32::NAN)],
    ));
    let f = a.sample(1);
    assert_eq!(count(&b, &f, Reading::RangeMm(1)), 4000);
    assert_eq!(count(&b, &f, Reading::RangeMm(0)), 4000);
    assert_eq!(a.clamped_inputs(), 2);
}

fn action(counts: [i16; ACTUATORS]) -> ActionFrame<ACTUATORS> {
    ActionFrame {
        counts,
        ..ActionFrame::zeroed(0)
    }
}

#[test]
fn a_motor_command_of_500_gives_half_duty_with_its_sign() {
    let mut a = adapter();
    let lsb = 1.0 / f32::from(PWM_MAX_DUTY);
    let c = a.actuate(&action([500, 500, 0, 0, 0]));
    assert!((c.left_duty - 0.5).abs() <= lsb, "{c:?}");
    assert!((c.right_duty - 0.5).abs() <= lsb, "{c:?}");
    let c = a.actuate(&action([-500, 250, 0, 0, 0]));
    assert!((c.left_duty + 0.5).abs() <= lsb, "{c:?}");
    assert!((c.right_duty - 0.25).abs() <= lsb, "{c:?}");
    let c = a.actuate(&action([0, -1000, 0, 0, 0]));
    assert_eq!(c.left_duty, 0.0, "zero brakes: both inputs high");
    assert_eq!(c.right_duty, -1.0);
    let c = a.actuate(&action([i16::MAX, i16::MIN, 0, 0, 0]));
    assert_eq!(
        (c.left_duty, c.right_duty),
        (1.0, -1.0),
        "commands saturate"
    );
}

#[test]
fn the_led_level_follows_the_brightest_colour() {
    let mut a = adapter();
    let lsb = 1.0 / f32::from(PWM_MAX_DUTY);
    assert_eq!(a.actuate(&action([0; ACTUATORS])).led_level, 0.0);
    let c = a.actuate(&action([0, 0, 200, 800, 100]));
    assert!((c.led_level - 0.8).abs() <= lsb, "{c:?}");
    let c = a.actuate(&action([0, 0, 0, 0, 400]));
    assert!((c.led_level - 0.4).abs() <= lsb, "{c:?}");
}

#[test]
fn a_masked_channel_reads_dead_until_unmasked() {
    let channels = twin_channels();
    let b = body();
    let mut a = adapter();
    let volts = b
        .wiring
        .sensor_channel(Reading::BatteryMillivolts)
        .expect("wired");
    let rssi = b.wiring.sensor_channel(Reading::RfPower).expect("wired");
    a.set_masked(volts, true);
    a.set_masked(rssi, true);
    a.set_masked(usize::MAX, true);
    a.present(&frame(
        &channels,
        &[("battery.voltage", 3.9), ("rssi", -70.0)],
    ));
    let f = a.sample(1);
    assert_eq!(f.counts[volts], 0);
    assert_eq!(f.counts[rssi], 0, "0 dBm is inside −127..=0");
    a.set_masked(volts, false);
    let f = a.sample(2);
    assert_eq!(f.counts[volts], 3900);
    assert!(a.is_masked(rssi) && !a.is_masked(volts));
    assert_eq!(dead_count(10, 20), 10);
    assert_eq!(dead_count(-20, -10), -10);
}

#[test]
fn sample_is_compose_frame_over_the_drivers_readings() {
    let channels = twin_channels();
    let physical = frame(
        &channels,
        &[("battery.voltage", 3.8), ("tof_front", 0.3), ("mic", 60.0)],
    );
    let (mut a, mut b) = (adapter(), adapter());
    a.present(&physical);
    b.present(&physical);
    let sampled = a.sample(5);
    let samples = b.read_drivers();
    let (composed, _) = compose_frame(
        b.wiring(),
        b.ranges(),
        b.masks(),
        b.last_frame(),
        &samples,
        5,
    );
    assert_eq!(sampled, composed);
}

#[test]
fn the_same_presentations_give_the_same_frames() {
    let channels = twin_channels();
    let (mut a, mut b) = (adapter(), adapter());
    for k in 0..20 {
        let x = k as f32 * 0.1;
        let physical = frame(
            &channels,
            &[("imu.ax", x), ("light_right", 100.0 * x), ("mic", 40.0 + x)],
        );
        a.present(&physical);
        b.present(&physical);
        assert_eq!(a.sample(k), b.sample(k));
    }
}

#[test]
fn with_latency_slow_parts_read_the_previous_tick() {
    let channels = twin_channels();
    let b = body();
    let fe = FrontEnd {
        latency: Latency::OneTickAdcAndTof,
        ..FrontEnd::default()
    };
    let mut a = BodyAdapter::with_map(
        &channels,
        &b.schema,
        &b.wiring,
        &ChannelMap::reference(),
        fe,
    )
    .expect("fits");
    a.present(&frame(
        &channels,
        &[
            ("light_left", 400.0),
            ("tof_front", 1.0),
            ("battery.voltage", 3.8),
        ],
    ));
    let f = a.sample(0);
    assert_eq!(count(&b, &f, Reading::Light(0)), 0);
    assert_eq!(
        count(&b, &f, Reading::BatteryMillivolts),
        3800,
        "the INA219 is current"
    );
    a.present(&frame(
        &channels,
        &[("light_left", 800.0), ("tof_front", 1.5)],
    ));
    let f = a.sample(1);
    assert_eq!(count(&b, &f, Reading::Light(0)), 200);
    assert_eq!(count(&b, &f, Reading::RangeMm(1)), 1000);
}

#[test]
fn a_power_cycle_reboots_the_parts_and_readings_resume() {
    let channels = twin_channels();
    let b = body();
    let mut a = adapter();
    a.power_cycle().expect("the virtual parts boot");
    a.present(&frame(
        &channels,
        &[("battery.current", 0.25), ("tof_front", 0.8)],
    ));
    let f = a.sample(3);
    assert_eq!(count(&b, &f, Reading::BatteryMilliamps), 250);
    assert_eq!(count(&b, &f, Reading::RangeMm(1)), 800);
}

#[test]
fn a_permuted_body_gets_the_same_readings_in_its_own_order() {
    let channels = twin_channels();
    let mut b = body();
    b.schema.sensors.swap(0, 2);
    let r0 = b.wiring.sensor(0).expect("wired");
    let r2 = b.wiring.sensor(2).expect("wired");
    b.wiring.wire_sensor(0, r2).expect("fits");
    b.wiring.wire_sensor(2, r0).expect("fits");
    let mut a = BodyAdapter::new(&channels, &b.schema, &b.wiring).expect("fits");
    a.present(&frame(
        &channels,
        &[("battery.voltage", 3.6), ("tof_left", 0.4)],
    ));
    let f = a.sample(0);
    assert_eq!((f.counts[0], f.counts[2]), (400, 3600));
}

#[test]
fn a_missing_twin_channel_is_named_with_the_ones_available() {
    let channels: Vec<ChannelInfo> = twin_channels()
        .into_iter()
        .filter(|c| c.name != "tof_front")
        .collect();
    let b = body();
    let err = BodyAdapter::new(&channels, &b.schema, &b.wiring).expect_err("no tof_front");
    let msg = err.to_string();
    assert!(msg.contains("`tof_front`"), "{msg}");
    assert!(msg.contains("range_f"), "{msg}");
    assert!(msg.contains("available: tof_left"), "{msg}");
}

#[test]
fn unmapped_wrong_unit_and_unsupported_readings_are_refused_by_name() {
    let channels = twin_channels();
    let b = body();
    let mut map = ChannelMap::reference();
    map.set(Reading::BatteryMillivolts, "battery.current");
    let err = BodyAdapter::with_map(&channels, &b.schema, &b.wiring, &map, FrontEnd::default())
        .expect_err("amps are not volts");
    assert!(err.to_string().contains("Amperes"), "{err}");

    let mut map = ChannelMap::empty();
    map.set(Reading::Sound, "mic");
    let err = BodyAdapter::with_map(&channels, &b.schema, &b.wiring, &map, FrontEnd::default())
        .expect_err("nothing mapped");
    assert!(err.to_string().contains("mapped readings: Sound"), "{err}");

    let mut odd = body();
    odd.wiring.wire_sensor(0, Reading::Light(5)).expect("fits");
    let err = BodyAdapter::new(&channels, &odd.schema, &odd.wiring).expect_err("no such part");
    assert!(
        err.to_string().contains("supported: BatteryMillivolts"),
        "{err}"
    );

    let mut odd = body();
    odd.wiring.wire_actuator(0, Output::Motor(3)).expect("fits");
    let err = BodyAdapter::new(&channels, &odd.schema, &odd.wiring).expect_err("two bridges");
    assert!(err.to_string().contains("Motor(3)"), "{err}");
}

#[test]
fn a_short_frame_reads_rest_values_and_counts_them() {
    let b = body();
    let mut a = adapter();
    a.present(&emergent_twin::world::SensorFrame {
        time_s: 0.0,
        values: Vec::new(),
    });
    let f = a.sample(0);
    for (i, &(min, max)) in a.ranges().iter().enumerate() {
        assert!((min..=max).contains(&f.counts[i]));
    }
    assert_eq!(count(&b, &f, Reading::RangeMm(1)), 4000);
    // Every twin channel a part reads was missing, each counted once.
    let fed: std::collections::BTreeSet<usize> = a.sources().filter_map(|(_, s)| s).collect();
    assert_eq!(a.stats().missing, fed.len() as u64);
}

/// A physical value well inside every part's span for `unit`.
fn good(unit: Unit) -> BoxedStrategy<f32> {
    match unit {
        Unit::Volts => (0.0f32..16.0).boxed(),
        Unit::Amperes => (-3.0f32..3.0).boxed(),
        Unit::MetresPerSecondSquared => (-30.0f32..30.0).boxed(),
        Unit::RadiansPerSecond => (-5.0f32..5.0).boxed(),
        Unit::Metres => (0.0f32..3.9).boxed(),
        Unit::Lux => (0.0f32..2000.0).boxed(),
        Unit::MilliwattsPerSquareMetre => (0.0f32..5000.0).boxed(),
        Unit::Dbm => (-120.0f32..0.0).boxed(),
        Unit::DbSpl => (10.0f32..89.0).boxed(),
        Unit::Celsius => (-30.0f32..80.0).boxed(),
        Unit::Switch => prop_oneof![Just(0.0f32), Just(1.0f32)].boxed(),
    }
}

/// A value no part accepts as is.
fn bad() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(1.0e30f32),
        Just(-1.0e30f32),
        Just(f32::MAX),
        Just(-3.0e7f32),
        Just(2.5e7f32),
    ]
}

/// Frames of the default twin's width, each value good or bad.
fn frames() -> impl Strategy<Value = Vec<Vec<(f32, bool)>>> {
    let per_channel: Vec<BoxedStrategy<(f32, bool)>> = twin_channels()
        .iter()
        .map(|c| {
            prop_oneof![
                3 => good(c.unit).prop_map(|v| (v, false)),
                1 => bad().prop_map(|v| (v, true)),
            ]
            .boxed()
        })
        .collect();
    proptest::collection::vec(per_channel, 1..4)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn bad_physical_values_are_clamped_into_range_and_each_one_counted(frames in frames()) {
        let b = body();
        let mut a = adapter();
        let fed: std::collections::BTreeSet<usize> =
            a.sources().filter_map(|(_, s)| s).collect();
        let mut expected = 0u64;
        for (tick, values) in frames.iter().enumerate() {
            for (i, (v, is_bad)) in values.iter().enumerate() {
                if *is_bad && (!v.is_finite() || fed.contains(&i)) {
                    expected += 1;
                }
            }
            let physical = emergent_twin::world::SensorFrame {
                time_s: tick as f64,
                values: values.iter().map(|(v, _)| *v).collect(),
            };
            a.present(&physical);
            let f = a.sample(tick as u32);
            for (i, s) in b.schema.sensors.iter().enumerate() {
                prop_assert!(
                    (s.min..=s.max).contains(&f.counts[i]),
                    "channel {} `{}` read {}", i, s.name, f.counts[i]
                );
            }
            prop_assert_eq!(a.clamped_inputs(), expected);
            prop_assert_eq!(a.stats().out_of_schema, 0);
            prop_assert_eq!(a.stats().driver_errors, 0);
            let c = a.actuate(&action([f.counts[0], f.counts[1], f.counts[2], 0, 0]));
            prop_assert!(c.left_duty.is_finite() && c.right_duty.is_finite());
        }
    }
}
