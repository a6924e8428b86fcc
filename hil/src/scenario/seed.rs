//! Named random streams from the scenario's one seed.
//!
//! What it does: `derive_seed(seed, stream)` gives each consumer (the twin,
//! the organism, perturbations, fault injection) its own seed, so adding a
//! draw to one stream never shifts another.
//!
//! The derivation, fixed forever because recordings depend on it:
//! `h = FNV-1a-64(stream as UTF-8)` (offset basis `0xcbf29ce484222325`,
//! prime `0x100000001b3`), then `splitmix64(seed ^ h)` with the standard
//! SplitMix64 finaliser (`+ 0x9e3779b97f4a7c15`, then xor-shift-multiply by
//! `0xbf58476d1ce4e5b9` and `0x94d049bb133111eb` at shifts 30, 27, 31).
//!
//! What it must not know: what the streams are used for.
//!
//! Invariants: pure and total: same inputs, same output, on every target.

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
/// use emergent_hil::scenario::derive_seed;
/// assert_ne!(derive_seed(1, "twin"), derive_seed(1, "organism"));
/// assert_eq!(derive_seed(7, "twin"), derive_seed(7, "twin"));
/// ```
pub fn derive_seed(seed: u64, stream: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in stream.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    splitmix64(seed ^ h)
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_derivation_is_pinned_to_known_values() {
        // FNV-1a-64("") is the offset basis; SplitMix64 of 0 is a published value.
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(
            derive_seed(0xcbf2_9ce4_8422_2325, ""),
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
            let mut seen: Vec<u64> = streams.iter().map(|s| derive_seed(seed, s)).collect();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), streams.len());
        }
        assert_ne!(derive_seed(1, STREAM_TWIN), derive_seed(2, STREAM_TWIN));
    }
}
