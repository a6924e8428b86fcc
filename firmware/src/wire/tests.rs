//! Round trips, exact worst-case sizes, and the frame checks.

use super::sizes::{
    action_frame_msg_max_len, board_message_max_len, config_max_len, host_message_max_len,
    sensor_frame_msg_max_len,
};
use super::*;
use crate::board::reference::{ACTUATORS, SENSORS};
use crate::board::reference_couplings::reference_config;
use crate::fixed_point::Fx;
use crate::organism::OrganismConfig;
use crate::organism::coupling::{
    Coupling, FuelGauge, MAX_COUPLINGS, Mode, OCV_POINTS, Transform, Variable,
};
use crate::organism::params::{Ablations, Band, OrganismParams};
use crate::schema::{ActuatorChannel, ChannelKind, ChannelName, SensorChannel};
use heapless::{String, Vec};

const S: usize = WIRE_MAX_SENSORS;
const A: usize = WIRE_MAX_ACTUATORS;

fn full_chunk() -> TransferChunk {
    let mut bytes = Vec::new();
    for i in 0..CHUNK_LEN {
        bytes.push((i % 255 + 1) as u8).unwrap();
    }
    TransferChunk {
        total_len: u32::MAX,
        offset: u32::MAX,
        payload_crc: u32::MAX,
        bytes,
    }
}

fn extreme_counts<const N: usize>() -> Vec<i16, N> {
    let mut v = Vec::new();
    for i in 0..N {
        v.push(if i % 2 == 0 { i16::MIN } else { i16::MAX })
            .unwrap();
    }
    v
}

fn host_messages() -> [HostMessage<S>; 9] {
    [
        HostMessage::RequestHello,
        HostMessage::Configure(full_chunk()),
        HostMessage::Configure(TransferChunk {
            total_len: 0,
            offset: 0,
            payload_crc: 0,
            bytes: Vec::new(),
        }),
        HostMessage::Sensor(SensorFrameMsg {
            seq: u32::MAX,
            tick: u32::MAX,
            counts: extreme_counts(),
        }),
        HostMessage::Sensor(SensorFrameMsg {
            seq: 0,
            tick: 0,
            counts: Vec::new(),
        }),
        HostMessage::SnapshotGet {
            offset: u32::MAX,
            max_len: u16::MAX,
        },
        HostMessage::SnapshotPut(full_chunk()),
        HostMessage::Reset {
            restore_snapshot: true,
        },
        HostMessage::Reset {
            restore_snapshot: false,
        },
    ]
}

fn longest_log() -> String<LOG_TEXT_LEN> {
    let mut text = String::new();
    while text.push('é').is_ok() {}
    while text.push('x').is_ok() {}
    text
}

fn board_messages() -> [BoardMessage<A>; 12] {
    [
        BoardMessage::Hello(Hello {
            protocol_version: u16::MAX,
            firmware_version: [u8::MAX; 3],
            fingerprint: u32::MAX,
            max_sensors: u8::MAX,
            max_actuators: u8::MAX,
            capacity: u16::MAX,
            capabilities: Capabilities(u32::MAX),
        }),
        BoardMessage::ConfigureAck {
            received_len: u32::MAX,
        },
        BoardMessage::Configured {
            fingerprint: u32::MAX,
        },
        BoardMessage::Action(ActionFrameMsg {
            seq: u32::MAX,
            tick: u32::MAX,
            counts: extreme_counts(),
            cycles: u32::MAX,
            instructions: u32::MAX,
        }),
        BoardMessage::Action(ActionFrameMsg {
            seq: 0,
            tick: 0,
            counts: Vec::new(),
            cycles: 0,
            instructions: 0,
        }),
        BoardMessage::SnapshotChunk(full_chunk()),
        BoardMessage::SnapshotPutAck {
            received_len: u32::MAX,
        },
        BoardMessage::Error {
            code: ErrorCode::SnapshotRejected,
            context: u32::MAX,
        },
        BoardMessage::Log {
            level: LogLevel::Debug,
            text: longest_log(),
        },
        BoardMessage::Log {
            level: LogLevel::Error,
            text: String::new(),
        },
        BoardMessage::Defmt {
            frame: (0..DEFMT_FRAME_LEN).map(|i| (i % 255 + 1) as u8).collect(),
        },
        BoardMessage::Defmt { frame: Vec::new() },
    ]
}

