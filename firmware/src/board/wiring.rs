//! The board's wiring table: which driver output feeds which sensor channel,
//! and which actuator channel drives which output.
//!
//! The table is data, sized by the build maxima `S` and `A`, and lives
//! outside the core: the organism only ever sees the resulting
//! [`SensorFrame`] and answers with an [`ActionFrame`]. Permuting channels
//! is a change to this table (and the schema), never to code.
//!
//! What it must not know: registers, buses or pins (the drivers do that),
//! and what the organism does with a channel.
//!
//! Invariants:
//! - filling a frame never panics: every `i32` sample saturates into `i16`
//!   and the saturations are counted in a [`FillReport`];
//! - samples with no wired channel are counted, not dropped silently;
//! - a channel with no sample this tick keeps its previous count in
//!   [`BoardWiring::fill`] (slow sensors hold their last value), and reads 0
//!   in a fresh [`BoardWiring::sensor_frame`];
//! - routing visits each actuator channel once, in index order; an output is
//!   wired to at most one actuator channel.
//!
//! One tick on the board side, with the reference body:
//!
//! ```
//! use emergent_firmware::board::{Reading, Sample, reference_body};
//! use emergent_firmware::frame::ActionFrame;
//!
//! let body = reference_body::<16, 5>().expect("the reference body fits 16/5");
//! let frame = body
//!     .wiring
//!     .sensor_frame(42, &[Sample::new(Reading::BatteryMillivolts, 3900)]);
//! assert_eq!(frame.counts[0], 3900);
//!
//! let action = ActionFrame {
//!     counts: [200, 180, 0, 0, 500],
//!     ..ActionFrame::zeroed(42)
//! };
//! let commands = body.wiring.route(&action);
//! assert_eq!(commands.motors[..2], [200, 180]);
//! assert_eq!(commands.led, [0, 0, 500]);
//! ```

use crate::board::ina219::PowerSample;
use crate::board::mpu6050::ImuSample;
use crate::board::tof::Range;
use crate::frame::{ActionFrame, SensorFrame};
use crate::schema::BodySchema;

pub use crate::board::led::Colour;

/// A body axis: x forward, y left, z up (right-handed, as REP 103).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Axis {
    /// Forward.
    X,
    /// Left.
    Y,
    /// Up.
    Z,
}

impl Axis {
    /// 0, 1, 2 for x, y, z.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// One output of the board's drivers, in the driver's own counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reading {
    /// Battery voltage, mV (power monitor).
    BatteryMillivolts,
    /// Battery current, mA, positive while discharging (power monitor).
    BatteryMilliamps,
    /// Acceleration along a body axis, raw IMU counts.
    Accel(Axis),
    /// Angular rate about a body axis, raw IMU counts.
    Gyro(Axis),
    /// IMU die temperature, 0.1 °C.
    ImuTemperature,
    /// Range of ToF sensor `n`, mm.
    RangeMm(u8),
    /// Light level of photodiode `n`, per mille of ADC full scale.
    Light(u8),
    /// Temperature sensor `n`, 0.1 °C.
    Temperature(u8),
    /// The MCU's own die temperature, 0.1 °C.
    McuTemperature,
    /// Bump switch `n`: 1 pressed, 0 released.
    Bump(u8),
    /// Received radio power, dBm.
    RfPower,
    /// Microphone level, per mille of ADC full scale.
    Sound,
    /// Infrared carrier strength at receiver `n`, 0.1 dB above its threshold.
    Infrared(u8),
}

/// One output the actuator channels can drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Output {
    /// Drive motor `n` (`0..MAX_MOTORS`), command −1000..=1000.
    Motor(u8),
    /// One colour of the status LED, level 0..=1000.
    Led(Colour),
}

/// Motors a [`BoardCommands`] can carry.
pub const MAX_MOTORS: usize = 4;

/// One driver reading for this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sample {
    /// Which output it is.
    pub reading: Reading,
    /// Its value in the driver's counts (saturated into `i16` on the way in).
    pub value: i32,
}

