//! `[sensors]`: the mounted sensors and each family's phenomenon parameters.

use serde::Deserialize;

use super::checks::{check, non_negative, positive};
use super::pose::MountPose;
use crate::world::error::ConfigError;

/// The sensor suite.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorsConfig {
    /// Master switch for all phenomenon noise (an ablation and a test aid).
    pub noise_enabled: bool,
    /// Mounted sensors, in channel order.
    pub mounts: Vec<SensorMount>,
}

impl Default for SensorsConfig {
    fn default() -> Self {
        let m = |id: &str, kind: SensorKind, pose: MountPose| SensorMount {
            id: id.into(),
            kind,
            pose,
        };
        let at = |x_m: f32, y_m: f32, z_m: f32, yaw_deg: f32, pitch_deg: f32| MountPose {
            x_m,
            y_m,
            z_m,
            yaw_deg,
            pitch_deg,
        };
        Self {
            noise_enabled: true,
            mounts: vec![
                m(
                    "tof_front",
                    SensorKind::Tof(TofParams::default()),
                    at(0.082, 0.0, 0.045, 0.0, 0.0),
                ),
                m(
                    "tof_left",
                    SensorKind::Tof(TofParams::default()),
                    at(0.058, 0.058, 0.045, 45.0, 0.0),
                ),
                m(
                    "tof_right",
                    SensorKind::Tof(TofParams::default()),
                    at(0.058, -0.058, 0.045, -45.0, 0.0),
                ),
                m("bumper", SensorKind::Bumper, MountPose::default()),
                m(
                    "imu",
                    SensorKind::Imu(ImuParams::default()),
                    at(0.0, 0.0, 0.03, 0.0, 0.0),
                ),
                m(
                    "light_left",
                    SensorKind::Light(LightParams::default()),
                    at(0.03, 0.05, 0.064, 60.0, 45.0),
                ),
                m(
                    "light_right",
                    SensorKind::Light(LightParams::default()),
                    at(0.03, -0.05, 0.064, -60.0, 45.0),
                ),
                m(
                    "beacon",
                    SensorKind::Beacon(BeaconParams::default()),
                    at(0.07, 0.0, 0.06, 0.0, 10.0),
                ),
                m(
                    "ir_left",
                    SensorKind::Infrared(InfraredParams::default()),
                    at(0.061, 0.051, 0.06, 40.0, 0.0),
                ),
                m(
                    "ir_right",
                    SensorKind::Infrared(InfraredParams::default()),
                    at(0.061, -0.051, 0.06, -40.0, 0.0),
                ),
                m("rssi", SensorKind::Rssi, at(0.0, 0.0, 0.06, 0.0, 0.0)),
                m(
                    "mic",
                    SensorKind::Microphone(MicParams::default()),
                    at(0.0, 0.03, 0.064, 0.0, 90.0),
                ),
                m(
                    "temp",
                    SensorKind::Temperature(TemperatureParams::default()),
                    at(-0.05, 0.0, 0.064, 0.0, 0.0),
                ),
                m(
                    "battery",
                    SensorKind::PowerMonitor(PowerMonitorParams::default()),
                    at(-0.03, 0.0, 0.03, 0.0, 0.0),
                ),
                m(
                    "mcu_temp",
                    SensorKind::McuTemperature(McuTemperatureParams::default()),
                    at(0.0, 0.0, 0.03, 0.0, 0.0),
                ),
            ],
        }
    }
}

/// One mounted sensor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorMount {
    /// Twin sensor id; also the channel name prefix.
    pub id: String,
    /// What it measures, with its phenomenon parameters.
    pub kind: SensorKind,
    /// Mount pose on the chassis.
    pub pose: MountPose,
}

impl Default for SensorMount {
    fn default() -> Self {
        Self {
            id: "sensor".into(),
            kind: SensorKind::Bumper,
            pose: MountPose::default(),
        }
    }
}