#[test]
fn every_host_message_round_trips_with_extreme_values() {
    for m in host_messages() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = encode_host_message(&m, &mut buf).unwrap();
        assert!(n <= MAX_FRAME_LEN);
        assert_eq!(buf[n - 1], TERMINATOR);
        assert!(!buf[..n - 1].contains(&TERMINATOR));
        assert_eq!(decode_host_message::<S>(&mut buf[..n]), Ok(m.clone()));
        // The terminator is optional on decode.
        let mut again = [0u8; MAX_FRAME_LEN];
        encode_host_message(&m, &mut again).unwrap();
        assert_eq!(decode_host_message::<S>(&mut again[..n - 1]), Ok(m));
    }
}

#[test]
fn every_board_message_round_trips_with_extreme_values() {
    for m in board_messages() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = encode_board_message(&m, &mut buf).unwrap();
        assert!(n <= MAX_FRAME_LEN);
        assert_eq!(decode_board_message::<A>(&mut buf[..n]), Ok(m));
    }
}

#[test]
fn the_hand_computed_maxima_are_exactly_the_extreme_encodings() {
    let mut buf = [0u8; 2 * MAX_FRAME_LEN];
    let len = |m: &dyn erased::Encode, buf: &mut [u8]| m.postcard_len(buf);
    let sensor = SensorFrameMsg::<S> {
        seq: u32::MAX,
        tick: u32::MAX,
        counts: extreme_counts(),
    };
    assert_eq!(len(&sensor, &mut buf), sensor_frame_msg_max_len(S));
    let action = ActionFrameMsg::<A> {
        seq: u32::MAX,
        tick: u32::MAX,
        counts: extreme_counts(),
        cycles: u32::MAX,
        instructions: u32::MAX,
    };
    assert_eq!(len(&action, &mut buf), action_frame_msg_max_len(A));
    let host_longest = host_messages()
        .iter()
        .map(|m| len(m, &mut buf))
        .max()
        .unwrap();
    assert_eq!(host_longest, host_message_max_len(S));
    let board_longest = board_messages()
        .iter()
        .map(|m| len(m, &mut buf))
        .max()
        .unwrap();
    assert_eq!(board_longest, board_message_max_len(A));
    assert_eq!(MAX_MESSAGE_LEN, host_longest.max(board_longest));
    // A chunk of non-zero bytes is COBS's worst case.
    let n = encode_host_message(&HostMessage::<S>::Configure(full_chunk()), &mut buf).unwrap();
    assert!(n <= MAX_FRAME_LEN, "{n} > {MAX_FRAME_LEN}");
}

/// Object-safe postcard length, so the size test can list mixed types.
mod erased {
    pub trait Encode {
        fn postcard_len(&self, buf: &mut [u8]) -> usize;
    }
    impl<T: serde::Serialize> Encode for T {
        fn postcard_len(&self, buf: &mut [u8]) -> usize {
            postcard::to_slice(self, buf).unwrap().len()
        }
    }
}

#[test]
fn the_reference_configuration_round_trips_through_its_canonical_encoding() {
    let config = reference_config::<SENSORS, ACTUATORS>(0xDEAD_BEEF_0123_4567).unwrap();
    let mut buf = [0u8; MAX_CONFIG_LEN];
    let n = encode_config(&config, &mut buf).unwrap();
    assert!(n <= config_max_len(SENSORS, ACTUATORS));
    assert_eq!(
        decode_config::<SENSORS, ACTUATORS>(&buf[..n]),
        Ok(config.clone())
    );
    let mut into = OrganismConfig::<SENSORS, ACTUATORS>::empty();
    assert_eq!(decode_config_into(&buf[..n], &mut into), Ok(()));
    assert_eq!(into, config);
}

fn name() -> ChannelName {
    let mut s = ChannelName::new();
    while s.push('n').is_ok() {}
    s
}

