//! The reference robot's body: its [`BodySchema`] and the [`BoardWiring`]
//! that feeds it, as one description.
//!
//! The reference robot is a two-wheeled differential drive on an ESP32-C3
//! with: an INA219 on the 1S battery (50 mΩ shunt), three VL53L1X ranging
//! front-left, front and front-right, a front bump switch, an MPU-6050, two
//! photodiodes angled left and right, two demodulating infrared receivers
//! angled left and right (the dock's modulated beacon, which room light
//! does not swamp), the radio's RSSI, a microphone, an MCP9700A on the
//! chassis, two DRV8833-driven gear motors and an RGB LED.
//!
//! The board carries more than the body uses: the IMU's z axis (gravity on
//! a flat floor) and the MCU's die sensor (self-heating) still convert, but
//! no channel is wired to them.
//!
//! Channel ranges are exactly what the drivers output with the part
//! settings given here ([`POWER_MONITOR`], [`IMU_ACCEL`], [`IMU_GYRO`],
//! [`tof::regs::MAX_RANGE_MM`], [`IR_RECEIVER`], per mille levels, 0.1 °C
//! temperatures), so a count outside a range is a fault, never a normal
//! reading.
//!
//! Mount angles are degrees counter-clockwise from straight ahead (left
//! positive), seen from above. No two channels share a descriptor (kind,
//! range, rate, mount, place bins), so the organism's order-independent
//! keys tell every channel apart.
//!
//! What it must not know: the organism's couplings, parameters or drives.
//!
//! Invariants: the schema validates, the wiring checks against it, and a
//! build too small for it gets a [`ReferenceBodyError`], never a panic or a
//! truncated body.

use crate::board::adc::LogDetector;
use crate::board::ina219::{BusRange, Calibration, Ina219Config};
use crate::board::kinds;
use crate::board::mpu6050::{AccelRange, GyroRange};
use crate::board::tof;
use crate::board::wiring::{Axis, BoardWiring, Colour, Output, Reading};
use crate::fixed_point::Fx;
use crate::schema::{ActuatorChannel, BodySchema, ChannelKind, ChannelName, SensorChannel};

/// Sensor channels of the reference body.
pub const SENSORS: usize = 16;
/// Actuator channels of the reference body.
pub const ACTUATORS: usize = 5;

/// The reference power-monitor fitting: 50 mΩ, 3.276 A (Current_LSB
/// 100 µA, so the current channel spans ±3276 mA), 16 V range.
pub const POWER_MONITOR: Ina219Config = Ina219Config {
    shunt_milliohm: 50,
    max_current_ma: 3276,
    bus_range: BusRange::V16,
    reverse_current: false,
};
/// Reference accelerometer range: ±4 g keeps bumps on scale.
pub const IMU_ACCEL: AccelRange = AccelRange::G4;
/// Reference gyroscope range: ±500 °/s covers a spin in place.
pub const IMU_GYRO: GyroRange = GyroRange::Dps500;
/// The infrared receivers' front end: 0.1 dB counts over a 50 dB span.
pub const IR_RECEIVER: LogDetector = LogDetector::IR_38KHZ;
/// Microphone samples per tick.
pub const MIC_SAMPLES: u16 = 32;

/// The reference body: schema and wiring, index for index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReferenceBody<const S: usize, const A: usize> {
    /// What the organism sees.
    pub schema: BodySchema<S, A>,
    /// How the board fills and obeys it.
    pub wiring: BoardWiring<S, A>,
}

/// Why the reference body could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceBodyError {
    /// The build maxima are smaller than the body: rebuild with
    /// `S >= sensors_needed` and `A >= actuators_needed`.
    DoesNotFit {
        /// Sensor channels the body has.
        sensors_needed: u16,
        /// The build's `S`.
        sensors_max: u16,
        /// Actuator channels the body has.
        actuators_needed: u16,
        /// The build's `A`.
        actuators_max: u16,
    },
}

struct SensorSpec {
    name: &'static str,
    kind: ChannelKind,
    min: i16,
    max: i16,
    rate_hz: u8,
    mount_deg: i16,
    place_bins: u8,
    reading: Reading,
}

