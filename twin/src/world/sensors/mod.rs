//! Sensor synthesis: physical readings, per channel, from the simulated world.
//!
//! What it does: each mounted sensor (one file per family) turns the world's
//! state into readings in physical units, with the phenomenon's own noise,
//! bias, shadowing and fading, drawn from a random stream named after the
//! sensor id. A [`SensorFrame`] holds one value per channel, in the order of
//! [`SensorSuite::channels`], which follows the configured mount list.
//!
//! What it must not know: ADC resolution, registers, saturation or latency (the
//! rig's body adapter owns those), and the firmware's channel indices.
//!
//! Invariants: the channel list is fixed at build time; a reading never reads a
//! clock; given the same world state and stream states, readings are identical
//! bit for bit. Values are finite for a finite world state.

mod beacon;
mod bumper;
mod imu;
mod light;
mod power_monitor;
mod rf;
mod sound;
mod thermal;
mod tof;

use rapier3d::prelude::*;

pub use thermal::local_air_c;

use super::arena::Arena;
use super::config::{LureConfig, MountPose, SensorKind, SensorMount};
use super::dock::DockGeometry;
use super::noise::{Fnv1a64, NoiseStream};
use super::power::PowerSample;
use super::robot::{GROUP_CHASSIS, GROUP_STATIC};
use super::station_port::Emission;

/// Physical unit of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// metres
    Metres,
    /// 0 = open, 1 = closed
    Switch,
    /// m/s²
    MetresPerSecondSquared,
    /// rad/s
    RadiansPerSecond,
    /// lux
    Lux,
    /// mW/m² (infrared irradiance)
    MilliwattsPerSquareMetre,
    /// dBm
    Dbm,
    /// dB SPL
    DbSpl,
    /// °C
    Celsius,
    /// V
    Volts,
    /// A (positive discharging)
    Amperes,
}

/// One channel's name and unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// `<sensor id>` or `<sensor id>.<component>`.
    pub name: String,
    /// Physical unit.
    pub unit: Unit,
}

/// One reading of every channel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorFrame {
    /// Virtual time of the reading, seconds.
    pub time_s: f64,
    /// One value per channel, in [`SensorSuite::channels`] order.
    pub values: Vec<f32>,
}

/// What a sensor may look at. Built by the world for each reading.
pub struct SenseContext<'a> {
    /// Rapier state (for ray casts).
    pub physics: &'a PhysicsWorld,
    /// The reading robot's chassis body, which its own rays pass through.
    pub own_body: RigidBodyHandle,
    /// Chassis pose.
    pub chassis: Pose,
    /// The other robots' status LEDs.
    pub other_leds: &'a [Glow],
    /// Chassis linear velocity at its body origin, m/s.
    pub linvel: Vector,
    /// Chassis angular velocity, rad/s.
    pub angvel: Vector,
    /// Chassis body origin height above the surface it stands on, metres.
    pub body_height_m: f32,
    /// Time since the previous reading, seconds (0 for the first).
    pub since_last_s: f32,
    /// Virtual time, seconds.
    pub time_s: f64,
    /// Room, lights.
    pub arena: &'a Arena,
    /// Dock geometry.
    pub dock: &'a DockGeometry,
    /// Dock lure parameters.
    pub lures: &'a LureConfig,
    /// Dock emissions now.
    pub emission: Emission,
    /// Relay clicks since the previous reading.
    pub clicks: u32,
    /// Latest electrical picture.
    pub power: PowerSample,
    /// MCU die temperature, °C.
    pub mcu_temp_c: f32,
    /// Air inside the shell above the surrounding air, kelvin.
    pub body_rise_k: f32,
    /// Room air temperature, °C.
    pub ambient_c: f32,
    /// Room background sound, dB SPL.
    pub background_db_spl: f32,
    /// Diffuse light, lux.
    pub diffuse_lux: f32,
    /// Peak bumper-arc force since the previous reading, newtons.
    pub bumper_peak_n: f32,
    /// Bumper closing force, newtons.
    pub bumper_threshold_n: f32,
    /// Gravity magnitude, m/s².
    pub gravity_m_s2: f32,
    /// Master noise switch.
    pub noise_on: bool,
}

/// A point light another robot carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Glow {
    /// Where it is, world frame.
    pub at: Vector,
    /// Its luminous intensity now, candela.
    pub cd: f32,
}

impl SenseContext<'_> {
    /// What a ray of this robot's sensors meets: fixed things and the other
    /// robots' shells, never its own body.
    pub fn sight(&self) -> QueryFilter<'static> {
        QueryFilter::default()
            .groups(InteractionGroups::new(
                Group::ALL,
                GROUP_STATIC.union(GROUP_CHASSIS),
                InteractionTestMode::And,
            ))
            .exclude_rigid_body(self.own_body)
    }

    /// World pose of a mount (its x axis is the sensor's axis).
    pub fn mount_pose(&self, m: &MountPose) -> Pose {
        let local = Pose::from_parts(
            Vector::new(m.x_m, m.y_m, m.z_m - self.body_height_m),
            Rotation::from_rotation_z(m.yaw_deg.to_radians())
                * Rotation::from_rotation_y(-m.pitch_deg.to_radians()),
        );
        self.chassis * local
    }

    /// Whether nothing fixed and no other robot stands between two points.
    pub fn line_of_sight(&self, from: Vector, to: Vector) -> bool {
        let d = to - from;
        let len = d.length();
        if len < 1.0e-4 {
            return true;
        }
        let ray = Ray::new(from, d / len);
        // Stop short of the source: lamps and windows sit on or in a wall.
        self.physics
            .cast_ray(&ray, (len - 0.01).max(0.0), true, self.sight())
            .is_none()
    }

    /// A noise sample scaled by the master switch.
    pub fn noise(&self, stream: &mut NoiseStream, sigma: f32) -> f32 {
        if self.noise_on {
            stream.normal(sigma)
        } else {
            0.0
        }
    }
}