fn worst_config() -> OrganismConfig<S, A> {
    let low = Fx::MIN;
    let mut c = OrganismConfig::<S, A>::empty();
    for _ in 0..S {
        c.schema
            .sensors
            .push(SensorChannel {
                name: name(),
                kind: ChannelKind(u16::MAX),
                min: i16::MIN,
                max: i16::MIN,
                rate_hz: u8::MAX,
                mount_deg: i16::MIN,
                place_bins: u8::MAX,
            })
            .unwrap();
    }
    for _ in 0..A {
        c.schema
            .actuators
            .push(ActuatorChannel {
                name: name(),
                kind: ChannelKind(u16::MAX),
                min: i16::MIN,
                max: i16::MIN,
                rate_limit: i16::MIN,
                safe_min: i16::MIN,
                safe_max: i16::MIN,
                energy_cost: low,
                fatigue_cost: low,
                drift: low,
            })
            .unwrap();
    }
    for _ in 0..MAX_COUPLINGS {
        c.couplings
            .push(Coupling {
                target: Variable::Social,
                mode: Mode::Impulse,
                transform: Transform::FuelGauge(FuelGauge {
                    voltage: u8::MAX,
                    current: u8::MAX,
                    capacity_ma_ticks: i32::MIN,
                    internal_milliohm: u16::MAX,
                    ocv_mv: [i16::MIN; OCV_POINTS],
                    rest_ma: i16::MIN,
                    rest_gain: low,
                }),
                gain: low,
                offset: low,
                inhibited: true,
                modulation: low,
            })
            .unwrap();
    }
    let band = Band { lo: low, hi: low };
    c.params = OrganismParams {
        bands: [band; 7],
        level_tau_ticks: [low; 7],
        persistence: low,
        noise_floor: low,
        noise_ceiling: low,
        safety_recovery: low,
        fatigue_recovery: low,
        boredom_rate: low,
        boredom_relief: low,
        change_mean_tau_ticks: low,
        arousal_tau_ticks: low,
        arousal_full_change: low,
        curiosity_tau_ticks: low,
        social_decay: low,
        delta_deadband: low,
        learn: low,
        decay: low,
        unmatched_decay_factor: u8::MAX,
        credit_rate: low,
        credit_full_scale: low,
        trace_lambda: low,
        contingency_bias: low,
        place_tau_ticks: low,
        td_alpha: low,
        td_gamma: low,
        spatial_bias: low,
        action_deadband: low,
        trend_tau_ticks: low,
        trend_full_scale: low,
        stay_quieting: low,
        tumble_gain: low,
        key_max_rate_hz: u8::MAX,
        critic_weight: low,
        relief_reward: low,
        taxis_rate: low,
        taxis_trace: low,
        taxis_max: low,
        advantage_tau_ticks: low,
        taxis_keep: low,
        taxis_return_tau_ticks: low,
    };
    c.ablations = Ablations {
        no_noise: true,
        frozen_contingencies: true,
        cleared_spatial: true,
        flat_drives: true,
        masked_channels: u32::MAX,
        randomised_channels: u32::MAX,
        energy_decoupled: true,
        no_trend_stay: true,
        no_critic: true,
        no_taxis: true,
    };
    c.seed = u64::MAX;
    c
}

#[test]
fn the_largest_configuration_is_exactly_max_config_len_and_round_trips() {
    let config = worst_config();
    let mut buf = [0u8; MAX_CONFIG_LEN + 16];
    let n = encode_config(&config, &mut buf).unwrap();
    assert_eq!(n, MAX_CONFIG_LEN);
    assert_eq!(decode_config::<S, A>(&buf[..n]), Ok(config));
}

#[test]
fn a_configuration_of_another_format_or_with_trailing_bytes_is_refused() {
    let config = reference_config::<SENSORS, ACTUATORS>(7).unwrap();
    let mut buf = [0u8; MAX_CONFIG_LEN + 1];
    let n = encode_config(&config, &mut buf).unwrap();
    assert_eq!(
        decode_config::<SENSORS, ACTUATORS>(&buf[..n + 1]),
        Err(WireError::TrailingBytes)
    );
    buf[0] = CONFIG_FORMAT + 1;
    assert_eq!(
        decode_config::<SENSORS, ACTUATORS>(&buf[..n]),
        Err(WireError::UnsupportedConfigFormat(CONFIG_FORMAT + 1))
    );
    for cut in 0..n {
        buf[0] = CONFIG_FORMAT;
        assert!(decode_config::<SENSORS, ACTUATORS>(&buf[..cut]).is_err());
    }
}

#[test]
fn a_configuration_does_not_fit_a_smaller_body_build() {
    let config = reference_config::<SENSORS, ACTUATORS>(7).unwrap();
    let mut buf = [0u8; MAX_CONFIG_LEN];
    let n = encode_config(&config, &mut buf).unwrap();
    assert_eq!(decode_config::<4, 2>(&buf[..n]), Err(WireError::Postcard));
}

