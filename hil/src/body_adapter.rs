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

use crate::peripherals::adc::AdcInput;
use crate::peripherals::{
    Shared, VirtualAdc, VirtualDieSensor, VirtualI2c, VirtualIna219, VirtualInputPin,
    VirtualMpu6050, VirtualPwm, VirtualRadio, VirtualTof,
};
use emergent_firmware::board::reference::{
    IMU_ACCEL, IMU_GYRO, IR_RECEIVER, MIC_SAMPLES, POWER_MONITOR,
};
use emergent_firmware::board::{
    Axis, BoardWiring, Bumper, ContactPolarity, Decay, HBridge, Ina219, IrReceiver, LedPolarity,
    LightPolarity, LinearSensor, LinearTemperature, Microphone, Mpu6050, Output, Photodiode,
    Reading, RgbLed, Sample, Tof, ina219, mpu6050, tof,
};
use emergent_firmware::frame::{ActionFrame, SensorFrame};
use emergent_firmware::schema::BodySchema;
use emergent_twin::world::{ActuatorCommand, ChannelInfo, Unit};

/// Sensor channels of the native build: the reference body's.
pub const SENSORS: usize = emergent_firmware::board::reference::SENSORS;
/// Actuator channels of the native build: the reference body's.
pub const ACTUATORS: usize = emergent_firmware::board::reference::ACTUATORS;

/// ADC resolution, bits.
pub const ADC_BITS: u8 = 12;
/// Input voltage at the ADC's full-scale code, mV (ESP32-C3, 11 dB).
pub const ADC_FULL_SCALE_MV: u16 = 2500;
/// PWM period in counts (12-bit LEDC timers).
pub const PWM_MAX_DUTY: u16 = 4095;
/// Where the three ToF sensors are moved, by sensor index `n` of
/// [`Reading::RangeMm`]. The firmware fixes none; 0x30.. is the usual choice,
/// clear of the INA219 (0x40) and MPU-6050 (0x68).
pub const TOF_ADDRESSES: [u8; 3] = [0x30, 0x31, 0x32];
/// The chassis temperature sensor.
pub const TEMPERATURE_SENSOR: LinearSensor = LinearSensor::MCP9700A;
/// Span the chassis temperature sensor is specified over, °C.
pub const TEMPERATURE_SPAN_C: (f32, f32) = (-40.0, 125.0);

/// Conversion latency of the slow parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Latency {
    /// Every part reads what was presented this tick.
    #[default]
    None,
    /// ADC inputs and ToF sensors read the previous tick's presentation (a
    /// conversion started at the end of one tick is read in the next); the
    /// power monitor, IMU, bumper and on-chip sources stay current.
    OneTickAdcAndTof,
}

/// How the analogue front ends map physical quantities onto their inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontEnd {
    /// Illuminance at which a photodiode's output reaches ADC full scale.
    pub light_full_scale_lux: f32,
    /// Sound level whose peak-to-peak swing spans the ADC's full scale.
    pub mic_full_scale_db_spl: f32,
    /// Quietest level the microphone is specified for; below reads as out
    /// of span (the swing there is under one code anyway).
    pub mic_floor_db_spl: f32,
    /// Carrier irradiance at an infrared receiver's threshold (0 dB of its
    /// log detector), mW/m².
    pub ir_threshold_mw_m2: f32,
    /// Latency of the slow parts.
    pub latency: Latency,
}

impl Default for FrontEnd {
    /// 2000 lux at full scale keeps a lamp at a metre (≈80 lux) well up the
    /// scale and saturates only near a sunlit window; 90 dB SPL at full
    /// swing puts a quiet room (≈35 dB) near the floor and the motors
    /// (≈60 dB) at a few per cent; a 0.1 mW/m² infrared threshold (a
    /// demodulating receiver's usual sensitivity) and the detector's 50 dB
    /// put the dock's beacon across a 3 m room (≈10–300 mW/m², 20–35 dB)
    /// mid-scale, and a docked robot (≈3 W/m², 45 dB) still under the top.
    fn default() -> Self {
        Self {
            light_full_scale_lux: 2000.0,
            mic_full_scale_db_spl: 90.0,
            mic_floor_db_spl: 0.0,
            ir_threshold_mw_m2: 0.1,
            latency: Latency::None,
        }
    }
}

