//! Named random streams from the scenario's one seed.
//!
//! What it does: `scenario_stream_seed(seed, stream)` gives each consumer (the twin,
//! the organism, perturbations, fault injection) its own seed, so adding a
//! draw to one stream never shifts another.
//!
//! The derivation, fixed forever because recordings depend on it:
//! `h = FNV-1a-64(stream as UTF-8)` (offset basis `0xcbf29ce484222325`,
//! prime `0x100000001b3`), then `splitmix64(seed ^ h)` with the standard
//! SplitMix64 finaliser (`+ 0x9e3779b97f4a7c15`, then xor-shift-multiply by
//! `0xbf58476d1ce4e5b9` and `0x94d049bb133111eb` at shifts 30, 27, 31).
//!
//! The twin derives its own sensor streams from the world seed with
//! `twin_stream_seed`, which hashes the seed together with the name; the two
//! derivations share their primitives (FNV-1a-64, the SplitMix64 finaliser)
//! but not their arrangement, and stay apart because recordings and golden
//! hashes depend on each as it is.
//!
//! What it must not know: what the streams are used for.
//!
//! Invariants: pure and total: same inputs, same output, on every target.

use emergent_twin::world::noise::{Fnv1a64, splitmix64_finalise};

/// The organism's stream (its action noise), handed to the firmware.
pub const STREAM_ORGANISM: &str = "organism";
/// The twin's stream (sensor noise, shadowing, fading).
pub const STREAM_TWIN: &str = "twin";
/// The perturbation stream (any randomness a perturbation needs).
pub const STREAM_PERTURBATION: &str = "perturbation";
/// The fault-injection stream (link and device faults).
pub const STREAM_FAULT: &str = "fault";

/// The seed of stream `stream` under the scenario seed `seed` (see the
/// module doc for the exact derivation).
///
/// ```
/// use emergent_hil::scenario::scenario_stream_seed;
/// assert_ne!(scenario_stream_seed(1, "twin"), scenario_stream_seed(1, "organism"));
/// assert_eq!(scenario_stream_seed(7, "twin"), scenario_stream_seed(7, "twin"));
/// ```
pub fn scenario_stream_seed(seed: u64, stream: &str) -> u64 {
    let mut h = Fnv1a64::default();
    h.bytes(stream.as_bytes());
    splitmix64(seed ^ h.finish())
}

/// SplitMix64: one step of its counter (the golden-ratio increment), then
/// its finaliser.
fn splitmix64(x: u64) -> u64 {
    splitmix64_finalise(x.wrapping_add(0x9e37_79b9_7f4a_7c15))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_derivation_is_pinned_to_known_values() {
        // FNV-1a-64("") is the offset basis; SplitMix64 of 0 is a published value.
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(
            scenario_stream_seed(0xcbf2_9ce4_8422_2325, ""),
            0xe220_a839_7b1d_cdaf
        );
    }

    #[test]
    fn every_stream_gets_a_different_seed_and_seeds_stay_apart() {
        let streams = [
            STREAM_ORGANISM,
            STREAM_TWIN,
            STREAM_PERTURBATION,
            STREAM_FAULT,
        ];
        for seed in [0, 1, 42, u64::MAX] {
            let mut seen: Vec<u64> = streams
                .iter()
                .map(|s| scenario_stream_seed(seed, s))
                .collect();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), streams.len());
        }
        assert_ne!(
            scenario_stream_seed(1, STREAM_TWIN),
            scenario_stream_seed(2, STREAM_TWIN)
        );
    }
}
