//! What the fuzz targets of the rig's input files check: recordings given
//! to `rig replay`, and scenario, sweep and dock design files.
//!
//! Each decoder may refuse any input with an error, but must not panic, and
//! what it accepts must be usable: an accepted scenario passes or fails
//! `rig check` (its body, wiring and world are built), an accepted dock
//! design builds its world, and a recording that ends early says where,
//! within the bytes it was given.

use std::path::Path;

use emergent_hil::envelope::DockDesign;
use emergent_hil::record::telemetry::read_recording_bytes;
use emergent_hil::scenario::Scenario;
use emergent_hil::sweep::SweepFile;
use emergent_twin::world::World;

/// A recording, as `rig replay` reads it.
pub fn recording(data: &[u8]) {
    let Ok(recording) = read_recording_bytes(data) else {
        return;
    };
    if let Some(end) = recording.ends_early_at {
        assert!(end <= data.len() as u64, "ends at {end} of {}", data.len());
        assert!(!recording.frames.is_empty(), "an early end with no tick");
    }
}

/// A scenario file, as `rig check` and `rig run` read it.
pub fn scenario(data: &[u8]) {
    let Ok(text) = core::str::from_utf8(data) else {
        return;
    };
    if let Ok(scenario) = Scenario::parse(text, "fuzz.toml") {
        let _ = emergent_hil::lockstep::check(&scenario);
    }
}

/// A sweep file, as `rig sweep` reads it.
pub fn sweep(data: &[u8]) {
    let Ok(text) = core::str::from_utf8(data) else {
        return;
    };
    let _ = SweepFile::parse(text, Path::new("sweeps/fuzz.toml"));
}

/// A dock design file, as `rig dock-envelope` reads it.
pub fn dock_design(data: &[u8]) {
    let Ok(text) = core::str::from_utf8(data) else {
        return;
    };
    if let Ok(design) = DockDesign::parse(text, "fuzz.toml") {
        let _ = World::new(design.world(), 0);
    }
}
