//! # emergent-station
//!
//! The charging dock's own controller, written to run unchanged on a cheap
//! station MCU (or inside the twin, which calls the same code).
//!
//! Each [`Station::step`] takes what the dock's ADCs measure at its contacts
//! — voltage, current, temperature — and the current time in milliseconds,
//! and returns what the dock does: the setpoints of its CC/CV power stage
//! ([`SourceCommand`]) and the profile of its emitters (LED, RF beacon,
//! audio; [`EmitterProfile`]). The state machine is
//! IDLE → CHARGING → FULL, with FAULT reachable from every state:
//!
//! - IDLE: output off; a battery is recognised only by the voltage it
//!   presents through the contact resistance. There is no protocol and never
//!   an "I am a charger" message: the robot only experiences physics and
//!   emissions. The IDLE emitters are the attractor (bright steady light,
//!   dense beacon, hum).
//! - CHARGING: soft start, then constant current until the contact voltage
//!   reaches the CV setpoint (4.2 V), then constant voltage while the current
//!   tapers; FULL when it stays below the termination current (C/10).
//! - FULL: output off; back to CHARGING when the presented voltage sags below
//!   the recharge threshold, to IDLE when the contact opens.
//! - FAULT: over-current, over-temperature, reverse polarity, over-voltage,
//!   charge timeout. Output off, latched; see [`controller`] for the clearing
//!   rule.
//!
//! What it must not know: the robot's firmware, the twin, the rig. It sees
//! only its own measurements and its own clock value, passed in.
//!
//! Arithmetic is integer only (millivolts, milliamps, deci-degrees Celsius,
//! milliseconds): a station MCU such as a Cortex-M0 or an RV32IMC has no FPU,
//! and integer code also makes every step bit-exact on every target.
//!
//! Invariants: `no_std`, no `alloc`, no `unsafe`, no panics on any input; a
//! step does bounded work; time is passed in and may wrap (`u32` ms).
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]

pub mod config;
pub mod controller;
pub mod emitter;

pub use config::{StationConfig, StationConfigError};
pub use controller::{
    ChargePhase, Fault, SourceCommand, Station, StationInputs, StationOutput, StationState,
};
pub use emitter::{
    AudioMode, BeaconProfile, EmitterProfile, EmitterProfiles, LedPattern, LedProfile, Rgb,
};