/// One mounted sensor's state.
#[derive(Debug, Clone)]
enum Family {
    Tof(tof::Tof),
    Bumper(bumper::Bumper),
    Imu(imu::Imu),
    Light(light::LightSensor),
    Beacon(beacon::BeaconReceiver),
    Infrared(beacon::IrReceiver),
    Rssi(rf::Rssi),
    Mic(sound::Microphone),
    Temp(thermal::AirTemperature),
    Power(power_monitor::PowerMonitor),
    Mcu(thermal::McuTemperature),
}

#[derive(Debug, Clone)]
struct Mounted {
    mount: SensorMount,
    unit: Family,
    stream: NoiseStream,
}

/// All sensors of the robot.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    mounted: Vec<Mounted>,
    channels: Vec<ChannelInfo>,
}

impl SensorSuite {
    /// Builds the suite; per-sensor biases are drawn here from each sensor's stream.
    pub fn new(mounts: &[SensorMount], beam_names: &[String], world_seed: u64) -> Self {
        let mut channels = Vec::new();
        let mut mounted = Vec::new();
        for m in mounts {
            let mut stream = NoiseStream::named(world_seed, &format!("sensor/{}", m.id));
            let ch = |suffix: &str, unit: Unit| ChannelInfo {
                name: if suffix.is_empty() {
                    m.id.clone()
                } else {
                    format!("{}.{}", m.id, suffix)
                },
                unit,
            };
            let unit = match &m.kind {
                SensorKind::Tof(p) => {
                    channels.push(ch("", Unit::Metres));
                    Family::Tof(tof::Tof::new(p))
                }
                SensorKind::Bumper => {
                    channels.push(ch("", Unit::Switch));
                    Family::Bumper(bumper::Bumper)
                }
                SensorKind::Imu(p) => {
                    for a in ["ax", "ay", "az"] {
                        channels.push(ch(a, Unit::MetresPerSecondSquared));
                    }
                    for g in ["gx", "gy", "gz"] {
                        channels.push(ch(g, Unit::RadiansPerSecond));
                    }
                    Family::Imu(imu::Imu::new(p, &mut stream))
                }
                SensorKind::Light(p) => {
                    channels.push(ch("", Unit::Lux));
                    Family::Light(light::LightSensor::new(p))
                }
                SensorKind::Beacon(p) => {
                    for b in beam_names {
                        channels.push(ch(b, Unit::MilliwattsPerSquareMetre));
                    }
                    Family::Beacon(beacon::BeaconReceiver::new(p))
                }
                SensorKind::Infrared(p) => {
                    channels.push(ch("", Unit::MilliwattsPerSquareMetre));
                    Family::Infrared(beacon::IrReceiver::new(p))
                }
                SensorKind::Rssi => {
                    channels.push(ch("", Unit::Dbm));
                    Family::Rssi(rf::Rssi::new(world_seed))
                }
                SensorKind::Microphone(p) => {
                    channels.push(ch("", Unit::DbSpl));
                    Family::Mic(sound::Microphone::new(p))
                }
                SensorKind::Temperature(p) => {
                    channels.push(ch("", Unit::Celsius));
                    Family::Temp(thermal::AirTemperature::new(p))
                }
                SensorKind::PowerMonitor(p) => {
                    channels.push(ch("voltage", Unit::Volts));
                    channels.push(ch("current", Unit::Amperes));
                    Family::Power(power_monitor::PowerMonitor::new(p))
                }
                SensorKind::McuTemperature(p) => {
                    channels.push(ch("", Unit::Celsius));
                    Family::Mcu(thermal::McuTemperature::new(p, &mut stream))
                }
            };
            mounted.push(Mounted {
                mount: m.clone(),
                unit,
                stream,
            });
        }
        Self { mounted, channels }
    }

    /// Channel names and units, in frame order.
    pub fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }

    /// Reads every sensor into `out` (cleared first).
    pub fn read(&mut self, ctx: &SenseContext<'_>, out: &mut Vec<f32>) {
        out.clear();
        for m in &mut self.mounted {
            let s = &mut m.stream;
            let pose = &m.mount.pose;
            match &mut m.unit {
                Family::Tof(u) => out.push(u.read(ctx, pose, s)),
                Family::Bumper(u) => out.push(u.read(ctx)),
                Family::Imu(u) => out.extend_from_slice(&u.read(ctx, pose, s)),
                Family::Light(u) => out.push(u.read(ctx, pose, s)),
                Family::Beacon(u) => u.read(ctx, pose, s, out),
                Family::Infrared(u) => out.push(u.read(ctx, pose, s)),
                Family::Rssi(u) => out.push(u.read(ctx, pose, s)),
                Family::Mic(u) => out.push(u.read(ctx, pose, s)),
                Family::Temp(u) => out.push(u.read(ctx, pose, s)),
                Family::Power(u) => out.extend_from_slice(&u.read(ctx, s)),
                Family::Mcu(u) => out.push(u.read(ctx, s)),
            }
        }
    }

    /// Feeds every stream's state and every stateful sensor into a hash.
    pub fn hash_into(&self, h: &mut Fnv1a64) {
        for m in &self.mounted {
            m.stream.hash_into(h);
            if let Family::Imu(u) = &m.unit {
                u.hash_into(h);
            }
        }
    }
}