struct ActuatorSpec {
    name: &'static str,
    kind: ChannelKind,
    min: i16,
    max: i16,
    rate_limit: i16,
    safe_min: i16,
    safe_max: i16,
    energy_cost: Fx,
    fatigue_cost: Fx,
    drift: Fx,
    output: Output,
}

const RAW_MIN: i16 = i16::MIN;
const RAW_MAX: i16 = i16::MAX;
const RANGE_MAX: i16 = tof::regs::MAX_RANGE_MM as i16;
const LEVEL: i16 = crate::board::adc::LEVEL_MAX as i16;
const T_MIN: i16 = crate::board::adc::TEMPERATURE_MIN_DECI_C;
const T_MAX: i16 = crate::board::adc::TEMPERATURE_MAX_DECI_C;
const IR_MAX: i16 = IR_RECEIVER.span_deci_db;
/// ±32767 · 100 µA, truncated: what the current register can say.
const CURRENT_MAX_MA: i16 = 3276;

const fn sensor(
    name: &'static str,
    kind: ChannelKind,
    (min, max): (i16, i16),
    rate_hz: u8,
    mount_deg: i16,
    place_bins: u8,
    reading: Reading,
) -> SensorSpec {
    SensorSpec {
        name,
        kind,
        min,
        max,
        rate_hz,
        mount_deg,
        place_bins,
        reading,
    }
}

/// Battery and IMU refresh every tick at up to 30 Hz; the VL53L1X at a
/// 50 ms timing budget gives 20 Hz; the infrared receivers, mounted ±40°
/// so their cosine responses overlap ahead, settle in 50 ms (20 Hz); light,
/// infrared and RSSI change slowly with place and feed place cells;
/// temperatures are slow.
const SENSOR_SPECS: [SensorSpec; SENSORS] = [
    sensor(
        "battery_mv",
        kinds::VOLTAGE,
        (0, 16_000),
        30,
        0,
        0,
        Reading::BatteryMillivolts,
    ),
    sensor(
        "battery_ma",
        kinds::CURRENT,
        (-CURRENT_MAX_MA, CURRENT_MAX_MA),
        30,
        0,
        0,
        Reading::BatteryMilliamps,
    ),
    sensor(
        "range_fl",
        kinds::RANGE,
        (0, RANGE_MAX),
        20,
        30,
        0,
        Reading::RangeMm(0),
    ),
    sensor(
        "range_f",
        kinds::RANGE,
        (0, RANGE_MAX),
        20,
        0,
        0,
        Reading::RangeMm(1),
    ),
    sensor(
        "range_fr",
        kinds::RANGE,
        (0, RANGE_MAX),
        20,
        -30,
        0,
        Reading::RangeMm(2),
    ),
    sensor(
        "bump_front",
        kinds::CONTACT,
        (0, 1),
        30,
        0,
        0,
        Reading::Bump(0),
    ),
    sensor(
        "accel_x",
        kinds::ACCELERATION,
        (RAW_MIN, RAW_MAX),
        30,
        0,
        0,
        Reading::Accel(Axis::X),
    ),
    sensor(
        "accel_y",
        kinds::ACCELERATION,
        (RAW_MIN, RAW_MAX),
        30,
        90,
        0,
        Reading::Accel(Axis::Y),
    ),
    sensor(
        "gyro_z",
        kinds::ANGULAR_RATE,
        (RAW_MIN, RAW_MAX),
        30,
        0,
        0,
        Reading::Gyro(Axis::Z),
    ),
    sensor(
        "light_l",
        kinds::LIGHT,
        (0, LEVEL),
        10,
        45,
        6,
        Reading::Light(0),
    ),
    sensor(
        "light_r",
        kinds::LIGHT,
        (0, LEVEL),
        10,
        -45,
        6,
        Reading::Light(1),
    ),
    sensor(
        "ir_l",
        kinds::INFRARED,
        (0, IR_MAX),
        20,
        40,
        6,
        Reading::Infrared(0),
    ),
    sensor(
        "ir_r",
        kinds::INFRARED,
        (0, IR_MAX),
        20,
        -40,
        6,
        Reading::Infrared(1),
    ),
    sensor(
        "rf_rssi",
        kinds::RF_POWER,
        (-127, 0),
        10,
        0,
        5,
        Reading::RfPower,
    ),
    sensor(
        "mic_level",
        kinds::SOUND,
        (0, LEVEL),
        15,
        0,
        0,
        Reading::Sound,
    ),
    sensor(
        "body_temp",
        kinds::TEMPERATURE,
        (T_MIN, T_MAX),
        1,
        0,
        0,
        Reading::Temperature(0),
    ),
];

