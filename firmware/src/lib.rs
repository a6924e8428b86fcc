//! # emergent-firmware
//!
//! The firmware of the organism robot: a homeostatic core loop (physiology,
//! drives, contingency and spatial memory, stochastic action), its body
//! schema, its life state and flash snapshots, and the board drivers that
//! turn real chips into sensor frames.
//!
//! What it must not know: the twin, the rig, the station, or what any channel
//! *means*. The core sees channel indices and a body schema; the board layer
//! ([`board`]) is the only place that knows chips, and it stays outside the
//! core.
//!
//! Promises, each defended by a test or a property suite:
//! - `no_std`, no `alloc`, no `unsafe` (with feature `defmt`, only the
//!   defmt logger's impl in `agent::defmt_log`);
//! - a tick never allocates and touches a bounded subset of memory;
//! - the same schema, parameters and seed give the same actions, bit for bit;
//! - decoding a life-state blob never panics.
#![no_std]
// Feature `defmt` allows `unsafe` in the logger's module alone; the
// workspace lint denies it everywhere else.
#![cfg_attr(not(feature = "defmt"), forbid(unsafe_code))]

pub mod agent;
pub mod board;
pub mod fixed_point;
pub mod frame;
pub mod life_state;
pub mod organism;
pub mod schema;
pub mod snapshot;
pub mod wire;

/// The CRC-32 used for fingerprints, blobs and snapshots (ISO-HDLC, as zlib).
pub static CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
