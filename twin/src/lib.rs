//! # emergent-twin
//!
//! emergent-twin: the robot's physical world and hardware — the arena, the
//! robot body, the dock funnel and its spring contacts, the battery, the
//! motors, heat, and the robot's NOR flash chip. It synthesises every physical
//! reading (volts, metres, rad/s, lux, dBm ...) the robot's sensors would see.
//!
//! It must not know the firmware's internals: no firmware type, no channel
//! meaning, no snapshot format. It may drive the station controller
//! (`emergent-station`) as the dock's electronics, through its public inputs
//! and outputs only.
//!
//! Invariants: every step takes its time step as an argument (no clock is
//! read), randomness is seeded, and the same inputs give the same outputs bit
//! for bit.

pub mod battery;
pub mod dock_circuit;
pub mod flash;
pub mod motor;
pub mod power_rail;
pub mod world;