/// Where a motor's AR(1) baseline settles with no noise: 55 % of full
/// duty, well above the gear motors' breakaway on the floor (at the former
/// 12 % the robot spent most of its time stalled), so a sated robot wanders
/// at a visible speed, and the learned biases, which shift the baseline by
/// up to about a third of full duty, seldom hold both wheels under
/// breakaway. Tuning seeds 1–3, four hours, smooth shell: at noise floor
/// 0.3, 45 % stalled 0.31 of the time off the dock and 55 % 0.28; at 0.4,
/// 55 % stalled 0.19 and 65 % 0.24 (it drove into more walls).
pub const MOTOR_DRIFT: Fx = Fx::lit("0.55");

/// A drive motor: a full reversal takes 20 ticks (about 1 s at 20 Hz),
/// which spares the gearbox and the battery the stall-current spike a step
/// would cause; the envelope stops 10 % short of full drive so a stalled
/// motor pair stays under the 1S pack's brownout current.
const fn motor(name: &'static str, n: u8) -> ActuatorSpec {
    ActuatorSpec {
        name,
        kind: kinds::MOTOR,
        min: -1000,
        max: 1000,
        rate_limit: 100,
        safe_min: -900,
        safe_max: 900,
        energy_cost: Fx::lit("0.0002"),
        fatigue_cost: Fx::lit("0.0001"),
        drift: MOTOR_DRIFT,
        output: Output::Motor(n),
    }
}

/// One LED colour: about a tenth of a motor's draw, no fatigue, no drift;
/// capped at 80 % to keep the package cool.
const fn led(name: &'static str, colour: Colour) -> ActuatorSpec {
    ActuatorSpec {
        name,
        kind: kinds::LED,
        min: 0,
        max: 1000,
        rate_limit: 200,
        safe_min: 0,
        safe_max: 800,
        energy_cost: Fx::lit("0.00002"),
        fatigue_cost: Fx::ZERO,
        drift: Fx::ZERO,
        output: Output::Led(colour),
    }
}

const ACTUATOR_SPECS: [ActuatorSpec; ACTUATORS] = [
    motor("motor_l", 0),
    motor("motor_r", 1),
    led("led_r", Colour::Red),
    led("led_g", Colour::Green),
    led("led_b", Colour::Blue),
];

/// `text` as a channel name, cut at the capacity (names are for people).
fn name(text: &str) -> ChannelName {
    let mut name = ChannelName::new();
    for c in text.chars() {
        if name.push(c).is_err() {
            break;
        }
    }
    name
}

/// The reference robot's schema and wiring, for a build with maxima `S`
/// and `A` (at least [`SENSORS`] and [`ACTUATORS`]).
pub fn reference_body<const S: usize, const A: usize>()
-> Result<ReferenceBody<S, A>, ReferenceBodyError> {
    let too_small = ReferenceBodyError::DoesNotFit {
        sensors_needed: SENSORS as u16,
        sensors_max: u16::try_from(S).unwrap_or(u16::MAX),
        actuators_needed: ACTUATORS as u16,
        actuators_max: u16::try_from(A).unwrap_or(u16::MAX),
    };
    if S < SENSORS || A < ACTUATORS {
        return Err(too_small);
    }
    let mut schema = BodySchema::<S, A>::empty();
    let mut wiring = BoardWiring::<S, A>::new();
    for (i, s) in SENSOR_SPECS.iter().enumerate() {
        schema
            .sensors
            .push(SensorChannel {
                name: name(s.name),
                kind: s.kind,
                min: s.min,
                max: s.max,
                rate_hz: s.rate_hz,
                mount_deg: s.mount_deg,
                place_bins: s.place_bins,
            })
            .map_err(|_| too_small)?;
        wiring.wire_sensor(i, s.reading).map_err(|_| too_small)?;
    }
    for (i, a) in ACTUATOR_SPECS.iter().enumerate() {
        schema
            .actuators
            .push(ActuatorChannel {
                name: name(a.name),
                kind: a.kind,
                min: a.min,
                max: a.max,
                rate_limit: a.rate_limit,
                safe_min: a.safe_min,
                safe_max: a.safe_max,
                energy_cost: a.energy_cost,
                fatigue_cost: a.fatigue_cost,
                drift: a.drift,
            })
            .map_err(|_| too_small)?;
        wiring.wire_actuator(i, a.output).map_err(|_| too_small)?;
    }
    Ok(ReferenceBody { schema, wiring })
}

