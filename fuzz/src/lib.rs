//! What each fuzz target checks, one function per decoder that takes bytes
//! from outside the firmware: the wire's frames (host and board side), the
//! run configuration, the life-state blob and the flash snapshot slots read
//! at boot; and, with the `files` feature, the rig's input files
//! ([`files`]).
//!
//! The coverage-guided targets in `fuzz/targets/` (nightly, `cargo fuzz`) and the corpus replay test (`tests/corpus.rs`, stable, part of the
//! ordinary test command) call the same functions, so a crash found by
//! fuzzing stays a regression test once its input is in the corpus.
//!
//! Every function panics only when the decoder breaks its contract: a
//! decoder may refuse any input, but it must not panic, must give back what
//! it accepted (re-encoding an accepted value decodes to the same value),
//! and a refused restore must leave the organism untouched.
//!
//! Frames and blobs carry CRCs, which random bytes almost never match, so
//! the wire and blob targets read their first byte as a mode: even, the
//! rest goes to the decoder as it is (the CRC and framing checks); odd, the
//! harness seals the rest with a correct CRC (and COBS framing) first, so
//! the fuzzer reaches the decoders behind the checks.

#[cfg(feature = "files")]
pub mod files;

use embedded_storage::nor_flash::{ErrorType, NorFlashErrorKind, ReadNorFlash};
use emergent_firmware::board::reference::{ACTUATORS, SENSORS};
use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::frame::SensorFrame;
use emergent_firmware::life_state::{self, HEADER_LEN, Header};
use emergent_firmware::organism::{DEFAULT_CAPACITY, Organism, OrganismConfig};
use emergent_firmware::snapshot::{PAGE, SnapshotLayout, restore_latest};
use emergent_firmware::wire::{
    self, MAX_CONFIG_LEN, MAX_FRAME_LEN, WireError, decode_board_message, decode_config,
    decode_host_message, encode_board_message, encode_config, encode_host_message,
};

/// The reference body's sizes: what the board images and the rig build.
const S: usize = SENSORS;
const A: usize = ACTUATORS;
type Reference = Organism<S, A, DEFAULT_CAPACITY>;

/// A host-to-board frame, as the board reads it off the line.
pub fn host_frame(data: &[u8]) {
    round_trip(data, decode_host_message::<S>, encode_host_message::<S>);
}

/// A board-to-host frame, as the host reads it off the line.
pub fn board_frame(data: &[u8]) {
    round_trip(data, decode_board_message::<A>, encode_board_message::<A>);
}

/// Decodes `data` as a frame; a message that decodes must re-encode and
/// decode to itself.
fn round_trip<M: PartialEq + core::fmt::Debug>(
    data: &[u8],
    decode: fn(&mut [u8]) -> Result<M, WireError>,
    encode: fn(&M, &mut [u8]) -> Result<usize, WireError>,
) {
    let mut frame = framed(data);
    if let Ok(message) = decode(&mut frame) {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = encode(&message, &mut out).expect("an accepted message re-encodes");
        let again = decode(&mut out[..n]).expect("and decodes");
        assert_eq!(again, message, "a message survives the round trip");
    }
}

/// A run configuration as the board assembles it from `Configure` chunks.
/// One the organism accepts must also run: a few ticks of hostile frames.
pub fn configuration(data: &[u8]) {
    let Ok(config) = decode_config::<S, A>(data) else {
        return;
    };
    let mut out = [0u8; MAX_CONFIG_LEN];
    let n = encode_config(&config, &mut out).expect("an accepted configuration re-encodes");
    assert_eq!(decode_config::<S, A>(&out[..n]).as_ref(), Ok(&config));
    let mut organism = Box::new(Reference::new());
    if organism.configure(&config).is_ok() {
        for (tick, fill) in [i16::MIN, i16::MAX, 0, -1, 1, i16::MIN, i16::MAX]
            .into_iter()
            .enumerate()
        {
            let _ = organism.tick(&SensorFrame {
                tick: tick as u32,
                counts: [fill; S],
            });
        }
    }
}

