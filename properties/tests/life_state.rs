//! Invariant: a life-state blob round-trips exactly, and any damage to it is
//! a typed error, never a panic and never a silently different organism.
//! - Encoding then restoring gives the identical life, and the restored
//!   organism goes on exactly as the original (same RNG stream).
//! - Every truncation of a valid blob is refused.
//! - Every random bit flip of a valid blob is refused.
//! - Arbitrary bytes are refused without panicking.

use emergent_firmware::life_state::{self, DecodeError};
use emergent_properties::{A, S, any_frames, config, frames, organism, plausible_frame};
use proptest::prelude::*;

const C: usize = 256;
const LEN: usize = life_state::max_blob_len(S, A, C);

fn lived(seed: u64, ticks: u32) -> emergent_firmware::organism::Organism<S, A, C> {
    let cfg = config(seed);
    let mut o = organism::<C>(seed);
    for t in 0..ticks {
        o.tick(&plausible_frame(&cfg, t));
    }
    o
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn a_paused_and_resumed_life_is_identical_to_an_unpaused_one(
        seed in any::<u64>(),
        ticks in 0u32..400,
        after in any_frames(100),
    ) {
        let mut original = lived(seed, ticks);
        let mut blob = vec![0u8; LEN];
        let n = life_state::encode(&original, 7, &mut blob).expect("fits");
        let mut resumed = organism::<C>(seed ^ 0xdead_beef);
        let report = life_state::restore(&mut resumed, &mut &blob[..n]).expect("restores");
        prop_assert_eq!(report.header.sequence, 7);
        prop_assert!(!report.remapped);
        prop_assert_eq!(resumed.life(), original.life());
        for f in frames(&after) {
            prop_assert_eq!(resumed.tick(&f), original.tick(&f));
        }
    }

    #[test]
    fn every_bit_flip_is_a_typed_error(seed in any::<u64>(), ticks in 0u32..200, bit in any::<prop::sample::Index>()) {
        let o = lived(seed, ticks);
        let mut blob = vec![0u8; LEN];
        let n = life_state::encode(&o, 0, &mut blob).expect("fits");
        let at = bit.index(n * 8);
        blob[at / 8] ^= 1 << (at % 8);
        let mut target = organism::<C>(1);
        let before = target.clone();
        let r = life_state::restore(&mut target, &mut &blob[..n]);
        prop_assert!(matches!(
            r,
            Err(DecodeError::BadMagic | DecodeError::HeaderCrc | DecodeError::BodyCrc
                | DecodeError::UnsupportedVersion(_) | DecodeError::Truncated)
        ), "{:?}", r);
        prop_assert_eq!(target, before);
    }

    #[test]
    fn every_truncation_is_a_typed_error(seed in any::<u64>(), cut in any::<prop::sample::Index>()) {
        let o = lived(seed, 50);
        let mut blob = vec![0u8; LEN];
        let n = life_state::encode(&o, 0, &mut blob).expect("fits");
        let mut target = organism::<C>(1);
        prop_assert!(life_state::restore(&mut target, &mut &blob[..cut.index(n)]).is_err());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..2048)) {
        let mut target = organism::<C>(1);
        prop_assert!(life_state::restore(&mut target, &mut &bytes[..]).is_err());
    }
}

#[test]
fn blobs_with_a_valid_crc_but_malformed_records_are_refused() {
    // Forge a blob whose CRCs are right but whose body is garbage: the
    // decoder must still answer with an error, not a panic.
    let o = lived(3, 10);
    let mut blob = vec![0u8; LEN];
    let n = life_state::encode(&o, 0, &mut blob).expect("fits");
    for junk in [0x00u8, 0xFF, 0x80] {
        let mut forged = blob[..n].to_vec();
        forged[life_state::HEADER_LEN..].fill(junk);
        let mut header = life_state::read_header(&mut &forged[..]).expect("header intact");
        header.body_crc = emergent_firmware::CRC32.checksum(&forged[life_state::HEADER_LEN..]);
        forged[..life_state::HEADER_LEN].copy_from_slice(&header.to_bytes());
        let mut target = organism::<C>(1);
        let before = target.clone();
        let r = life_state::restore(&mut target, &mut &forged[..]);
        assert!(
            matches!(
                r,
                Err(DecodeError::Malformed { .. } | DecodeError::DoesNotFit)
            ),
            "{junk:#x}: {r:?}"
        );
        assert_eq!(
            target, before,
            "a refused blob leaves the organism untouched"
        );
    }
}
