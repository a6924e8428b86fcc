//! The board layer: drivers for the reference robot's chips, and the wiring
//! table that turns their outputs into sensor frames and action frames into
//! motor and LED commands.
//!
//! This is the only place in the firmware that knows chips, registers, pins
//! and physical units. The organism core never imports `board`: it sees a
//! [`SensorFrame`](crate::frame::SensorFrame) of counts, a
//! [`BodySchema`](crate::schema::BodySchema), and answers with an
//! [`ActionFrame`](crate::frame::ActionFrame).
//!
//! Shape:
//! - one file per part: [`adc`] (photodiodes, temperature sensor,
//!   microphone, infrared receivers), [`ina219`] (battery power monitor), [`mpu6050`] (IMU),
//!   [`tof`] (VL53L1X-class range sensor), [`bumper`], [`motor`], [`led`];
//! - each I²C driver exposes its register map as a public `regs` module, so
//!   the rig's virtual devices answer at the same addresses without a second
//!   copy of the map;
//! - drivers have their own methods and consume embedded-hal 1.0 traits
//!   ([`embedded_hal::i2c::I2c`], [`embedded_hal::pwm::SetDutyCycle`],
//!   [`embedded_hal::digital::InputPin`]) or the crate's own [`adc::Adc`], so
//!   a driver cannot tell a real bus from a virtual one;
//! - [`kinds`] names the well-known [`ChannelKind`](crate::schema::ChannelKind)
//!   tags, [`wiring`] maps driver outputs to channel indices, and
//!   [`reference`](mod@reference) describes the reference robot's body.
//!
//! Invariants, each defended by the unit tests at the bottom of its file:
//! - no driver panics on any bus data: every byte pattern decodes to a value
//!   or a typed error;
//! - driver errors are small `Copy` enums (when the bus error is `Copy`)
//!   wrapping the bus error, and map onto embedded-hal error kinds;
//! - the hot path (reading, wiring, routing) uses integer arithmetic only;
//! - no allocation, no `unsafe`, no `unwrap`.

pub mod adc;
pub mod bumper;
pub mod ina219;
pub mod kinds;
pub mod led;
pub mod motor;
pub mod mpu6050;
pub mod reference;
pub mod reference_couplings;
mod register;
pub mod tof;
pub mod wiring;

pub use adc::{
    Adc, AdcError, IrReceiver, LightPolarity, LinearSensor, LinearTemperature, LogDetector,
    Microphone, Photodiode,
};
pub use bumper::{Bumper, BumperError, ContactPolarity};
pub use ina219::{BusRange, Ina219, Ina219Config, Ina219ConfigError, Ina219Error, PowerSample};
pub use led::{Colour, LedError, LedPolarity, RgbLed};
pub use motor::{Decay, HBridge, MotorError};
pub use mpu6050::{AccelRange, GyroRange, ImuSample, Mpu6050, Mpu6050Error};
pub use reference::{ReferenceBody, ReferenceBodyError, reference_body};
pub use tof::{Range, RangeStatus, Tof, TofError};
pub use wiring::{
    Axis, BoardCommands, BoardWiring, FillReport, Output, Reading, Sample, WiringError,
};