/// Which twin channel feeds each firmware [`Reading`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelMap {
    entries: Vec<(Reading, String)>,
}

impl ChannelMap {
    /// An empty map.
    pub fn empty() -> Self {
        Self {
            entries: Vec::new(),
        }
    }

    /// The map for the twin's default `SensorsConfig` and the reference
    /// board. ToF and photodiode sides follow the mounts: the reference
    /// body's `RangeMm(0)` points left (+30°), so it reads `tof_left`.
    pub fn reference() -> Self {
        let mut m = Self::empty();
        let table: [(Reading, &str); 21] = [
            (Reading::BatteryMillivolts, "battery.voltage"),
            (Reading::BatteryMilliamps, "battery.current"),
            (Reading::RangeMm(0), "tof_left"),
            (Reading::RangeMm(1), "tof_front"),
            (Reading::RangeMm(2), "tof_right"),
            (Reading::Bump(0), "bumper"),
            (Reading::Accel(Axis::X), "imu.ax"),
            (Reading::Accel(Axis::Y), "imu.ay"),
            (Reading::Accel(Axis::Z), "imu.az"),
            (Reading::Gyro(Axis::X), "imu.gx"),
            (Reading::Gyro(Axis::Y), "imu.gy"),
            (Reading::Gyro(Axis::Z), "imu.gz"),
            (Reading::ImuTemperature, "temp"),
            (Reading::Light(0), "light_left"),
            (Reading::Light(1), "light_right"),
            (Reading::Infrared(0), "ir_left"),
            (Reading::Infrared(1), "ir_right"),
            (Reading::Temperature(0), "temp"),
            (Reading::McuTemperature, "mcu_temp"),
            (Reading::RfPower, "rssi"),
            (Reading::Sound, "mic"),
        ];
        for (reading, name) in table {
            m.set(reading, name);
        }
        m
    }

    /// Feeds `reading` from twin channel `twin_channel`, replacing any
    /// previous entry.
    pub fn set(&mut self, reading: Reading, twin_channel: &str) {
        self.entries.retain(|(r, _)| *r != reading);
        self.entries.push((reading, twin_channel.to_owned()));
    }

    /// The twin channel feeding `reading`.
    pub fn get(&self, reading: Reading) -> Option<&str> {
        self.entries
            .iter()
            .find(|(r, _)| *r == reading)
            .map(|(_, n)| n.as_str())
    }

    /// Every entry, in insertion order.
    pub fn entries(&self) -> impl Iterator<Item = (Reading, &str)> {
        self.entries.iter().map(|(r, n)| (*r, n.as_str()))
    }
}

impl Default for ChannelMap {
    fn default() -> Self {
        Self::reference()
    }
}

/// Why an adapter could not be built.
#[derive(Debug, thiserror::Error)]
pub enum AdapterError {
    /// The map names a twin channel the world does not have.
    #[error(
        "reading {reading} (sensor channel {channel} `{name}`) needs twin channel `{twin_channel}`, which this world does not have; available: {available}"
    )]
    MissingTwinChannel {
        /// The firmware reading.
        reading: String,
        /// Schema index of the sensor channel that needs it.
        channel: usize,
        /// Its schema name.
        name: String,
        /// The twin channel the map asked for.
        twin_channel: String,
        /// The twin's channels.
        available: String,
    },
    /// A wired reading has no entry in the map.
    #[error(
        "reading {reading} (sensor channel {channel} `{name}`) has no twin channel in the map; mapped readings: {mapped}"
    )]
    UnmappedReading {
        /// The firmware reading.
        reading: String,
        /// Schema index.
        channel: usize,
        /// Schema name.
        name: String,
        /// Readings the map covers.
        mapped: String,
    },
    /// The twin channel measures something else.
    #[error("twin channel `{twin_channel}` is in {found}, but reading {reading} needs {expected}")]
    WrongUnit {
        /// The twin channel.
        twin_channel: String,
        /// The firmware reading.
        reading: String,
        /// What the part measures.
        expected: String,
        /// What the twin channel is in.
        found: String,
    },
    /// The wiring asks for a reading the reference board has no part for.
    #[error(
        "sensor channel {channel} `{name}` is wired to {reading}, which the reference board has no part for; supported: {supported}"
    )]
    UnsupportedReading {
        /// Schema index.
        channel: usize,
        /// Schema name.
        name: String,
        /// The reading.
        reading: String,
        /// What the board offers.
        supported: String,
    },
    /// The wiring drives an output the reference board does not have.
    #[error(
        "actuator channel {channel} is wired to {output}, which the reference board does not have; supported: Motor(0), Motor(1), Led(Red), Led(Green), Led(Blue)"
    )]
    UnsupportedOutput {
        /// Schema index.
        channel: usize,
        /// The output.
        output: String,
    },
    /// The wiring does not fit the schema.
    #[error("the wiring does not fit the body schema: {detail}")]
    Wiring {
        /// The firmware's [`WiringError`](emergent_firmware::board::WiringError).
        detail: String,
    },
    /// A driver refused to start against its virtual part.
    #[error("the {part} driver failed to start: {detail}")]
    Boot {
        /// Which part.
        part: &'static str,
        /// The driver's error.
        detail: String,
    },
}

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

