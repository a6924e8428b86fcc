//! Shared fixtures for the invariant suites in `tests/`: the reference
//! robot's configuration at the build maxima the suites use, and sensor
//! streams to drive it with.
//!
//! The suites assert invariants of the firmware core against any input; the
//! fixtures only decide which body the core lives in.

use emergent_firmware::board::{reference, reference_couplings};
use emergent_firmware::frame::SensorFrame;
use emergent_firmware::organism::{Organism, OrganismConfig};
use proptest::prelude::*;

/// Sensor channels of the builds under test.
pub const S: usize = reference::SENSORS;
/// Actuator channels of the builds under test.
pub const A: usize = reference::ACTUATORS;

/// The reference robot's configuration with `seed`.
pub fn config(seed: u64) -> OrganismConfig<S, A> {
    match reference_couplings::reference_config::<S, A>(seed) {
        Ok(c) => c,
        Err(e) => panic!("the reference body fits its own maxima: {e:?}"),
    }
}

/// A configured organism of capacity `C`.
pub fn organism<const C: usize>(seed: u64) -> Organism<S, A, C> {
    let mut o = Organism::new();
    if let Err(e) = o.configure(&config(seed)) {
        panic!("the reference configuration is valid: {e:?}");
    }
    o
}

/// A deterministic, plausible stream: every channel wanders inside its
/// range with its own period.
pub fn plausible_frame(cfg: &OrganismConfig<S, A>, t: u32) -> SensorFrame<S> {
    let mut f = SensorFrame::zeroed(t);
    for (i, ch) in cfg.schema.sensors.iter().enumerate() {
        let span = i64::from(ch.max) - i64::from(ch.min);
        let period = 37 + 11 * i as i64;
        let phase = (i64::from(t) * 7 + i as i64 * 13) % period;
        f.counts[i] = (i64::from(ch.min) + span * phase / period) as i16;
    }
    f
}

/// Frames that change every channel a lot, so almost every tick stores a
/// new contingency, while the place channels sweep slowly through their
/// ranges, so the organism visits many places (and so many memory sets):
/// how benches and instruction counts fill the memory.
pub fn restless_frame(cfg: &OrganismConfig<S, A>, t: u32) -> SensorFrame<S> {
    let mut f = SensorFrame::zeroed(t);
    let mut x = t.wrapping_mul(0x9e37_79b9) ^ 0x5bd1_e995;
    for (i, ch) in cfg.schema.sensors.iter().enumerate() {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        f.counts[i] = if ch.place_bins > 0 {
            let period = 600 + 170 * i as u32;
            let phase = i64::from(t % period);
            let span = i64::from(ch.max) - i64::from(ch.min);
            (i64::from(ch.min) + span * phase / i64::from(period)) as i16
        } else {
            x as i16
        };
    }
    f
}

/// Frames of any counts at all.
pub fn any_frames(max_len: usize) -> impl Strategy<Value = Vec<[i16; S]>> {
    prop::collection::vec(prop::array::uniform16(any::<i16>()), 1..max_len)
}

/// Frames meant to break things: extremes, constants, alternation, noise.
pub fn hostile_frames() -> impl Strategy<Value = Vec<[i16; S]>> {
    let extreme = prop_oneof![Just(i16::MIN), Just(i16::MAX), Just(0i16), Just(-1i16)];
    prop_oneof![
        // One extreme value everywhere, held.
        (extreme.clone(), 1usize..400).prop_map(|(v, n)| vec![[v; S]; n]),
        // Alternating between two values every tick.
        (any::<i16>(), any::<i16>(), 1usize..400).prop_map(|(a, b, n)| (0..n)
            .map(|i| [if i % 2 == 0 { a } else { b }; S])
            .collect()),
        // Per-channel extremes at random.
        prop::collection::vec(prop::array::uniform16(extreme), 1..400),
        // Anything.
        any_frames(400),
    ]
}

/// Turns raw counts into numbered frames.
pub fn frames(raw: &[[i16; S]]) -> impl Iterator<Item = SensorFrame<S>> + '_ {
    raw.iter().enumerate().map(|(t, counts)| SensorFrame {
        tick: t as u32,
        counts: *counts,
    })
}
