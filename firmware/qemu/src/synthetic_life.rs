//! A synthetic life the image lives on both targets: the reference body,
//! seed 1, a deterministic sensor stream, and a checksum of every action.
//! The host build prints the same line as the RV32 build, so CI can prove
//! the core is bit-identical across targets.

use emergent_firmware::board::reference::{ACTUATORS, SENSORS};
use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::frame::SensorFrame;
use emergent_firmware::organism::Organism;

/// Ticks of the synthetic life.
pub const TICKS: u32 = 2000;

/// Contingency capacity of the image's organism, as in the rig's native
/// build, so both backends run the same organism.
pub const CAPACITY: usize = emergent_firmware::organism::DEFAULT_CAPACITY;

/// The organism of the image (both binaries).
pub type Body = Organism<SENSORS, ACTUATORS, CAPACITY>;

/// Configures `organism` in place and lives [`TICKS`] ticks; returns the
/// checksum of the actions, or `None` if the configuration was refused.
pub fn live(organism: &mut Body) -> Option<u32> {
    let config = reference_config::<SENSORS, ACTUATORS>(1).ok()?;
    organism.configure(&config).ok()?;
    let mut checksum: u32 = 0;
    for t in 0..TICKS {
        let mut frame = SensorFrame::zeroed(t);
        for (i, c) in frame.counts.iter_mut().enumerate() {
            *c = ((t as i32 * (7 + i as i32)) % 1000) as i16;
        }
        let action = organism.tick(&frame);
        for c in action.counts {
            checksum = checksum.wrapping_mul(31).wrapping_add(c as u32);
        }
    }
    Some(checksum)
}