#[test]
fn the_crc_catches_every_single_bit_flip_of_a_frame() {
    let mut checked = 0;
    for m in host_messages() {
        let mut frame = [0u8; MAX_FRAME_LEN];
        let n = encode_host_message(&m, &mut frame).unwrap();
        for bit in 0..n * 8 {
            let mut bad = frame;
            bad[bit / 8] ^= 1 << (bit % 8);
            assert!(
                decode_host_message::<S>(&mut bad[..n]).is_err(),
                "{m:?} bit {bit}"
            );
            checked += 1;
        }
    }
    for m in board_messages() {
        let mut frame = [0u8; MAX_FRAME_LEN];
        let n = encode_board_message(&m, &mut frame).unwrap();
        for bit in 0..n * 8 {
            let mut bad = frame;
            bad[bit / 8] ^= 1 << (bit % 8);
            assert!(decode_board_message::<A>(&mut bad[..n]).is_err());
            checked += 1;
        }
    }
    assert!(checked > 10_000);
}

#[test]
fn every_truncation_of_a_frame_is_an_error() {
    for m in board_messages() {
        let mut frame = [0u8; MAX_FRAME_LEN];
        let n = encode_board_message(&m, &mut frame).unwrap();
        // Dropping only the terminator still decodes; anything shorter not.
        for cut in 0..n - 1 {
            let mut bad = frame;
            assert!(decode_board_message::<A>(&mut bad[..cut]).is_err(), "{cut}");
        }
    }
}

#[test]
fn empty_interior_zero_and_oversized_frames_are_refused_by_kind() {
    assert_eq!(decode_host_message::<S>(&mut []), Err(WireError::Cobs));
    assert_eq!(decode_host_message::<S>(&mut [0]), Err(WireError::Cobs));
    assert_eq!(
        decode_host_message::<S>(&mut [1, 0, 1]),
        Err(WireError::Cobs)
    );
    assert_eq!(
        decode_host_message::<S>(&mut [1, 1]),
        Err(WireError::Truncated)
    );
    let mut long = [1u8; MAX_FRAME_LEN + 1];
    assert_eq!(decode_host_message::<S>(&mut long), Err(WireError::TooLong));
    // A frame with a good CRC around a payload that is no message.
    let payload = [0x7Fu8];
    let crc = crate::CRC32.checksum(&payload).to_le_bytes();
    let raw = [payload[0], crc[0], crc[1], crc[2], crc[3]];
    let mut frame = [0u8; 16];
    let n = cobs::try_encode(&raw, &mut frame).unwrap();
    assert_eq!(
        decode_host_message::<S>(&mut frame[..n]),
        Err(WireError::Postcard)
    );
    // A good message with a byte appended inside the CRC.
    let raw = [0u8, 9];
    let crc = crate::CRC32.checksum(&raw).to_le_bytes();
    let raw = [raw[0], raw[1], crc[0], crc[1], crc[2], crc[3]];
    let n = cobs::try_encode(&raw, &mut frame).unwrap();
    assert_eq!(
        decode_host_message::<S>(&mut frame[..n]),
        Err(WireError::TrailingBytes)
    );
}

#[test]
fn encoding_into_a_short_buffer_is_refused_not_truncated() {
    let m = HostMessage::<S>::Configure(full_chunk());
    let mut small = [0u8; 64];
    assert_eq!(
        encode_host_message(&m, &mut small),
        Err(WireError::BufferTooSmall)
    );
    let mut exact = [0u8; MAX_FRAME_LEN];
    let n = encode_host_message(&m, &mut exact).unwrap();
    assert_eq!(
        encode_host_message(&m, &mut exact[..n - 1]),
        Err(WireError::BufferTooSmall)
    );
}

#[test]
fn a_body_beyond_the_wire_maxima_is_refused_as_too_long() {
    let m = HostMessage::<200>::Sensor(SensorFrameMsg {
        seq: 0,
        tick: 0,
        counts: extreme_counts(),
    });
    let mut buf = [0u8; 4 * MAX_FRAME_LEN];
    assert_eq!(encode_host_message(&m, &mut buf), Err(WireError::TooLong));
}

#[test]
fn frames_convert_to_and_from_the_core_frames() {
    let mut frame = crate::frame::SensorFrame::<8>::zeroed(42);
    frame.counts[..3].copy_from_slice(&[1, -2, 3]);
    let msg = SensorFrameMsg::from_frame(7, &frame, 3);
    assert_eq!(msg.counts.as_slice(), &[1, -2, 3]);
    assert_eq!(msg.to_frame(), frame);
    let mut action = crate::frame::ActionFrame::<4>::zeroed(42);
    action.counts[..2].copy_from_slice(&[5, -6]);
    action.cost.cycles = 9;
    let msg = ActionFrameMsg::from_frame(7, &action, 2);
    assert_eq!(msg.to_frame(), action);
    assert!(
        Capabilities::SNAPSHOTS
            .union(Capabilities::CYCLE_COUNT)
            .contains(Capabilities::SNAPSHOTS)
    );
}
