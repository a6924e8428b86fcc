//! Invariant: the serial wire format never panics and never lies. Every
//! decoder (host messages, board messages, configurations) returns an error
//! or a message for any bytes; a valid frame mutated by up to three byte
//! edits never decodes to a different message; every message round-trips
//! and fits `MAX_FRAME_LEN`; and the board agent fed hostile bytes never
//! ticks without a valid sensor frame.

use emergent_firmware::agent::{Agent, NoTickCost};
use emergent_firmware::board::reference::{ACTUATORS, SENSORS};
use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::organism::Organism;
use emergent_firmware::wire::{
    self, ActionFrameMsg, BoardMessage, CHUNK_LEN, Capabilities, DEFMT_FRAME_LEN, ErrorCode, Hello,
    HostMessage, LOG_TEXT_LEN, LogLevel, MAX_CONFIG_LEN, MAX_FRAME_LEN, SensorFrameMsg,
    TransferChunk, WIRE_MAX_ACTUATORS as A, WIRE_MAX_SENSORS as S,
};
use heapless::{String, Vec};
use proptest::prelude::*;
use std::collections::VecDeque;

fn chunk() -> impl Strategy<Value = TransferChunk> {
    (
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        prop::collection::vec(any::<u8>(), 0..=CHUNK_LEN),
    )
        .prop_map(|(total_len, offset, payload_crc, bytes)| TransferChunk {
            total_len,
            offset,
            payload_crc,
            bytes: Vec::from_slice(&bytes).expect("at most CHUNK_LEN bytes"),
        })
}

fn counts<const N: usize>() -> impl Strategy<Value = Vec<i16, N>> {
    prop::collection::vec(any::<i16>(), 0..=N)
        .prop_map(|v| Vec::from_slice(&v).expect("at most N counts"))
}

fn host_message() -> impl Strategy<Value = HostMessage<S>> {
    prop_oneof![
        Just(HostMessage::RequestHello),
        chunk().prop_map(HostMessage::Configure),
        (any::<u32>(), any::<u32>(), counts::<S>()).prop_map(|(seq, tick, counts)| {
            HostMessage::Sensor(SensorFrameMsg { seq, tick, counts })
        }),
        (any::<u32>(), any::<u16>())
            .prop_map(|(offset, max_len)| HostMessage::SnapshotGet { offset, max_len }),
        chunk().prop_map(HostMessage::SnapshotPut),
        any::<bool>().prop_map(|restore_snapshot| HostMessage::Reset { restore_snapshot }),
    ]
}

const CODES: [ErrorCode; 13] = [
    ErrorCode::BadFrame,
    ErrorCode::NotConfigured,
    ErrorCode::SensorCountMismatch,
    ErrorCode::TransferTooLarge,
    ErrorCode::TransferOutOfOrder,
    ErrorCode::TransferInconsistent,
    ErrorCode::TransferCrc,
    ErrorCode::ConfigMalformed,
    ErrorCode::ConfigRejected,
    ErrorCode::SnapshotsUnsupported,
    ErrorCode::SnapshotOffset,
    ErrorCode::NoSnapshot,
    ErrorCode::SnapshotRejected,
];

const LEVELS: [LogLevel; 4] = [
    LogLevel::Error,
    LogLevel::Warn,
    LogLevel::Info,
    LogLevel::Debug,
];

fn board_message() -> impl Strategy<Value = BoardMessage<A>> {
    prop_oneof![
        (
            any::<u16>(),
            any::<[u8; 3]>(),
            any::<u32>(),
            any::<(u8, u8, u16)>(),
            any::<u32>()
        )
            .prop_map(|(protocol_version, firmware_version, fingerprint, m, c)| {
                BoardMessage::Hello(Hello {
                    protocol_version,
                    firmware_version,
                    fingerprint,
                    max_sensors: m.0,
                    max_actuators: m.1,
                    capacity: m.2,
                    capabilities: Capabilities(c),
                })
            }),
        any::<u32>().prop_map(|received_len| BoardMessage::ConfigureAck { received_len }),
        any::<u32>().prop_map(|fingerprint| BoardMessage::Configured { fingerprint }),
        (any::<(u32, u32, u32, u32)>(), counts::<A>()).prop_map(|(n, counts)| {
            BoardMessage::Action(ActionFrameMsg {
                seq: n.0,
                tick: n.1,
                counts,
                cycles: n.2,
                instructions: n.3,
            })
        }),
        chunk().prop_map(BoardMessage::SnapshotChunk),
        any::<u32>().prop_map(|received_len| BoardMessage::SnapshotPutAck { received_len }),
        (0..CODES.len(), any::<u32>()).prop_map(|(i, context)| BoardMessage::Error {
            code: CODES[i],
            context
        }),
        (0..LEVELS.len(), "\\PC{0,96}").prop_map(|(i, s)| {
            let mut text = String::<LOG_TEXT_LEN>::new();
            for c in s.chars() {
                if text.push(c).is_err() {
                    break;
                }
            }
            BoardMessage::Log {
                level: LEVELS[i],
                text,
            }
        }),
        prop::collection::vec(any::<u8>(), 0..=DEFMT_FRAME_LEN).prop_map(|frame| {
            BoardMessage::Defmt {
                frame: Vec::from_slice(&frame).expect("at most DEFMT_FRAME_LEN bytes"),
            }
        }),
    ]
}