/// What [`compose_frame`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameReport {
    /// Counts pulled back into the schema range.
    pub out_of_schema: u16,
    /// Samples no channel is wired to.
    pub unwired: u16,
}

/// The count a dead part gives: 0, or the range bound nearest 0 when 0 is
/// outside the range. A dead part reads a fixed value, not noise.
pub fn dead_count(min: i16, max: i16) -> i16 {
    0i16.clamp(min.min(max), max.max(min))
}

/// Builds one sensor frame from this tick's driver samples: a plain
/// function of its arguments, so every backend sends the same frame.
///
/// `previous` supplies the counts of channels with no sample this tick
/// (slow sensors hold their last value); `ranges` are the schema's active
/// channels' `(min, max)`; a `masked` channel reads [`dead_count`]; every
/// count is then held to its range, and counts past the active channels are
/// 0.
pub fn compose_frame(
    wiring: &BoardWiring<SENSORS, ACTUATORS>,
    ranges: &[(i16, i16)],
    masked: &[bool; SENSORS],
    previous: &SensorFrame<SENSORS>,
    samples: &[Sample],
    tick: u32,
) -> (SensorFrame<SENSORS>, FrameReport) {
    let mut frame = *previous;
    frame.tick = tick;
    let fill = wiring.fill(&mut frame, samples);
    let mut report = FrameReport {
        out_of_schema: 0,
        unwired: fill.unmapped,
    };
    for (i, count) in frame.counts.iter_mut().enumerate() {
        let Some(&(min, max)) = ranges.get(i) else {
            *count = 0;
            continue;
        };
        if masked[i] {
            *count = dead_count(min, max);
            continue;
        }
        let held = (*count).clamp(min.min(max), max.max(min));
        if held != *count {
            report.out_of_schema = report.out_of_schema.saturating_add(1);
            *count = held;
        }
    }
    (frame, report)
}

/// One physical input of the reference board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Input {
    BusVoltage,
    Current,
    Accel(usize),
    Gyro(usize),
    ImuDie,
    Range(usize),
    Light(usize),
    Temperature,
    McuDie,
    Bump,
    Rssi,
    Sound,
    Infrared(usize),
}

/// Every physical input of the board, in the order `present_values` reads them.
const INPUTS: [Input; 21] = [
    Input::BusVoltage,
    Input::Current,
    Input::Accel(0),
    Input::Accel(1),
    Input::Accel(2),
    Input::Gyro(0),
    Input::Gyro(1),
    Input::Gyro(2),
    Input::ImuDie,
    Input::Range(0),
    Input::Range(1),
    Input::Range(2),
    Input::Light(0),
    Input::Light(1),
    Input::Temperature,
    Input::McuDie,
    Input::Bump,
    Input::Rssi,
    Input::Sound,
    Input::Infrared(0),
    Input::Infrared(1),
];
const INPUT_COUNT: usize = INPUTS.len();

const AXES: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