/// The sensor families.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SensorKind {
    /// Time-of-flight range finder: metres.
    Tof(TofParams),
    /// Front bumper switch: 0 open, 1 closed.
    Bumper,
    /// Accelerometer (m/s²) and gyroscope (rad/s), body axes.
    Imu(ImuParams),
    /// Ambient light sensor: lux.
    Light(LightParams),
    /// Directional beacon receiver: mW/m² per beam.
    Beacon(BeaconParams),
    /// Demodulating infrared receiver: the dock's beams' carrier, summed, mW/m².
    Infrared(InfraredParams),
    /// RF received signal strength of the dock's beacon: dBm.
    Rssi,
    /// Microphone sound energy: dB SPL.
    Microphone(MicParams),
    /// Air temperature at the shell: °C.
    Temperature(TemperatureParams),
    /// Battery voltage (V) and current (A, positive discharging) at the monitor shunt.
    PowerMonitor(PowerMonitorParams),
    /// MCU die temperature: °C.
    McuTemperature(McuTemperatureParams),
}

/// ToF phenomenon parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TofParams {
    /// Longest range returned; no return reads as this value, metres.
    pub max_range_m: f32,
    /// Range noise at zero distance, metres.
    pub sigma_m: f32,
    /// Additional noise per metre of range.
    pub sigma_per_m: f32,
}

impl Default for TofParams {
    fn default() -> Self {
        Self {
            max_range_m: 2.0,
            sigma_m: 0.003,
            sigma_per_m: 0.01,
        }
    }
}

/// IMU parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuParams {
    /// Accelerometer bias standard deviation (drawn once per world), m/s².
    pub accel_bias_sigma_m_s2: f32,
    /// Accelerometer white noise, m/s².
    pub accel_noise_m_s2: f32,
    /// Gyro bias standard deviation (drawn once per world), rad/s.
    pub gyro_bias_sigma_rad_s: f32,
    /// Gyro white noise, rad/s.
    pub gyro_noise_rad_s: f32,
    /// Extra accelerometer noise per ampere of motor current (vibration), m/s².
    pub motor_vibration_m_s2_per_a: f32,
}

impl Default for ImuParams {
    fn default() -> Self {
        Self {
            accel_bias_sigma_m_s2: 0.05,
            accel_noise_m_s2: 0.02,
            gyro_bias_sigma_rad_s: 0.005,
            gyro_noise_rad_s: 0.002,
            motor_vibration_m_s2_per_a: 0.3,
        }
    }
}

/// Light sensor parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightParams {
    /// Relative noise (flicker, shot noise), fraction of the reading.
    pub relative_noise: f32,
}

impl Default for LightParams {
    fn default() -> Self {
        Self {
            relative_noise: 0.01,
        }
    }
}

/// Beacon receiver parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeaconParams {
    /// Receiver half field of view, degrees; outside it nothing is received.
    pub half_fov_deg: f32,
    /// Relative noise of each beam reading.
    pub relative_noise: f32,
}

impl Default for BeaconParams {
    fn default() -> Self {
        Self {
            half_fov_deg: 70.0,
            relative_noise: 0.03,
        }
    }
}

/// Demodulating infrared receiver parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InfraredParams {
    /// Exponent `m` of the angular response `cosᵐ θ` (1: a bare photodiode's
    /// cosine, half sensitivity at 60°; larger is narrower).
    pub response_exponent: f32,
    /// Relative noise of the carrier strength.
    pub relative_noise: f32,
    /// Standard deviation of the receiver's own additive noise, mW/m².
    pub noise_floor_mw_m2: f32,
}

impl Default for InfraredParams {
    fn default() -> Self {
        Self {
            response_exponent: 1.0,
            relative_noise: 0.02,
            noise_floor_mw_m2: 0.02,
        }
    }
}

/// Microphone parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MicParams {
    /// Own motor noise at 1 A total motor current, dB SPL at the microphone.
    pub motor_noise_db_spl_at_1a: f32,
    /// Level fluctuation per reading, dB.
    pub fluctuation_db: f32,
}

impl Default for MicParams {
    fn default() -> Self {
        Self {
            motor_noise_db_spl_at_1a: 62.0,
            fluctuation_db: 1.0,
        }
    }
}

/// Air temperature sensor parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TemperatureParams {
    /// Fraction of the body's self-heating that reaches this sensor.
    pub self_heating_coupling: f32,
    /// Reading noise, °C.
    pub noise_c: f32,
}

impl Default for TemperatureParams {
    fn default() -> Self {
        Self {
            self_heating_coupling: 0.5,
            noise_c: 0.05,
        }
    }
}

/// Power monitor phenomenon parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerMonitorParams {
    /// Supply ripple seen on the bus voltage, volts.
    pub voltage_ripple_v: f32,
    /// Current ripple per ampere of motor current (PWM and commutation), A/A.
    pub motor_current_ripple: f32,
}

