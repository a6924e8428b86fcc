//! Invariant defended: `read_recording` of any byte string — a valid
//! recording truncated anywhere, or with any byte flipped — returns a value
//! or a `RecordError`, and never panics. A truncation is an error, or (past
//! a complete chunk, as a killed run leaves it) the recording's first ticks
//! exactly, marked as ending at the cut.

mod record_common;

use std::sync::OnceLock;

use emergent_hil::record::TelemetryWriter;
use emergent_hil::record::telemetry::read_recording_bytes;
use proptest::prelude::*;
use record_common::{events, meta, record, scene, scratch};

/// A small valid recording, written once.
fn valid() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = scratch("malformed-source");
        let path = dir.join("small.mcap");
        let docked = [20..40, 44..48];
        let off = 50..60;
        let mut w = TelemetryWriter::create(&path, &meta(), scene(), None).expect("create");
        for i in 0..80 {
            w.tick(&record(i, &docked, &off)).expect("tick");
            w.events(&events(i, &docked, &off)).expect("events");
        }
        w.finish().expect("finish");
        std::fs::read(&path).expect("read")
    })
}

#[test]
fn the_untouched_file_reads() {
    let rec = read_recording_bytes(valid()).expect("valid");
    assert_eq!(rec.frames.len(), 80);
}

#[test]
fn an_empty_file_and_foreign_bytes_are_errors() {
    assert!(read_recording_bytes(&[]).is_err());
    assert!(read_recording_bytes(b"not an mcap file at all").is_err());
    assert!(
        emergent_hil::record::read_recording(std::path::Path::new("/nonexistent/x.mcap")).is_err()
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn a_truncated_recording_is_an_error_or_its_first_ticks(cut in 0usize..1_000_000) {
        let bytes = valid();
        let cut = cut % bytes.len();
        if let Ok(prefix) = read_recording_bytes(&bytes[..cut]) {
            let whole = read_recording_bytes(bytes).expect("valid");
            prop_assert_eq!(prefix.ends_early_at, Some(cut as u64));
            prop_assert!(!prefix.frames.is_empty());
            prop_assert!(prefix.frames.len() <= whole.frames.len());
            prop_assert_eq!(&prefix.frames[..], &whole.frames[..prefix.frames.len()]);
            prop_assert_eq!(prefix.meta, whole.meta);
        }
    }

    #[test]
    fn a_recording_with_flipped_bytes_never_panics(
        flips in proptest::collection::vec((0usize..1_000_000, 1u8..=255), 1..4)
    ) {
        let mut bytes = valid().to_vec();
        for (at, mask) in flips {
            let n = bytes.len();
            bytes[at % n] ^= mask;
        }
        let _ = read_recording_bytes(&bytes);
    }
}