impl Input {
    fn of(reading: Reading) -> Option<Self> {
        Some(match reading {
            Reading::BatteryMillivolts => Self::BusVoltage,
            Reading::BatteryMilliamps => Self::Current,
            Reading::Accel(a) => Self::Accel(a.index()),
            Reading::Gyro(a) => Self::Gyro(a.index()),
            Reading::ImuTemperature => Self::ImuDie,
            Reading::RangeMm(n) if usize::from(n) < 3 => Self::Range(usize::from(n)),
            Reading::Light(n) if n < 2 => Self::Light(usize::from(n)),
            Reading::Temperature(0) => Self::Temperature,
            Reading::McuTemperature => Self::McuDie,
            Reading::Bump(0) => Self::Bump,
            Reading::RfPower => Self::Rssi,
            Reading::Sound => Self::Sound,
            Reading::Infrared(n) if n < 2 => Self::Infrared(usize::from(n)),
            _ => return None,
        })
    }

    fn reading(self) -> Reading {
        match self {
            Self::BusVoltage => Reading::BatteryMillivolts,
            Self::Current => Reading::BatteryMilliamps,
            Self::Accel(i) => Reading::Accel(AXES[i % 3]),
            Self::Gyro(i) => Reading::Gyro(AXES[i % 3]),
            Self::ImuDie => Reading::ImuTemperature,
            Self::Range(n) => Reading::RangeMm(n as u8),
            Self::Light(n) => Reading::Light(n as u8),
            Self::Temperature => Reading::Temperature(0),
            Self::McuDie => Reading::McuTemperature,
            Self::Bump => Reading::Bump(0),
            Self::Rssi => Reading::RfPower,
            Self::Sound => Reading::Sound,
            Self::Infrared(n) => Reading::Infrared(n as u8),
        }
    }

    fn unit(self) -> Unit {
        match self {
            Self::BusVoltage => Unit::Volts,
            Self::Current => Unit::Amperes,
            Self::Accel(_) => Unit::MetresPerSecondSquared,
            Self::Gyro(_) => Unit::RadiansPerSecond,
            Self::ImuDie | Self::Temperature | Self::McuDie => Unit::Celsius,
            Self::Range(_) => Unit::Metres,
            Self::Light(_) => Unit::Lux,
            Self::Bump => Unit::Switch,
            Self::Rssi => Unit::Dbm,
            Self::Sound => Unit::DbSpl,
            Self::Infrared(_) => Unit::MilliwattsPerSquareMetre,
        }
    }

    /// What the part sees with no twin channel behind it, or in place of a
    /// non-finite value: a part at rest in a quiet, dark, 25 °C room, level
    /// and still, nothing in range, nothing heard, no carrier.
    fn rest(self) -> f32 {
        match self {
            Self::ImuDie | Self::Temperature | Self::McuDie => 25.0,
            Self::Range(_) => f32::from(tof::regs::MAX_RANGE_MM) / 1000.0,
            Self::Rssi => f32::from(VirtualRadio::SPAN_DBM.0),
            _ => 0.0,
        }
    }
}

/// An infrared receiver's output for a carrier irradiance of `mw_m2`:
/// [`IR_RECEIVER`]'s floor plus its slope per 0.1 dB above
/// `threshold_mw_m2`, flat below the threshold and at the top of its span.
/// Also returns whether `mw_m2` lay outside what the part reports (negative,
/// or past saturation).
fn ir_volts(mw_m2: f32, threshold_mw_m2: f32) -> (f32, bool) {
    let span = f32::from(IR_RECEIVER.span_deci_db);
    let threshold = threshold_mw_m2.max(f32::MIN_POSITIVE);
    let deci_db = if mw_m2 > threshold {
        100.0 * emergent_twin::world::detmath::log10(mw_m2 / threshold)
    } else {
        0.0
    };
    let beyond = mw_m2 < 0.0 || deci_db > span;
    let deci_db = deci_db.min(span);
    let uv = IR_RECEIVER.floor_uv as f32 + deci_db * IR_RECEIVER.uv_per_deci_db as f32;
    (uv / 1.0e6, beyond)
}

