//! # emergent-station (placeholder)
#![no_std]
