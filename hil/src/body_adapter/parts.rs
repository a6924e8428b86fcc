//! The reference board's parts: the virtual peripherals the twin's values
//! are presented to, the firmware's own drivers over them, and the board's
//! boot sequence; with the board choices the firmware does not fix, named
//! as constants.
//!
//! What it must not know: twin channels, the wiring, the frame.

use emergent_firmware::board::reference::{
    IMU_ACCEL, IMU_GYRO, IR_RECEIVER, MIC_SAMPLES, POWER_MONITOR,
};
use emergent_firmware::board::{
    BoardCommands, Bumper, ContactPolarity, Decay, HBridge, Ina219, IrReceiver, LedError,
    LedPolarity, LightPolarity, LinearSensor, LinearTemperature, Microphone, MotorError, Mpu6050,
    Photodiode, Reading, RgbLed, Sample, Tof, ina219, mpu6050, tof,
};
use emergent_twin::world::detmath;

use super::error::AdapterError;
use super::inputs::{INPUT_COUNT, Slot};
use crate::peripherals::adc::AdcInput;
use crate::peripherals::{
    Shared, VirtualAdc, VirtualDieSensor, VirtualI2c, VirtualIna219, VirtualInputPin,
    VirtualMpu6050, VirtualPwm, VirtualRadio, VirtualTof,
};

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

/// An infrared receiver's output for a carrier irradiance of `mw_m2`:
/// [`IR_RECEIVER`]'s floor plus its slope per 0.1 dB above
/// `threshold_mw_m2`, flat below the threshold and at the top of its span.
/// Also returns whether `mw_m2` lay outside what the part reports (negative,
/// or past saturation).
fn ir_volts(mw_m2: f32, threshold_mw_m2: f32) -> (f32, bool) {
    let span = f32::from(IR_RECEIVER.span_deci_db);
    let threshold = threshold_mw_m2.max(f32::MIN_POSITIVE);
    let deci_db = if mw_m2 > threshold {
        100.0 * detmath::log10(mw_m2 / threshold)
    } else {
        0.0
    };
    let beyond = mw_m2 < 0.0 || deci_db > span;
    let deci_db = deci_db.min(span);
    let uv = IR_RECEIVER.floor_uv as f32 + deci_db * IR_RECEIVER.uv_per_deci_db as f32;
    (uv / 1.0e6, beyond)
}

/// The virtual parts, as the adapter holds them to present values.
#[derive(Debug)]
pub(super) struct Parts {
    bus: VirtualI2c,
    pub(super) ina: Shared<VirtualIna219>,
    pub(super) imu: Shared<VirtualMpu6050>,
    tofs: [Shared<VirtualTof>; 3],
    lights: [Shared<AdcInput>; 2],
    infrared: [Shared<AdcInput>; 2],
    temperature: Shared<AdcInput>,
    mic: Shared<AdcInput>,
    bumper: VirtualInputPin,
    radio: VirtualRadio,
    die: VirtualDieSensor,
    pub(super) motor_pins: [[VirtualPwm; 2]; 2],
    pub(super) led_pins: [VirtualPwm; 3],
}