fn supported_readings() -> String {
    INPUTS
        .iter()
        .map(|i| format!("{:?}", i.reading()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The virtual parts, as the adapter holds them to present values.
#[derive(Debug)]
struct Parts {
    bus: VirtualI2c,
    ina: Shared<VirtualIna219>,
    imu: Shared<VirtualMpu6050>,
    tofs: [Shared<VirtualTof>; 3],
    lights: [Shared<AdcInput>; 2],
    infrared: [Shared<AdcInput>; 2],
    temperature: Shared<AdcInput>,
    mic: Shared<AdcInput>,
    bumper: VirtualInputPin,
    radio: VirtualRadio,
    die: VirtualDieSensor,
    motor_pins: [[VirtualPwm; 2]; 2],
    led_pins: [VirtualPwm; 3],
}

impl Parts {
    fn new(latency: Latency) -> Self {
        let ina = VirtualIna219::new(ina219::regs::DEFAULT_ADDRESS, POWER_MONITOR.shunt_milliohm);
        let imu = VirtualMpu6050::new(mpu6050::regs::ADDRESS_AD0_LOW);
        let tofs = [VirtualTof::new(), VirtualTof::new(), VirtualTof::new()];
        let bus = VirtualI2c::builder()
            .attach(&ina)
            .attach(&imu)
            .attach(&tofs[0])
            .attach(&tofs[1])
            .attach(&tofs[2])
            .build();
        let adc = || Shared::new(AdcInput::new(ADC_BITS, ADC_FULL_SCALE_MV));
        let parts = Self {
            bus,
            ina,
            imu,
            tofs,
            lights: [adc(), adc()],
            infrared: [adc(), adc()],
            temperature: adc(),
            mic: adc(),
            bumper: VirtualInputPin::pulled_up(),
            radio: VirtualRadio::default(),
            die: VirtualDieSensor::default(),
            motor_pins: [
                [VirtualPwm::new(PWM_MAX_DUTY), VirtualPwm::new(PWM_MAX_DUTY)],
                [VirtualPwm::new(PWM_MAX_DUTY), VirtualPwm::new(PWM_MAX_DUTY)],
            ],
            led_pins: [
                VirtualPwm::new(PWM_MAX_DUTY),
                VirtualPwm::new(PWM_MAX_DUTY),
                VirtualPwm::new(PWM_MAX_DUTY),
            ],
        };
        let delayed = latency == Latency::OneTickAdcAndTof;
        for t in &parts.tofs {
            t.lock().set_delayed(delayed);
        }
        for a in parts.adc_inputs() {
            a.lock().set_delayed(delayed);
        }
        parts
    }

    fn adc_inputs(&self) -> [&Shared<AdcInput>; 6] {
        [
            &self.lights[0],
            &self.lights[1],
            &self.infrared[0],
            &self.infrared[1],
            &self.temperature,
            &self.mic,
        ]
    }
}

type Bridge = HBridge<VirtualPwm, VirtualPwm>;

/// The firmware's drivers, built over the virtual parts.
#[derive(Debug)]
struct Drivers {
    ina: Ina219<VirtualI2c>,
    imu: Mpu6050<VirtualI2c>,
    tofs: [Tof<VirtualI2c>; 3],
    lights: [Photodiode<VirtualAdc>; 2],
    infrared: [IrReceiver<VirtualAdc>; 2],
    temperature: LinearTemperature<VirtualAdc>,
    mic: Microphone<VirtualAdc>,
    bumper: Bumper<VirtualInputPin>,
    motors: [Bridge; 2],
    led: RgbLed<VirtualPwm, VirtualPwm, VirtualPwm>,
}

fn boot_error(part: &'static str) -> impl Fn(&dyn core::fmt::Debug) -> AdapterError {
    move |e| AdapterError::Boot {
        part,
        detail: format!("{e:?}"),
    }
}

/// The board's boot sequence: the firmware's own init calls, in the order a
/// board runs them, with the ToF sensors brought out of XSHUT one at a time
/// and moved off the shared default address.
fn boot(parts: &Parts) -> Result<Drivers, AdapterError> {
    let mut ina = Ina219::new(
        parts.bus.clone(),
        ina219::regs::DEFAULT_ADDRESS,
        &POWER_MONITOR,
    )
    .map_err(|e| boot_error("INA219")(&e))?;
    ina.init().map_err(|e| boot_error("INA219")(&e))?;
    let mut imu = Mpu6050::new(
        parts.bus.clone(),
        mpu6050::regs::ADDRESS_AD0_LOW,
        IMU_ACCEL,
        IMU_GYRO,
    );
    imu.init().map_err(|e| boot_error("MPU-6050")(&e))?;
    for t in &parts.tofs {
        t.lock().set_shutdown(true);
    }
    let start_tof = |n: usize| -> Result<Tof<VirtualI2c>, AdapterError> {
        parts.tofs[n].lock().set_shutdown(false);
        let err = boot_error("VL53L1X");
        let mut t = Tof::new(parts.bus.clone(), tof::regs::DEFAULT_ADDRESS);
        t.verify().map_err(|e| err(&e))?;
        t.set_address(TOF_ADDRESSES[n]).map_err(|e| err(&e))?;
        t.sync_interrupt_polarity().map_err(|e| err(&e))?;
        t.start_ranging().map_err(|e| err(&e))?;
        Ok(t)
    };
    let tofs = [start_tof(0)?, start_tof(1)?, start_tof(2)?];
    let photodiode = |i: usize| {
        Photodiode::new(
            VirtualAdc::new(&parts.lights[i]),
            LightPolarity::BrighterIsHigher,
        )
    };
    let ir = |i: usize| {
        IrReceiver::new(
            VirtualAdc::new(&parts.infrared[i]),
            ADC_FULL_SCALE_MV,
            IR_RECEIVER,
        )
    };
    let [m0, m1] = &parts.motor_pins;
    let [r, g, b] = &parts.led_pins;
    Ok(Drivers {
        ina,
        imu,
        tofs,
        lights: [photodiode(0), photodiode(1)],
        infrared: [ir(0), ir(1)],
        temperature: LinearTemperature::new(
            VirtualAdc::new(&parts.temperature),
            ADC_FULL_SCALE_MV,
            TEMPERATURE_SENSOR,
        ),
        mic: Microphone::new(VirtualAdc::new(&parts.mic)),
        bumper: Bumper::new(parts.bumper.clone(), ContactPolarity::ActiveLow),
        motors: [
            HBridge::new(m0[0].clone(), m0[1].clone(), Decay::Slow, false),
            HBridge::new(m1[0].clone(), m1[1].clone(), Decay::Slow, false),
        ],
        led: RgbLed::new(r.clone(), g.clone(), b.clone(), LedPolarity::CommonCathode),
    })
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
            let reading = input.reading();
            let Some(name) = map.get(reading) else {
                continue;
            };
            let Some(index) = twin_channels.iter().position(|c| c.name == name) else {
                continue;
            };
            let found = twin_channels[index].unit;
            if found != input.unit() {
                return Err(AdapterError::WrongUnit {
                    twin_channel: name.to_owned(),
                    reading: format!("{reading:?}"),
                    expected: format!("{:?}", input.unit()),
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
            if Input::of(reading).is_none() {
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
            .map(|(i, s)| (i.reading(), *s))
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
        let spans = self.present_values(&values);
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

    /// Hands finite physical values (indexed like `INPUTS`) to the parts;
    /// returns, per input, whether it lay outside its part's span.
    fn present_values(&mut self, v: &[f32; INPUT_COUNT]) -> [bool; INPUT_COUNT] {
        let mut out = [false; INPUT_COUNT];
        let fe = self.front_end;
        let p = &mut self.parts;
        let [bus, current] = p.ina.lock().present(v[0], v[1]);
        out[0] = bus;
        out[1] = current;
        let imu = p
            .imu
            .lock()
            .present([v[2], v[3], v[4]], [v[5], v[6], v[7]], v[8]);
        out[2..9].copy_from_slice(&imu);
        for n in 0..3 {
            out[9 + n] = p.tofs[n].lock().present(v[9 + n]);
        }
        let fs_v = f32::from(ADC_FULL_SCALE_MV) / 1000.0;
        for n in 0..2 {
            let lux = v[12 + n];
            let scale = fe.light_full_scale_lux.max(f32::MIN_POSITIVE);
            out[12 + n] = p.lights[n].lock().set_level(lux / scale * fs_v);
        }
        let t = v[14];
        let t_volts = (TEMPERATURE_SENSOR.offset_uv as f32
            + t * 10.0 * TEMPERATURE_SENSOR.uv_per_decidegree as f32)
            / 1.0e6;
        let adc_out = p.temperature.lock().set_level(t_volts);
        out[14] = adc_out || !(TEMPERATURE_SPAN_C.0..=TEMPERATURE_SPAN_C.1).contains(&t);
        out[15] = p.die.present(v[15]);
        let pressed = v[16];
        p.bumper.set_closed(pressed >= 0.5);
        out[16] = !(0.0..=1.0).contains(&pressed);
        out[17] = p.radio.present(v[17]);
        let db = v[18];
        let swing_v = fs_v
            * emergent_twin::world::detmath::powf(10.0, (db - fe.mic_full_scale_db_spl) / 20.0);
        let clipped = p.mic.lock().set_swing(fs_v / 2.0, swing_v);
        out[18] = clipped || db < fe.mic_floor_db_spl;
        for n in 0..2 {
            let (volts, beyond) = ir_volts(v[19 + n], fe.ir_threshold_mw_m2);
            out[19 + n] = p.infrared[n].lock().set_level(volts) || beyond;
        }
        out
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
        let mut samples = Vec::with_capacity(24);
        let mut errors = 0u64;
        let d = &mut self.drivers;
        match d.ina.read_sample() {
            Ok(s) => samples.extend(Sample::from_power(&s)),
            Err(_) => errors += 1,
        }
        match d.imu.read_sample() {
            Ok(s) => samples.extend(Sample::from_imu(&s)),
            Err(_) => errors += 1,
        }
        for (n, t) in d.tofs.iter_mut().enumerate() {
            match t.poll() {
                Ok(Some(range)) => {
                    samples.push(Sample::from_range(n as u8, &range, tof::regs::MAX_RANGE_MM));
                }
                Ok(None) => {}
                Err(_) => errors += 1,
            }
        }
        for (n, pd) in d.lights.iter_mut().enumerate() {
            match pd.read_level() {
                Ok(level) => samples.push(Sample::new(Reading::Light(n as u8), i32::from(level))),
                Err(_) => errors += 1,
            }
        }
        for (n, ir) in d.infrared.iter_mut().enumerate() {
            match ir.read_deci_db() {
                Ok(db) => samples.push(Sample::new(Reading::Infrared(n as u8), i32::from(db))),
                Err(_) => errors += 1,
            }
        }
        match d.temperature.read_deci_celsius() {
            Ok(t) => samples.push(Sample::new(Reading::Temperature(0), i32::from(t))),
            Err(_) => errors += 1,
        }
        match d.mic.read_level(MIC_SAMPLES) {
            Ok(level) => samples.push(Sample::new(Reading::Sound, i32::from(level))),
            Err(_) => errors += 1,
        }
        match d.bumper.read_count() {
            Ok(c) => samples.push(Sample::new(Reading::Bump(0), i32::from(c))),
            Err(_) => errors += 1,
        }
        samples.push(Sample::new(
            Reading::RfPower,
            i32::from(self.parts.radio.rssi_dbm()),
        ));
        samples.push(Sample::new(
            Reading::McuTemperature,
            i32::from(self.parts.die.deci_celsius()),
        ));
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
        let commands = self.wiring.route(action);
        let d = &mut self.drivers;
        for (motor, &command) in d.motors.iter_mut().zip(&commands.motors[..2]) {
            if let Err(e) = motor.set(command) {
                match e {
                    emergent_firmware::board::MotorError::Pwm(never) => match never {},
                }
            }
        }
        if let Err(e) = d.led.set_rgb(commands.led) {
            match e {
                emergent_firmware::board::LedError::Pwm(never) => match never {},
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use emergent_firmware::board::{Output, reference_body};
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
        let beams: Vec<String> = cfg
            .dock
            .lures
            .beams
            .iter()
            .map(|b| b.name.clone())
            .collect();
        SensorSuite::new(&cfg.sensors.mounts, &beams, 1)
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
}