impl Sample {
    /// A sample of `reading`.
    pub const fn new(reading: Reading, value: i32) -> Self {
        Self { reading, value }
    }

    /// Battery voltage and current from one power-monitor sample.
    pub fn from_power(s: &PowerSample) -> [Sample; 2] {
        [
            Self::new(Reading::BatteryMillivolts, i32::from(s.bus_mv)),
            Self::new(Reading::BatteryMilliamps, s.current_ma),
        ]
    }

    /// The seven IMU values, with chip axes taken as body axes (the
    /// reference board mounts the IMU x forward, z up).
    pub fn from_imu(s: &ImuSample) -> [Sample; 7] {
        let axis = [Axis::X, Axis::Y, Axis::Z];
        let a = |i: usize| Self::new(Reading::Accel(axis[i]), i32::from(s.accel[i]));
        let g = |i: usize| Self::new(Reading::Gyro(axis[i]), i32::from(s.gyro[i]));
        [
            a(0),
            a(1),
            a(2),
            g(0),
            g(1),
            g(2),
            Self::new(
                Reading::ImuTemperature,
                i32::from(s.temperature_deci_celsius()),
            ),
        ]
    }

    /// ToF sensor `n`'s range, with unusable results read as `no_target_mm`.
    pub fn from_range(n: u8, range: &Range, no_target_mm: u16) -> Sample {
        Self::new(Reading::RangeMm(n), i32::from(range.mm_or(no_target_mm)))
    }
}

/// What a [`BoardWiring::fill`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FillReport {
    /// Channel counts written.
    pub written: u16,
    /// Of those, how many saturated at `i16::MIN` or `i16::MAX`.
    pub saturated: u16,
    /// Samples whose reading no channel is wired to.
    pub unmapped: u16,
}

/// Motor and LED commands for one tick, ready for the drivers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoardCommands {
    /// Motor commands by motor index, −1000..=1000 (0 where unwired).
    pub motors: [i16; MAX_MOTORS],
    /// LED levels by [`Colour::index`], 0..=1000 (0 where unwired).
    pub led: [i16; 3],
}

/// Why a wiring was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WiringError {
    /// A channel index at or past the build maximum.
    ChannelOutOfRange {
        /// The index asked for.
        channel: u16,
    },
    /// `Output::Motor(n)` with `n >= MAX_MOTORS`.
    NoSuchMotor {
        /// The motor index asked for.
        motor: u8,
    },
    /// The output is already driven by another actuator channel.
    OutputWiredTwice {
        /// The channel already driving it.
        channel: u16,
    },
    /// A sensor channel of the schema has no reading wired.
    UnwiredSensor {
        /// Its index.
        channel: u16,
    },
    /// An actuator channel of the schema has no output wired.
    UnwiredActuator {
        /// Its index.
        channel: u16,
    },
    /// A sensor is wired past the schema's active channels.
    SensorBeyondSchema {
        /// Its index.
        channel: u16,
    },
    /// An actuator is wired past the schema's active channels.
    ActuatorBeyondSchema {
        /// Its index.
        channel: u16,
    },
}

fn index16(i: usize) -> u16 {
    u16::try_from(i).unwrap_or(u16::MAX)
}

/// `value` in `i16`, and whether it had to saturate.
fn saturate(value: i32) -> (i16, bool) {
    match i16::try_from(value) {
        Ok(v) => (v, false),
        Err(_) if value < 0 => (i16::MIN, true),
        Err(_) => (i16::MAX, true),
    }
}

/// The wiring table: sensor channel → reading, actuator channel → output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoardWiring<const S: usize, const A: usize> {
    sensors: [Option<Reading>; S],
    actuators: [Option<Output>; A],
}

impl<const S: usize, const A: usize> Default for BoardWiring<S, A> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const S: usize, const A: usize> BoardWiring<S, A> {
    /// Nothing wired.
    pub const fn new() -> Self {
        Self {
            sensors: [None; S],
            actuators: [None; A],
        }
    }

