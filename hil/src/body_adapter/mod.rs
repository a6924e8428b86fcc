//! The body adapter: the reference board's parts, virtual, between the
//! twin's physical readings and the firmware's sensor and action frames.
//!
//! Each tick:
//! 1. [`BodyAdapter::present`] hands this tick's physical readings (volts,
//!    amps, metres, m/s², rad/s, lux, mW/m², dBm, dB SPL, °C, switch) to the
//!    virtual parts of [`crate::peripherals`]. Non-finite values are replaced
//!    by the part's rest value, values outside a part's span saturate as
//!    the part does, and each such twin channel is counted once per frame
//!    ([`BodyAdapter::clamped_inputs`]);
//! 2. [`BodyAdapter::sample`] runs the firmware's own drivers
//!    (`board::Ina219`, `Mpu6050`, three `Tof`, two `Photodiode`, two
//!    `IrReceiver`, `LinearTemperature`, `Microphone`, `Bumper`) over those
//!    parts and
//!    turns their outputs into a [`SensorFrame`] through the body's
//!    [`BoardWiring`], with [`compose_frame`], a plain function, so a serial
//!    backend that sends what `sample` returns sends exactly what the
//!    native path feeds;
//! 3. [`BodyAdapter::actuate`] routes the organism's [`ActionFrame`]
//!    through the wiring into the firmware's `HBridge` and `RgbLed` drivers
//!    and reads back, from the virtual PWM pins, what the twin applies.
//!
//! The twin owns the phenomenon (noise, bias, shadowing); this module owns
//! the part: quantisation, saturation, latency, register encodings, and the
//! clamping of bad values.
//!
//! What it must not know: the organism's internals, ground truth, the
//! lockstep clock (time is the tick passed in), or anything random.
//!
//! Invariants:
//! - no method panics on any input: any `f32` in any frame length, any
//!   action counts, any channel index;
//! - every count of a returned frame lies inside its schema channel's
//!   `min..=max` (counts past the active channels are 0);
//! - nothing non-finite reaches a register;
//! - the same calls give the same frames, bit for bit (float arithmetic is
//!   basic IEEE operations, the power and log laws go through the twin's
//!   portable `detmath`).
//!
//! Board choices the firmware does not fix, made here and named as
//! constants: a 12-bit ADC at 2500 mV full scale (the ESP32-C3 at 11 dB),
//! 12-bit PWM, ToF sensors moved to [`TOF_ADDRESSES`] one at a time with
//! XSHUT (as a board with three VL53L1X must), MCP9700A chassis sensor,
//! infrared receivers with a 0.1 mW/m² threshold ([`FrontEnd`]),
//! slow-decay DRV8833 bridges, common-cathode LED.
//!
//! One file per job: `inputs` (the board's one input table), `channel_map`
//! (which twin channel feeds which reading), `parts` (virtual parts, drivers,
//! boot, presentation), `frame` (frame composition), `error`; this file
//! holds the adapter that ties them together and what it counts.

mod channel_map;
mod error;
mod frame;
mod inputs;
mod parts;
#[cfg(test)]
mod tests;

pub use channel_map::ChannelMap;
pub use error::AdapterError;
pub use frame::{FrameReport, compose_frame, dead_count};
pub use parts::{
    ADC_BITS, ADC_FULL_SCALE_MV, FrontEnd, Latency, PWM_MAX_DUTY, TEMPERATURE_SENSOR,
    TEMPERATURE_SPAN_C, TOF_ADDRESSES,
};

use emergent_firmware::board::{BoardWiring, Output, Reading, Sample};
use emergent_firmware::frame::{ActionFrame, SensorFrame};
use emergent_firmware::schema::BodySchema;
use emergent_twin::world::{ActuatorCommand, ChannelInfo};

use crate::peripherals::VirtualPwm;
use inputs::{BoardInput, INPUT_COUNT, INPUTS, supported_readings};
use parts::{Drivers, Parts, boot};

/// Sensor channels of the native build: the reference body's.
pub const SENSORS: usize = emergent_firmware::board::reference::SENSORS;
/// Actuator channels of the native build: the reference body's.
pub const ACTUATORS: usize = emergent_firmware::board::reference::ACTUATORS;