#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
}

fn edits() -> impl Strategy<Value = std::vec::Vec<Edit>> {
    let edit = prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
    ];
    prop::collection::vec(edit, 1..=3)
}

fn apply(frame: &mut std::vec::Vec<u8>, edits: &[Edit]) {
    for e in edits {
        let n = frame.len().max(1);
        match *e {
            Edit::Flip(i, b) if !frame.is_empty() => frame[i % n] ^= 1 << b,
            Edit::Replace(i, b) if !frame.is_empty() => frame[i % n] = b,
            Edit::Insert(i, b) => frame.insert(i % (frame.len() + 1), b),
            Edit::Delete(i) if !frame.is_empty() => {
                frame.remove(i % n);
            }
            _ => {}
        }
    }
}

fn host_frame(m: &HostMessage<S>) -> std::vec::Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = wire::encode_host_message(m, &mut buf).expect("fits MAX_FRAME_LEN");
    buf[..n].to_vec()
}

fn board_frame(m: &BoardMessage<A>) -> std::vec::Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = wire::encode_board_message(m, &mut buf).expect("fits MAX_FRAME_LEN");
    buf[..n].to_vec()
}

/// The frame with its terminator dropped decodes the same: an edit that
/// only touches the terminator is no corruption of the message.
fn same_content(a: &[u8], b: &[u8]) -> bool {
    a.strip_suffix(&[0]).unwrap_or(a) == b.strip_suffix(&[0]).unwrap_or(b)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_host_message_round_trips_within_max_frame_len(m in host_message()) {
        let mut frame = host_frame(&m);
        prop_assert!(frame.len() <= MAX_FRAME_LEN);
        prop_assert!(!frame[..frame.len() - 1].contains(&0));
        prop_assert_eq!(wire::decode_host_message::<S>(&mut frame), Ok(m));
    }

    #[test]
    fn every_board_message_round_trips_within_max_frame_len(m in board_message()) {
        let mut frame = board_frame(&m);
        prop_assert!(frame.len() <= MAX_FRAME_LEN);
        prop_assert_eq!(wire::decode_board_message::<A>(&mut frame), Ok(m));
    }

    #[test]
    fn arbitrary_bytes_never_panic_any_decoder(bytes in prop::collection::vec(any::<u8>(), 0..700)) {
        let _ = wire::decode_host_message::<S>(&mut bytes.clone());
        let _ = wire::decode_board_message::<A>(&mut bytes.clone());
        let _ = wire::decode_host_message::<SENSORS>(&mut bytes.clone());
        let _ = wire::decode_board_message::<ACTUATORS>(&mut bytes.clone());
        let _ = wire::decode_config::<SENSORS, ACTUATORS>(&bytes);
        let _ = wire::decode_config::<S, A>(&bytes);
    }

    #[test]
    fn a_mutated_host_frame_never_decodes_to_another_message(m in host_message(), e in edits()) {
        let original = host_frame(&m);
        let mut frame = original.clone();
        apply(&mut frame, &e);
        prop_assume!(!same_content(&frame, &original));
        let decoded = wire::decode_host_message::<S>(&mut frame);
        prop_assert!(decoded.is_err(), "{:?} decoded from a corrupted frame", decoded);
    }

    #[test]
    fn a_mutated_board_frame_never_decodes_to_another_message(m in board_message(), e in edits()) {
        let original = board_frame(&m);
        let mut frame = original.clone();
        apply(&mut frame, &e);
        prop_assume!(!same_content(&frame, &original));
        let decoded = wire::decode_board_message::<A>(&mut frame);
        prop_assert!(decoded.is_err(), "{:?} decoded from a corrupted frame", decoded);
    }

    #[test]
    fn configurations_round_trip_and_mutated_encodings_never_panic(
        seed in any::<u64>(),
        masked in any::<u32>(),
        no_noise in any::<bool>(),
        e in edits(),
    ) {
        let mut config = reference_config::<SENSORS, ACTUATORS>(seed).unwrap();
        config.ablations.masked_channels = masked;
        config.ablations.no_noise = no_noise;
        let mut buf = vec![0u8; MAX_CONFIG_LEN];
        let n = wire::encode_config(&config, &mut buf).unwrap();
        prop_assert_eq!(wire::decode_config::<SENSORS, ACTUATORS>(&buf[..n]), Ok(config));
        let mut bytes = buf[..n].to_vec();
        apply(&mut bytes, &e);
        let _ = wire::decode_config::<SENSORS, ACTUATORS>(&bytes);
    }

    #[test]
    fn hostile_bytes_never_make_the_agent_tick_or_panic(
        noise in prop::collection::vec(any::<u8>(), 0..2000),
        seed in any::<u64>(),
        e in edits(),
    ) {
        // A valid configuration first, so sensor frames could tick; then a
        // valid sensor frame corrupted, and noise.
        let config = reference_config::<SENSORS, ACTUATORS>(seed).unwrap();
        let mut cfg = vec![0u8; MAX_CONFIG_LEN];
        let n = wire::encode_config(&config, &mut cfg).unwrap();
        let mut port = Port::default();
        let mut offset = 0;
        while offset < n {
            let end = (offset + CHUNK_LEN).min(n);
            let m = HostMessage::<SENSORS>::Configure(TransferChunk {
                total_len: n as u32,
                offset: offset as u32,
                payload_crc: emergent_firmware::CRC32.checksum(&cfg[..n]),
                bytes: Vec::from_slice(&cfg[offset..end]).unwrap(),
            });
            let mut buf = [0u8; MAX_FRAME_LEN];
            let len = wire::encode_host_message(&m, &mut buf).unwrap();
            port.input.extend(&buf[..len]);
            offset = end;
        }
        let sensor = HostMessage::<SENSORS>::Sensor(SensorFrameMsg {
            seq: 1,
            tick: 0,
            counts: Vec::from_slice(&[0; SENSORS]).unwrap(),
        });
        let mut bad = {
            let mut buf = [0u8; MAX_FRAME_LEN];
            let len = wire::encode_host_message(&sensor, &mut buf).unwrap();
            buf[..len].to_vec()
        };
        let good = bad.clone();
        apply(&mut bad, &e);
        // A zero inserted outside the frame leaves it intact, between terminators.
        let content = &good[..good.len() - 1];
        let intact = bad.split(|&b| b == 0).any(|segment| segment == content);
        port.input.push_back(0);
        port.input.extend(&bad);
        port.input.push_back(0);
        port.input.extend(&noise);
        let mut organism = Box::new(Organism::<SENSORS, ACTUATORS, 64>::new());
        let mut agent = Agent::new(&mut organism, &mut []);
        for _ in 0..10_000 {
            match agent.poll(&mut port, &mut NoTickCost) {
                Ok(emergent_firmware::agent::Event::Idle) => break,
                Ok(_) => {}
                Err(err) => prop_assert!(false, "{:?}", err),
            }
        }
        prop_assert!(agent.is_configured());
        let ticks = agent.stats().ticks;
        prop_assert!(ticks <= 1);
        if !intact {
            // Only a valid frame ticks; noise could hold one with odds of
            // 2^-32 per frame, never in a committed seed.
            prop_assert_eq!(ticks, 0);
        }
    }
}

#[derive(Default)]
struct Port {
    input: VecDeque<u8>,
}

impl embedded_io::ErrorType for Port {
    type Error = embedded_io::ErrorKind;
}

impl embedded_io::Read for Port {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let n = buf.len().min(self.input.len());
        for (slot, b) in buf.iter_mut().zip(self.input.drain(..n)) {
            *slot = b;
        }
        Ok(n)
    }
}

impl embedded_io::ReadReady for Port {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(!self.input.is_empty())
    }
}

impl embedded_io::Write for Port {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}