/// The current channel's span, derived from [`POWER_MONITOR`] the same way
/// the driver derives it; a test holds the schema to it.
pub fn current_full_scale_ma() -> Option<i32> {
    Calibration::for_config(&POWER_MONITOR)
        .ok()
        .map(|c| c.full_scale_ma())
}

#[cfg(test)]
mod tests {
    use super::*;

    type Body = ReferenceBody<SENSORS, ACTUATORS>;

    fn body() -> Body {
        reference_body().expect("fits exactly")
    }

    fn channel(b: &Body, reading: Reading) -> &SensorChannel {
        let i = b.wiring.sensor_channel(reading).expect("wired");
        &b.schema.sensors[i]
    }

    #[test]
    fn reference_body_validates_and_its_wiring_checks() {
        let b = body();
        assert_eq!(b.schema.validate(), Ok(()));
        assert_eq!(b.wiring.check(&b.schema), Ok(()));
        assert_eq!(b.schema.sensors.len(), SENSORS);
        assert_eq!(b.schema.actuators.len(), ACTUATORS);
    }

    #[test]
    fn a_larger_build_holds_the_same_body_with_the_same_fingerprint() {
        let big = reference_body::<24, 8>().expect("fits");
        assert_eq!(big.schema.validate(), Ok(()));
        assert_eq!(big.wiring.check(&big.schema), Ok(()));
        assert_eq!(big.schema.fingerprint(), body().schema.fingerprint());
    }

    #[test]
    fn a_build_too_small_is_refused_with_the_sizes_needed() {
        let err = reference_body::<15, 5>().expect_err("too few sensors");
        assert_eq!(
            err,
            ReferenceBodyError::DoesNotFit {
                sensors_needed: 16,
                sensors_max: 15,
                actuators_needed: 5,
                actuators_max: 5
            }
        );
        assert!(reference_body::<16, 4>().is_err());
    }

    #[test]
    fn channel_ranges_match_what_the_drivers_output() {
        let b = body();
        let current = channel(&b, Reading::BatteryMilliamps);
        let full = current_full_scale_ma().expect("calibrates");
        assert_eq!(
            (i32::from(current.min), i32::from(current.max)),
            (-full, full)
        );
        let volts = channel(&b, Reading::BatteryMillivolts);
        assert_eq!(volts.max, POWER_MONITOR.bus_range.full_scale_mv() as i16);
        assert_eq!(channel(&b, Reading::RangeMm(1)).max, 4000);
        assert_eq!(channel(&b, Reading::Light(0)).max, 1000);
        assert_eq!(channel(&b, Reading::Bump(0)).max, 1);
        assert_eq!(channel(&b, Reading::Temperature(0)).min, -400);
        assert_eq!(channel(&b, Reading::Infrared(0)).max, 500);
    }