impl Default for PowerMonitorParams {
    fn default() -> Self {
        Self {
            voltage_ripple_v: 0.004,
            motor_current_ripple: 0.05,
        }
    }
}

/// MCU temperature parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct McuTemperatureParams {
    /// Fixed offset of this die's sensor (drawn once per world), °C standard deviation.
    pub offset_sigma_c: f32,
    /// Reading noise, °C.
    pub noise_c: f32,
}

impl Default for McuTemperatureParams {
    fn default() -> Self {
        Self {
            offset_sigma_c: 1.0,
            noise_c: 0.3,
        }
    }
}

impl SensorsConfig {
    /// Checks every mount and its parameters; ids must be unique; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut seen: Vec<&str> = Vec::new();
        for m in &self.mounts {
            check(!m.id.is_empty(), "sensors.mounts.id", "must not be empty")?;
            if seen.contains(&m.id.as_str()) {
                return Err(ConfigError::DuplicateSensor(m.id.clone()));
            }
            seen.push(&m.id);
            check(m.pose.is_finite(), "sensors.mounts.pose", "must be finite")?;
            m.kind.validate()?;
        }
        Ok(())
    }
}

impl SensorKind {
    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        match self {
            SensorKind::Tof(p) => {
                positive(p.max_range_m, "sensors.tof.max_range_m")?;
                non_negative(p.sigma_m, "sensors.tof.sigma_m")?;
                non_negative(p.sigma_per_m, "sensors.tof.sigma_per_m")
            }
            SensorKind::Bumper | SensorKind::Rssi => Ok(()),
            SensorKind::Imu(p) => {
                for (v, k) in [
                    (p.accel_bias_sigma_m_s2, "sensors.imu.accel_bias_sigma_m_s2"),
                    (p.accel_noise_m_s2, "sensors.imu.accel_noise_m_s2"),
                    (p.gyro_bias_sigma_rad_s, "sensors.imu.gyro_bias_sigma_rad_s"),
                    (p.gyro_noise_rad_s, "sensors.imu.gyro_noise_rad_s"),
                    (
                        p.motor_vibration_m_s2_per_a,
                        "sensors.imu.motor_vibration_m_s2_per_a",
                    ),
                ] {
                    non_negative(v, k)?;
                }
                Ok(())
            }
            SensorKind::Light(p) => non_negative(p.relative_noise, "sensors.light.relative_noise"),
            SensorKind::Beacon(p) => {
                check(
                    p.half_fov_deg.is_finite() && p.half_fov_deg > 0.0 && p.half_fov_deg <= 90.0,
                    "sensors.beacon.half_fov_deg",
                    "must be between 0 and 90",
                )?;
                non_negative(p.relative_noise, "sensors.beacon.relative_noise")
            }
            SensorKind::Infrared(p) => {
                check(
                    p.response_exponent.is_finite()
                        && p.response_exponent > 0.0
                        && p.response_exponent <= 16.0,
                    "sensors.infrared.response_exponent",
                    "must be above 0 and at most 16",
                )?;
                non_negative(p.relative_noise, "sensors.infrared.relative_noise")?;
                non_negative(p.noise_floor_mw_m2, "sensors.infrared.noise_floor_mw_m2")
            }
            SensorKind::Microphone(p) => {
                check(
                    p.motor_noise_db_spl_at_1a.is_finite(),
                    "sensors.mic.motor_noise_db_spl_at_1a",
                    "must be finite",
                )?;
                non_negative(p.fluctuation_db, "sensors.mic.fluctuation_db")
            }
            SensorKind::Temperature(p) => {
                non_negative(
                    p.self_heating_coupling,
                    "sensors.temperature.self_heating_coupling",
                )?;
                non_negative(p.noise_c, "sensors.temperature.noise_c")
            }
            SensorKind::PowerMonitor(p) => {
                non_negative(p.voltage_ripple_v, "sensors.power_monitor.voltage_ripple_v")?;
                non_negative(
                    p.motor_current_ripple,
                    "sensors.power_monitor.motor_current_ripple",
                )
            }
            SensorKind::McuTemperature(p) => {
                non_negative(p.offset_sigma_c, "sensors.mcu_temperature.offset_sigma_c")?;
                non_negative(p.noise_c, "sensors.mcu_temperature.noise_c")
            }
        }
    }
}