/// What the adapter has had to correct, since construction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdapterStats {
    /// Twin values that were NaN or infinite (any channel).
    pub non_finite: u64,
    /// Finite twin values outside the span of the part they feed.
    pub out_of_span: u64,
    /// Mapped twin values missing from a frame that was too short.
    pub missing: u64,
    /// Driver reads that failed (the channel then keeps its last count).
    pub driver_errors: u64,
    /// Frame counts pulled back into their schema range.
    pub out_of_schema: u64,
    /// Samples the wiring had no channel for (readings the body does not use).
    pub unwired_samples: u64,
}

impl AdapterStats {
    /// Bad input values clamped at the boundary: non-finite, out of span,
    /// missing. Each twin channel counts at most once per frame.
    pub fn clamped_inputs(&self) -> u64 {
        self.non_finite + self.out_of_span + self.missing
    }
}

/// The reference board, virtual, for one body.
#[derive(Debug)]
pub struct BodyAdapter {
    parts: Parts,
    drivers: Drivers,
    wiring: BoardWiring<SENSORS, ACTUATORS>,
    ranges: Vec<(i16, i16)>,
    /// Twin channel index per entry of `INPUTS`, if any.
    sources: [Option<usize>; INPUT_COUNT],
    twin_channels: usize,
    front_end: FrontEnd,
    masked: [bool; SENSORS],
    frame: SensorFrame<SENSORS>,
    stats: AdapterStats,
}

impl BodyAdapter {
    /// An adapter for the body `schema`/`wiring`, fed by `twin_channels`
    /// ([`World::channels`](emergent_twin::world::World::channels)) through
    /// [`ChannelMap::reference`] and the default [`FrontEnd`].
    ///
    /// # Errors
    /// See [`BodyAdapter::with_map`].
    pub fn new(
        twin_channels: &[ChannelInfo],
        schema: &BodySchema<SENSORS, ACTUATORS>,
        wiring: &BoardWiring<SENSORS, ACTUATORS>,
    ) -> Result<Self, AdapterError> {
        Self::with_map(
            twin_channels,
            schema,
            wiring,
            &ChannelMap::reference(),
            FrontEnd::default(),
        )
    }