    #[test]
    fn driver_extremes_land_inside_their_channel_ranges() {
        use crate::board::tof::{Range, RangeStatus};
        let b = body();
        let inside = |reading, value: i32| {
            let c = channel(&b, reading);
            (i32::from(c.min)..=i32::from(c.max)).contains(&value)
        };
        let lsb = Calibration::for_config(&POWER_MONITOR)
            .map(|c| i64::from(c.current_lsb_ua))
            .unwrap_or(0);
        let ma = |raw: i16| (i64::from(raw) * lsb / 1000) as i32;
        assert!(inside(Reading::BatteryMilliamps, ma(i16::MIN)));
        assert!(inside(Reading::BatteryMilliamps, ma(i16::MAX)));
        let wild = Range {
            mm: u16::MAX,
            status: RangeStatus::Valid,
        };
        let mm = wild.mm_or(tof::regs::MAX_RANGE_MM);
        assert!(inside(Reading::RangeMm(0), i32::from(mm)));
        for level in [0, crate::board::adc::LEVEL_MAX] {
            assert!(inside(Reading::Light(1), i32::from(level)));
            assert!(inside(Reading::Sound, i32::from(level)));
        }
        for t in [T_MIN, T_MAX] {
            assert!(inside(Reading::Temperature(0), i32::from(t)));
        }
        for n in [0, 1] {
            assert!(inside(Reading::Infrared(n), 0));
            assert!(inside(
                Reading::Infrared(n),
                i32::from(IR_RECEIVER.span_deci_db)
            ));
        }
        assert!(inside(Reading::Bump(0), 0) && inside(Reading::Bump(0), 1));
        assert!(inside(Reading::RfPower, -127) && inside(Reading::RfPower, 0));
    }

    #[test]
    fn ranges_photodiodes_and_infrared_receivers_are_told_apart_by_mount() {
        let b = body();
        let mounts = [0, 1, 2].map(|n| channel(&b, Reading::RangeMm(n)).mount_deg);
        assert_eq!(mounts, [30, 0, -30]);
        assert_eq!(channel(&b, Reading::Light(0)).mount_deg, 45);
        assert_eq!(channel(&b, Reading::Light(1)).mount_deg, -45);
        assert_eq!(channel(&b, Reading::Infrared(0)).mount_deg, 40);
        assert_eq!(channel(&b, Reading::Infrared(1)).mount_deg, -40);
        assert_eq!(channel(&b, Reading::Infrared(1)).kind, kinds::INFRARED);
    }

    #[test]
    fn no_two_channels_share_a_descriptor() {
        let b = body();
        let key = |s: &SensorChannel| (s.kind, s.min, s.max, s.rate_hz, s.mount_deg, s.place_bins);
        let sensors = &b.schema.sensors;
        for (i, a) in sensors.iter().enumerate() {
            for (j, other) in sensors.iter().enumerate().skip(i + 1) {
                assert_ne!(key(a), key(other), "channels {i} and {j}");
            }
        }
    }

    #[test]
    fn only_slow_exteroceptive_channels_feed_place_cells() {
        let b = body();
        for (i, s) in b.schema.sensors.iter().enumerate() {
            let slow = matches!(
                b.wiring.sensor(i),
                Some(Reading::Light(_) | Reading::Infrared(_) | Reading::RfPower)
            );
            assert_eq!(s.place_bins > 0, slow, "channel {i}");
            assert!(s.place_bins == 0 || (5..=6).contains(&s.place_bins));
        }
    }

    #[test]
    fn motors_drift_forward_and_leds_do_not() {
        let b = body();
        for (i, a) in b.schema.actuators.iter().enumerate() {
            match b.wiring.actuator(i) {
                Some(Output::Motor(_)) => {
                    assert_eq!(a.kind, kinds::MOTOR);
                    assert_eq!(a.drift, MOTOR_DRIFT);
                    assert!(a.energy_cost > Fx::ZERO && a.energy_cost < Fx::lit("0.001"));
                }
                Some(Output::Led(_)) => {
                    assert_eq!(a.kind, kinds::LED);
                    assert_eq!(a.drift, Fx::ZERO);
                    assert!(a.energy_cost < b.schema.actuators[0].energy_cost);
                }
                None => panic!("actuator {i} unwired"),
            }
        }
    }

    #[test]
    fn names_fit_and_say_what_they_are() {
        let b = body();
        assert_eq!(b.schema.sensors[0].name.as_str(), "battery_mv");
        assert_eq!(b.schema.actuators[1].name.as_str(), "motor_r");
        assert_eq!(name("a_name_longer_than_sixteen").len(), 16);
    }
}