impl Parts {
    pub(super) fn new(latency: Latency) -> Self {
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

    /// Hands finite physical values (indexed by [`Slot`]) to the parts;
    /// returns, per input, whether it lay outside its part's span.
    pub(super) fn present(&mut self, v: &[f32; INPUT_COUNT], fe: &FrontEnd) -> [bool; INPUT_COUNT] {
        use Slot as S;
        let mut out = [false; INPUT_COUNT];
        let [bus, current] = self
            .ina
            .lock()
            .present(v[S::BusVoltage as usize], v[S::Current as usize]);
        out[S::BusVoltage as usize] = bus;
        out[S::Current as usize] = current;
        let imu = self.imu.lock().present(
            [
                v[S::AccelX as usize],
                v[S::AccelY as usize],
                v[S::AccelZ as usize],
            ],
            [
                v[S::GyroX as usize],
                v[S::GyroY as usize],
                v[S::GyroZ as usize],
            ],
            v[S::ImuDie as usize],
        );
        out[S::AccelX as usize..=S::ImuDie as usize].copy_from_slice(&imu);
        for (n, slot) in [S::Range0, S::Range1, S::Range2].into_iter().enumerate() {
            out[slot as usize] = self.tofs[n].lock().present(v[slot as usize]);
        }
        let fs_v = f32::from(ADC_FULL_SCALE_MV) / 1000.0;
        for (n, slot) in [S::Light0, S::Light1].into_iter().enumerate() {
            let lux = v[slot as usize];
            let scale = fe.light_full_scale_lux.max(f32::MIN_POSITIVE);
            out[slot as usize] = self.lights[n].lock().set_level(lux / scale * fs_v);
        }
        let t = v[S::Temperature as usize];
        let t_volts = (TEMPERATURE_SENSOR.offset_uv as f32
            + t * 10.0 * TEMPERATURE_SENSOR.uv_per_decidegree as f32)
            / 1.0e6;
        let adc_out = self.temperature.lock().set_level(t_volts);
        out[S::Temperature as usize] =
            adc_out || !(TEMPERATURE_SPAN_C.0..=TEMPERATURE_SPAN_C.1).contains(&t);
        out[S::McuDie as usize] = self.die.present(v[S::McuDie as usize]);
        let pressed = v[S::Bump as usize];
        self.bumper.set_closed(pressed >= 0.5);
        out[S::Bump as usize] = !(0.0..=1.0).contains(&pressed);
        out[S::Rssi as usize] = self.radio.present(v[S::Rssi as usize]);
        let db = v[S::Sound as usize];
        let swing_v = fs_v * detmath::powf(10.0, (db - fe.mic_full_scale_db_spl) / 20.0);
        let clipped = self.mic.lock().set_swing(fs_v / 2.0, swing_v);
        out[S::Sound as usize] = clipped || db < fe.mic_floor_db_spl;
        for (n, slot) in [S::Infrared0, S::Infrared1].into_iter().enumerate() {
            let (volts, beyond) = ir_volts(v[slot as usize], fe.ir_threshold_mw_m2);
            out[slot as usize] = self.infrared[n].lock().set_level(volts) || beyond;
        }
        out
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

impl Drivers {
    /// One read of every driver, in the board's order, and how many reads
    /// failed. The radio and the die sensor are on-chip: `parts` answers
    /// for them directly.
    pub(super) fn read(&mut self, parts: &Parts) -> (Vec<Sample>, u64) {
        let mut samples = Vec::with_capacity(24);
        let mut errors = 0u64;
        match self.ina.read_sample() {
            Ok(s) => samples.extend(Sample::from_power(&s)),
            Err(_) => errors += 1,
        }
        match self.imu.read_sample() {
            Ok(s) => samples.extend(Sample::from_imu(&s)),
            Err(_) => errors += 1,
        }
        for (n, t) in self.tofs.iter_mut().enumerate() {
            match t.poll() {
                Ok(Some(range)) => {
                    samples.push(Sample::from_range(n as u8, &range, tof::regs::MAX_RANGE_MM));
                }
                Ok(None) => {}
                Err(_) => errors += 1,
            }
        }
        for (n, pd) in self.lights.iter_mut().enumerate() {
            match pd.read_level() {
                Ok(level) => samples.push(Sample::new(Reading::Light(n as u8), i32::from(level))),
                Err(_) => errors += 1,
            }
        }
        for (n, ir) in self.infrared.iter_mut().enumerate() {
            match ir.read_deci_db() {
                Ok(db) => samples.push(Sample::new(Reading::Infrared(n as u8), i32::from(db))),
                Err(_) => errors += 1,
            }
        }
        match self.temperature.read_deci_celsius() {
            Ok(t) => samples.push(Sample::new(Reading::Temperature(0), i32::from(t))),
            Err(_) => errors += 1,
        }
        match self.mic.read_level(MIC_SAMPLES) {
            Ok(level) => samples.push(Sample::new(Reading::Sound, i32::from(level))),
            Err(_) => errors += 1,
        }
        match self.bumper.read_count() {
            Ok(c) => samples.push(Sample::new(Reading::Bump(0), i32::from(c))),
            Err(_) => errors += 1,
        }
        samples.push(Sample::new(
            Reading::RfPower,
            i32::from(parts.radio.rssi_dbm()),
        ));
        samples.push(Sample::new(
            Reading::McuTemperature,
            i32::from(parts.die.deci_celsius()),
        ));
        (samples, errors)
    }

    /// Drives the motors and the LED from routed commands.
    pub(super) fn actuate(&mut self, commands: &BoardCommands) {
        for (motor, &command) in self.motors.iter_mut().zip(&commands.motors[..2]) {
            if let Err(e) = motor.set(command) {
                match e {
                    MotorError::Pwm(never) => match never {},
                }
            }
        }
        if let Err(e) = self.led.set_rgb(commands.led) {
            match e {
                LedError::Pwm(never) => match never {},
            }
        }
    }
}

type Bridge = HBridge<VirtualPwm, VirtualPwm>;

/// The firmware's drivers, built over the virtual parts.
#[derive(Debug)]
pub(super) struct Drivers {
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
pub(super) fn boot(parts: &Parts) -> Result<Drivers, AdapterError> {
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