    /// Feeds sensor channel `channel` from `reading`, replacing what fed it.
    /// One reading may feed several channels.
    pub fn wire_sensor(&mut self, channel: usize, reading: Reading) -> Result<(), WiringError> {
        let slot = self
            .sensors
            .get_mut(channel)
            .ok_or(WiringError::ChannelOutOfRange {
                channel: index16(channel),
            })?;
        *slot = Some(reading);
        Ok(())
    }

    /// Lets actuator channel `channel` drive `output`, replacing what it
    /// drove. An output already driven by another channel is refused.
    pub fn wire_actuator(&mut self, channel: usize, output: Output) -> Result<(), WiringError> {
        if let Output::Motor(motor) = output
            && usize::from(motor) >= MAX_MOTORS
        {
            return Err(WiringError::NoSuchMotor { motor });
        }
        if channel >= A {
            return Err(WiringError::ChannelOutOfRange {
                channel: index16(channel),
            });
        }
        if let Some(other) = self
            .actuators
            .iter()
            .enumerate()
            .position(|(i, o)| i != channel && *o == Some(output))
        {
            return Err(WiringError::OutputWiredTwice {
                channel: index16(other),
            });
        }
        self.actuators[channel] = Some(output);
        Ok(())
    }

    /// What feeds sensor channel `channel`.
    pub fn sensor(&self, channel: usize) -> Option<Reading> {
        self.sensors.get(channel).copied().flatten()
    }

    /// What actuator channel `channel` drives.
    pub fn actuator(&self, channel: usize) -> Option<Output> {
        self.actuators.get(channel).copied().flatten()
    }

    /// The first sensor channel fed by `reading`.
    pub fn sensor_channel(&self, reading: Reading) -> Option<usize> {
        self.sensors.iter().position(|r| *r == Some(reading))
    }

    /// The actuator channel driving `output`.
    pub fn actuator_channel(&self, output: Output) -> Option<usize> {
        self.actuators.iter().position(|o| *o == Some(output))
    }