/// A life-state blob restored into the reference organism: all or nothing.
pub fn life_state_blob(data: &[u8]) {
    let mut organism = lived();
    let before = organism.life().clone();
    let blob = match data.split_first() {
        Some((mode, body)) if mode & 1 == 1 => sealed_blob(body, organism.config()),
        _ => data.to_vec(),
    };
    let mut src = blob.as_slice();
    if life_state::restore(&mut organism, &mut src).is_err() {
        assert!(
            *organism.life() == before,
            "a refused restore changes nothing"
        );
    }
}

/// Two flash snapshot slots as boot finds them, restored into the reference
/// organism: boot never panics, and finding nothing valid changes nothing.
pub fn snapshot_slots(data: &[u8]) {
    let slot_len = 4096u32;
    let layout = SnapshotLayout { base: 0, slot_len };
    let mut flash = Flash(vec![0xFF; 2 * slot_len as usize]);
    let (mode, rest) = data.split_first().unwrap_or((&0, &[]));
    let mut organism = lived();
    let half = rest.len() / 2;
    for (slot, part) in [&rest[..half], &rest[half..]].into_iter().enumerate() {
        let base = slot * slot_len as usize;
        let image = if mode >> slot & 1 == 1 {
            sealed_blob(part, organism.config())
        } else {
            part.to_vec()
        };
        // The header at the slot's start, the body from its second page.
        let (header, body) = image.split_at(image.len().min(HEADER_LEN));
        flash.0[base..base + header.len()].copy_from_slice(header);
        let room = slot_len as usize - PAGE;
        let body = &body[..body.len().min(room)];
        flash.0[base + PAGE..base + PAGE + body.len()].copy_from_slice(body);
    }
    let before = organism.life().clone();
    if restore_latest(&mut organism, &mut flash, &layout).is_none() {
        assert!(
            *organism.life() == before,
            "no valid snapshot changes nothing"
        );
    }
}

/// The reference organism after a few ticks, so a restore has something
/// to overwrite (and to leave alone).
fn lived() -> Box<Reference> {
    let mut organism = Box::new(Reference::new());
    let config = reference_config::<S, A>(1).expect("the reference body builds");
    organism
        .configure(&config)
        .expect("the reference configuration is valid");
    for tick in 0..8 {
        let _ = organism.tick(&SensorFrame {
            tick,
            counts: [tick as i16 * 100; S],
        });
    }
    organism
}

/// `data` as a wire frame: as it is, or (odd first byte) the rest sealed
/// with its CRC and COBS-framed, so postcard sees the fuzzer's bytes.
fn framed(data: &[u8]) -> Vec<u8> {
    match data.split_first() {
        Some((mode, payload)) if mode & 1 == 1 => {
            let mut sealed = payload.to_vec();
            sealed.extend_from_slice(&emergent_firmware::CRC32.checksum(payload).to_le_bytes());
            let mut out = cobs::encode_vec(&sealed);
            out.push(wire::TERMINATOR);
            out
        }
        _ => data.to_vec(),
    }
}

/// `body` behind a correct header for `config`'s body schema.
fn sealed_blob(body: &[u8], config: &OrganismConfig<S, A>) -> Vec<u8> {
    let header = Header {
        version: life_state::VERSION,
        sequence: 1,
        fingerprint: config.schema.fingerprint(),
        body_len: body.len() as u32,
        body_crc: emergent_firmware::CRC32.checksum(body),
    };
    let mut blob = header.to_bytes().to_vec();
    blob.extend_from_slice(body);
    blob
}

/// Flash read from memory: all boot needs.
struct Flash(Vec<u8>);

impl ErrorType for Flash {
    type Error = NorFlashErrorKind;
}

impl ReadNorFlash for Flash {
    const READ_SIZE: usize = 1;

    fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
        let at = offset as usize;
        let src = self
            .0
            .get(at..at + bytes.len())
            .ok_or(NorFlashErrorKind::OutOfBounds)?;
        bytes.copy_from_slice(src);
        Ok(())
    }

    fn capacity(&self) -> usize {
        self.0.len()
    }
}