    /// An adapter with an explicit reading → twin channel map and front end.
    ///
    /// # Errors
    /// [`AdapterError::Wiring`] if the wiring does not check against the
    /// schema; [`AdapterError::UnsupportedReading`] /
    /// [`AdapterError::UnsupportedOutput`] for parts the reference board
    /// lacks; [`AdapterError::UnmappedReading`],
    /// [`AdapterError::MissingTwinChannel`] and [`AdapterError::WrongUnit`]
    /// when a wired reading cannot be fed; [`AdapterError::Boot`] if a
    /// driver refuses its virtual part.
    pub fn with_map(
        twin_channels: &[ChannelInfo],
        schema: &BodySchema<SENSORS, ACTUATORS>,
        wiring: &BoardWiring<SENSORS, ACTUATORS>,
        map: &ChannelMap,
        front_end: FrontEnd,
    ) -> Result<Self, AdapterError> {
        wiring.check(schema).map_err(|e| AdapterError::Wiring {
            detail: format!("{e:?}"),
        })?;
        for channel in 0..schema.actuators.len() {
            match wiring.actuator(channel) {
                Some(Output::Motor(n)) if n < 2 => {}
                Some(Output::Led(_)) | None => {}
                Some(other) => {
                    return Err(AdapterError::UnsupportedOutput {
                        channel,
                        output: format!("{other:?}"),
                    });
                }
            }
        }
        let available = || {
            twin_channels
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut sources = [None; INPUT_COUNT];
        // Every mapped reading the twin has is fed, wired or not (an
        // unwired part still converts); wired readings must resolve.
        for (slot, input) in sources.iter_mut().zip(&INPUTS) {
            let reading = input.reading;
            let Some(name) = map.get(reading) else {
                continue;
            };
            let Some(index) = twin_channels.iter().position(|c| c.name == name) else {
                continue;
            };
            let found = twin_channels[index].unit;
            if found != input.unit {
                return Err(AdapterError::WrongUnit {
                    twin_channel: name.to_owned(),
                    reading: format!("{reading:?}"),
                    expected: format!("{:?}", input.unit),
                    found: format!("{found:?}"),
                });
            }
            *slot = Some(index);
        }
        for (channel, sensor) in schema.sensors.iter().enumerate() {
            let Some(reading) = wiring.sensor(channel) else {
                continue;
            };
            let name = sensor.name.as_str().to_owned();
            if BoardInput::of(reading).is_none() {
                return Err(AdapterError::UnsupportedReading {
                    channel,
                    name,
                    reading: format!("{reading:?}"),
                    supported: supported_readings(),
                });
            }
            let Some(twin_channel) = map.get(reading) else {
                return Err(AdapterError::UnmappedReading {
                    channel,
                    name,
                    reading: format!("{reading:?}"),
                    mapped: map
                        .entries()
                        .map(|(r, _)| format!("{r:?}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            };
            if !twin_channels.iter().any(|c| c.name == twin_channel) {
                return Err(AdapterError::MissingTwinChannel {
                    reading: format!("{reading:?}"),
                    channel,
                    name,
                    twin_channel: twin_channel.to_owned(),
                    available: available(),
                });
            }
        }
        let parts = Parts::new(front_end.latency);
        let drivers = boot(&parts)?;
        let mut adapter = Self {
            parts,
            drivers,
            wiring: *wiring,
            ranges: schema.sensors.iter().map(|s| (s.min, s.max)).collect(),
            sources,
            twin_channels: twin_channels.len(),
            front_end,
            masked: [false; SENSORS],
            frame: SensorFrame::zeroed(0),
            stats: AdapterStats::default(),
        };
        // Until the first presentation, every part sits at rest and every
        // channel reads inside its range.
        let (frame, _) = compose_frame(
            &adapter.wiring,
            &adapter.ranges,
            &adapter.masked,
            &SensorFrame::zeroed(0),
            &[],
            0,
        );
        adapter.frame = frame;
        Ok(adapter)
    }

    /// The twin channel index feeding each firmware reading, for reports.
    pub fn sources(&self) -> impl Iterator<Item = (Reading, Option<usize>)> + '_ {
        INPUTS
            .iter()
            .zip(&self.sources)
            .map(|(i, s)| (i.reading, *s))
    }

    /// Presents this tick's physical readings to the virtual parts.
    ///
    /// A NaN or infinite value is replaced by its part's rest value; a
    /// value outside its part's span saturates as the part does; a value
    /// missing from a short frame reads as rest. Each is counted once per
    /// twin channel per frame, whichever parts it feeds. Values of channels
    /// no part reads are counted only when non-finite.
    pub fn present(&mut self, frame: &emergent_twin::world::SensorFrame) {
        let width = self.twin_channels.max(frame.values.len());
        let mut bad = vec![false; width];
        for (flag, v) in bad.iter_mut().zip(&frame.values) {
            if !v.is_finite() {
                *flag = true;
                self.stats.non_finite += 1;
            }
        }
        let mut out_of_span = vec![false; width];
        let mut missing = vec![false; width];
        let mut values = [0f32; INPUT_COUNT];
        for (k, input) in INPUTS.iter().enumerate() {
            values[k] = match self.sources[k] {
                None => input.rest(),
                Some(i) => match frame.values.get(i) {
                    Some(v) if v.is_finite() => *v,
                    Some(_) => input.rest(),
                    None => {
                        missing[i] = true;
                        input.rest()
                    }
                },
            };
        }
        let spans = self.parts.present(&values, &self.front_end);
        for (k, out) in spans.iter().enumerate() {
            if let Some(i) = self.sources[k]
                && *out
                && !bad[i]
                && !missing[i]
            {
                out_of_span[i] = true;
            }
        }
        self.stats.out_of_span += out_of_span.iter().filter(|f| **f).count() as u64;
        self.stats.missing += missing.iter().filter(|f| **f).count() as u64;
    }

    /// Runs the firmware's drivers against the virtual parts and fills this
    /// tick's sensor frame through the wiring (see [`compose_frame`]). A ToF
    /// sensor with no new measurement, or a failed read, leaves its channel
    /// at its previous count.
    pub fn sample(&mut self, tick: u32) -> SensorFrame<SENSORS> {
        let samples = self.read_drivers();
        let (frame, report) = compose_frame(
            &self.wiring,
            &self.ranges,
            &self.masked,
            &self.frame,
            &samples,
            tick,
        );
        self.stats.out_of_schema += u64::from(report.out_of_schema);
        self.stats.unwired_samples += u64::from(report.unwired);
        self.frame = frame;
        frame
    }

    /// One read of every driver, in the board's order: the samples
    /// [`sample`](Self::sample) composes. Reading advances the parts (a ToF
    /// result is acknowledged), so call one or the other per tick.
    pub fn read_drivers(&mut self) -> Vec<Sample> {
        let (samples, errors) = self.drivers.read(&self.parts);
        self.stats.driver_errors += errors;
        samples
    }

    /// Routes `action` through the wiring and the firmware's motor and LED
    /// drivers into the virtual PWM pins, and reads back what the twin
    /// should apply.
    ///
    /// Motor duty is `IN1 − IN2` as fractions of the PWM period: the
    /// fraction of each cycle the bridge drives forward minus the fraction
    /// it drives in reverse, which for the DRV8833 table gives `+s` forward
    /// and `−s` reverse in either decay mode (edge-aligned PWM). The LED
    /// level is the brightest colour's duty: the twin models one emitter.
    pub fn actuate(&mut self, action: &ActionFrame<ACTUATORS>) -> ActuatorCommand {
        self.drivers.actuate(&self.wiring.route(action));
        self.command()
    }

    /// What the PWM pins say now, as the twin's actuator command.
    pub fn command(&self) -> ActuatorCommand {
        let duty =
            |pins: &[VirtualPwm; 2]| (pins[0].fraction() - pins[1].fraction()).clamp(-1.0, 1.0);
        let led = self
            .parts
            .led_pins
            .iter()
            .map(VirtualPwm::fraction)
            .fold(0.0f32, f32::max);
        ActuatorCommand {
            left_duty: duty(&self.parts.motor_pins[0]),
            right_duty: duty(&self.parts.motor_pins[1]),
            led_level: led.clamp(0.0, 1.0),
        }
    }

    /// Kills (or revives) sensor channel `channel` at the adapter: while
    /// masked it reads [`dead_count`] of its range, a fixed value, as a
    /// part that has died does. An index past the build's channels is
    /// ignored.
    pub fn set_masked(&mut self, channel: usize, masked: bool) {
        if let Some(m) = self.masked.get_mut(channel) {
            *m = masked;
        }
    }

    /// Whether `channel` is masked.
    pub fn is_masked(&self, channel: usize) -> bool {
        self.masked.get(channel).copied().unwrap_or(false)
    }

    /// Bad input values clamped at the boundary so far (see
    /// [`AdapterStats::clamped_inputs`]).
    pub fn clamped_inputs(&self) -> u64 {
        self.stats.clamped_inputs()
    }

    /// Everything the adapter has had to correct.
    pub fn stats(&self) -> AdapterStats {
        self.stats
    }

    /// The wiring in use.
    pub fn wiring(&self) -> &BoardWiring<SENSORS, ACTUATORS> {
        &self.wiring
    }

    /// The active sensor channels' `(min, max)`, by schema index.
    pub fn ranges(&self) -> &[(i16, i16)] {
        &self.ranges
    }

    /// Which channels are masked, by schema index.
    pub fn masks(&self) -> &[bool; SENSORS] {
        &self.masked
    }

    /// The frame the last [`sample`](Self::sample) returned.
    pub fn last_frame(&self) -> &SensorFrame<SENSORS> {
        &self.frame
    }

    /// A brownout and recovery: every part loses its registers, and the
    /// board's boot sequence runs again (the INA219 re-calibrated, the IMU
    /// woken, the ToF sensors re-addressed). The adapter's last frame is
    /// kept: the next [`sample`](Self::sample) refreshes every channel
    /// whose part has a new reading.
    ///
    /// # Errors
    /// [`AdapterError::Boot`] if a driver refuses its part (never for the
    /// virtual parts as built).
    pub fn power_cycle(&mut self) -> Result<(), AdapterError> {
        self.parts.ina.lock().power_cycle();
        self.parts.imu.lock().power_cycle();
        self.drivers = boot(&self.parts)?;
        Ok(())
    }
}