    /// Checks the table against a schema: every active channel wired, none
    /// wired past the active counts.
    pub fn check(&self, schema: &BodySchema<S, A>) -> Result<(), WiringError> {
        let active = schema.sensors.len();
        for (i, r) in self.sensors.iter().enumerate() {
            match (i < active, r.is_some()) {
                (true, false) => {
                    return Err(WiringError::UnwiredSensor {
                        channel: index16(i),
                    });
                }
                (false, true) => {
                    return Err(WiringError::SensorBeyondSchema {
                        channel: index16(i),
                    });
                }
                _ => {}
            }
        }
        let active = schema.actuators.len();
        for (i, o) in self.actuators.iter().enumerate() {
            match (i < active, o.is_some()) {
                (true, false) => {
                    return Err(WiringError::UnwiredActuator {
                        channel: index16(i),
                    });
                }
                (false, true) => {
                    return Err(WiringError::ActuatorBeyondSchema {
                        channel: index16(i),
                    });
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Writes `samples` into `frame`'s counts by the table, saturating into
    /// `i16`. Channels without a sample keep their count. Work is bounded by
    /// `samples.len() · S` comparisons.
    pub fn fill(&self, frame: &mut SensorFrame<S>, samples: &[Sample]) -> FillReport {
        let mut report = FillReport::default();
        for sample in samples {
            let mut mapped = false;
            for (count, wired) in frame.counts.iter_mut().zip(&self.sensors) {
                if *wired == Some(sample.reading) {
                    let (value, clamped) = saturate(sample.value);
                    *count = value;
                    mapped = true;
                    report.written = report.written.saturating_add(1);
                    if clamped {
                        report.saturated = report.saturated.saturating_add(1);
                    }
                }
            }
            if !mapped {
                report.unmapped = report.unmapped.saturating_add(1);
            }
        }
        report
    }

    /// A fresh frame at `tick` from `samples`; unsampled channels read 0.
    pub fn sensor_frame(&self, tick: u32, samples: &[Sample]) -> SensorFrame<S> {
        let mut frame = SensorFrame::zeroed(tick);
        self.fill(&mut frame, samples);
        frame
    }

    /// Calls `drive` once per wired actuator channel, in index order, with
    /// its output and count.
    pub fn route_each(&self, action: &ActionFrame<A>, mut drive: impl FnMut(Output, i16)) {
        for (output, &count) in self.actuators.iter().zip(&action.counts) {
            if let Some(output) = *output {
                drive(output, count);
            }
        }
    }

    /// The action frame as motor and LED commands.
    pub fn route(&self, action: &ActionFrame<A>) -> BoardCommands {
        let mut commands = BoardCommands::default();
        self.route_each(action, |output, count| match output {
            Output::Motor(n) => {
                if let Some(slot) = commands.motors.get_mut(usize::from(n)) {
                    *slot = count;
                }
            }
            Output::Led(colour) => commands.led[colour.index()] = count,
        });
        commands
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::board::tof::RangeStatus;

    fn small() -> BoardWiring<4, 3> {
        let mut w = BoardWiring::new();
        w.wire_sensor(0, Reading::BatteryMillivolts).expect("fits");
        w.wire_sensor(1, Reading::RangeMm(0)).expect("fits");
        w.wire_sensor(2, Reading::Accel(Axis::Z)).expect("fits");
        w.wire_actuator(0, Output::Motor(1)).expect("fits");
        w.wire_actuator(1, Output::Motor(0)).expect("fits");
        w.wire_actuator(2, Output::Led(Colour::Blue)).expect("fits");
        w
    }

    #[test]
    fn samples_land_in_their_wired_channels() {
        let w = small();
        let frame = w.sensor_frame(
            7,
            &[
                Sample::new(Reading::Accel(Axis::Z), -16384),
                Sample::new(Reading::BatteryMillivolts, 3700),
                Sample::new(Reading::RangeMm(0), 250),
            ],
        );
        assert_eq!(frame.tick, 7);
        assert_eq!(frame.counts, [3700, 250, -16384, 0]);
    }

    #[test]
    fn out_of_range_values_saturate_and_are_counted() {
        let w = small();
        let mut frame = SensorFrame::zeroed(0);
        let report = w.fill(
            &mut frame,
            &[
                Sample::new(Reading::BatteryMillivolts, 40_000),
                Sample::new(Reading::Accel(Axis::Z), i32::MIN),
                Sample::new(Reading::RangeMm(0), 32_767),
            ],
        );
        assert_eq!(frame.counts[..3], [i16::MAX, 32_767, i16::MIN]);
        assert_eq!(
            report,
            FillReport {
                written: 3,
                saturated: 2,
                unmapped: 0
            }
        );
    }

    #[test]
    fn unwired_samples_are_counted_and_unsampled_channels_hold() {
        let w = small();
        let mut frame = SensorFrame::zeroed(0);
        frame.counts[1] = 999;
        let report = w.fill(
            &mut frame,
            &[
                Sample::new(Reading::Sound, 5),
                Sample::new(Reading::BatteryMillivolts, 3600),
            ],
        );
        assert_eq!(frame.counts[1], 999);
        assert_eq!(report.unmapped, 1);
        assert_eq!(report.written, 1);
    }

    #[test]
    fn one_reading_may_feed_two_channels() {
        let mut w = small();
        w.wire_sensor(3, Reading::BatteryMillivolts).expect("fits");
        let frame = w.sensor_frame(0, &[Sample::new(Reading::BatteryMillivolts, 4100)]);
        assert_eq!((frame.counts[0], frame.counts[3]), (4100, 4100));
    }

    #[test]
    fn actions_route_to_motors_and_led_by_the_table() {
        let w = small();
        let action = ActionFrame {
            counts: [-300, 800, 650],
            ..ActionFrame::zeroed(3)
        };
        let c = w.route(&action);
        assert_eq!(c.motors, [800, -300, 0, 0]);
        assert_eq!(c.led, [0, 0, 650]);
        let mut seen = [None; 3];
        let mut n = 0;
        w.route_each(&action, |o, v| {
            seen[n] = Some((o, v));
            n += 1;
        });
        assert_eq!(seen[0], Some((Output::Motor(1), -300)));
        assert_eq!(n, 3);
    }

    #[test]
    fn bad_wirings_are_refused() {
        let mut w = small();
        assert_eq!(
            w.wire_sensor(4, Reading::Sound),
            Err(WiringError::ChannelOutOfRange { channel: 4 })
        );
        assert_eq!(
            w.wire_actuator(3, Output::Led(Colour::Red)),
            Err(WiringError::ChannelOutOfRange { channel: 3 })
        );
        assert_eq!(
            w.wire_actuator(0, Output::Motor(4)),
            Err(WiringError::NoSuchMotor { motor: 4 })
        );
        assert_eq!(
            w.wire_actuator(2, Output::Motor(0)),
            Err(WiringError::OutputWiredTwice { channel: 1 })
        );
        // Rewiring a channel to what it already drives is fine.
        assert_eq!(w.wire_actuator(1, Output::Motor(0)), Ok(()));
    }

    #[test]
    fn check_finds_gaps_and_strays_against_the_schema() {
        use crate::schema::{ActuatorChannel, SensorChannel};
        let w = small();
        let mut schema = BodySchema::<4, 3>::empty();
        let sensor = SensorChannel {
            name: Default::default(),
            kind: crate::board::kinds::VOLTAGE,
            min: 0,
            max: 1,
            rate_hz: 1,
            mount_deg: 0,
            place_bins: 0,
        };
        let actuator = ActuatorChannel {
            name: Default::default(),
            kind: crate::board::kinds::MOTOR,
            min: -1,
            max: 1,
            rate_limit: 1,
            safe_min: -1,
            safe_max: 1,
            energy_cost: crate::fixed_point::ZERO,
            fatigue_cost: crate::fixed_point::ZERO,
            drift: crate::fixed_point::ZERO,
        };
        for _ in 0..2 {
            schema.sensors.push(sensor.clone()).expect("fits");
        }
        for _ in 0..3 {
            schema.actuators.push(actuator.clone()).expect("fits");
        }
        assert_eq!(
            w.check(&schema),
            Err(WiringError::SensorBeyondSchema { channel: 2 })
        );
        schema.sensors.push(sensor.clone()).expect("fits");
        assert_eq!(w.check(&schema), Ok(()));
        schema.sensors.push(sensor).expect("fits");
        assert_eq!(
            w.check(&schema),
            Err(WiringError::UnwiredSensor { channel: 3 })
        );
    }

    #[test]
    fn driver_outputs_become_samples() {
        let p = PowerSample {
            bus_mv: 3800,
            current_ma: -250,
            overflow: false,
        };
        assert_eq!(
            Sample::from_power(&p),
            [
                Sample::new(Reading::BatteryMillivolts, 3800),
                Sample::new(Reading::BatteryMilliamps, -250)
            ]
        );
        let imu = ImuSample {
            accel: [1, 2, 3],
            temperature_raw: 0,
            gyro: [4, 5, 6],
        };
        let s = Sample::from_imu(&imu);
        assert_eq!(s[2], Sample::new(Reading::Accel(Axis::Z), 3));
        assert_eq!(s[5], Sample::new(Reading::Gyro(Axis::Z), 6));
        assert_eq!(s[6], Sample::new(Reading::ImuTemperature, 365));
        let far = Range {
            mm: 17,
            status: RangeStatus::OutOfBounds,
        };
        assert_eq!(
            Sample::from_range(2, &far, 4000),
            Sample::new(Reading::RangeMm(2), 4000)
        );
    }
}
