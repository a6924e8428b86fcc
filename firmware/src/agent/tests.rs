//! The agent driven over an in-memory serial link by a tiny host, with and
//! without a seeded fault injector, against an organism ticked directly.

extern crate std;

use super::*;
use crate::board::reference::{ACTUATORS, SENSORS};
use crate::board::reference_couplings::reference_config;
use crate::frame::{ActionFrame, SensorFrame, TickCost};
use crate::wire::{LOG_TEXT_LEN, encode_config, encode_host_message};
use std::boxed::Box;
use std::collections::VecDeque;
use std::vec;
use std::vec::Vec as StdVec;

const CAP: usize = 64;
type Body = Organism<SENSORS, ACTUATORS, CAP>;

/// A seeded fault injector on one direction of the link: flips a bit,
/// drops a byte or repeats it, each with probability `1 / every`.
struct Faults {
    state: u64,
    every: u64,
}

impl Faults {
    fn next(&mut self) -> u64 {
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        self.state
    }

    fn pass(&mut self, byte: u8, out: &mut VecDeque<u8>) {
        let r = self.next();
        match (r % self.every, (r >> 32) % 3) {
            (0, 0) => out.push_back(byte ^ (1 << ((r >> 40) % 8))),
            (0, 1) => {}
            (0, _) => {
                out.push_back(byte);
                out.push_back(byte);
            }
            _ => out.push_back(byte),
        }
    }
}

/// Two byte queues and optional faults on each direction.
#[derive(Default)]
struct Line {
    to_board: VecDeque<u8>,
    to_host: VecDeque<u8>,
    faults_in: Option<Faults>,
    faults_out: Option<Faults>,
}

/// The board's end of the line.
struct BoardPort<'l>(&'l mut Line);

impl embedded_io::ErrorType for BoardPort<'_> {
    type Error = ErrorKind;
}

impl Read for BoardPort<'_> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, ErrorKind> {
        let mut n = 0;
        while n < buf.len() {
            let Some(b) = self.0.to_board.pop_front() else {
                break;
            };
            buf[n] = b;
            n += 1;
        }
        Ok(n)
    }
}

impl ReadReady for BoardPort<'_> {
    fn read_ready(&mut self) -> Result<bool, ErrorKind> {
        Ok(!self.0.to_board.is_empty())
    }
}

impl Write for BoardPort<'_> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, ErrorKind> {
        for &b in buf {
            match &mut self.0.faults_out {
                Some(f) => f.pass(b, &mut self.0.to_host),
                None => self.0.to_host.push_back(b),
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), ErrorKind> {
        Ok(())
    }
}

/// A meter that counts its brackets and reports a fixed cost.
#[derive(Default)]
struct CountingMeter {
    starts: u32,
    stops: u32,
}

impl TickCostMeter for CountingMeter {
    fn capabilities(&self) -> Capabilities {
        Capabilities::CYCLE_COUNT
    }
    fn start(&mut self) {
        self.starts += 1;
    }
    fn stop(&mut self) -> TickCost {
        self.stops += 1;
        TickCost {
            cycles: 1234,
            instructions: 0,
        }
    }
}

/// The tiny host: frames messages into the line and reads answers back.
struct Host {
    line: Line,
    rx: FrameAccumulator<MAX_FRAME_LEN>,
    /// The longest snapshot chunk it asks for.
    chunk_len: u16,
}

impl Host {
    fn new() -> Self {
        Self {
            line: Line::default(),
            rx: FrameAccumulator::new(),
            chunk_len: CHUNK_LEN as u16,
        }
    }

    fn send(&mut self, m: &HostMessage<SENSORS>) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = encode_host_message(m, &mut buf).unwrap();
        for &b in &buf[..n] {
            match &mut self.line.faults_in {
                Some(f) => f.pass(b, &mut self.line.to_board),
                None => self.line.to_board.push_back(b),
            }
        }
    }

    /// Lets the board run until it has nothing left to read; returns every
    /// answer that arrived intact.
    fn pump<M: TickCostMeter>(
        &mut self,
        agent: &mut Agent<'_, SENSORS, ACTUATORS, CAP>,
        meter: &mut M,
    ) -> StdVec<BoardMessage<ACTUATORS>> {
        loop {
            let ev = agent.poll(&mut BoardPort(&mut self.line), meter).unwrap();
            if ev == Event::Idle {
                break;
            }
        }
        let mut out = StdVec::new();
        while let Some(b) = self.line.to_host.pop_front() {
            if let Accumulated::Frame(_) = self.rx.push(b)
                && let Ok(m) = wire::decode_board_message(self.rx.frame_mut())
            {
                out.push(m);
            }
        }
        out
    }

    fn exchange<M: TickCostMeter>(
        &mut self,
        agent: &mut Agent<'_, SENSORS, ACTUATORS, CAP>,
        meter: &mut M,
        m: &HostMessage<SENSORS>,
    ) -> StdVec<BoardMessage<ACTUATORS>> {
        self.send(m);
        self.pump(agent, meter)
    }

    /// Sends a whole payload as chunks, retransmitting each until the board
    /// acknowledges it; returns the final answer.
    fn transfer<M: TickCostMeter>(
        &mut self,
        agent: &mut Agent<'_, SENSORS, ACTUATORS, CAP>,
        meter: &mut M,
        payload: &[u8],
        wrap: fn(TransferChunk) -> HostMessage<SENSORS>,
    ) -> BoardMessage<ACTUATORS> {
        let crc = crate::CRC32.checksum(payload);
        let mut offset = 0;
        loop {
            let end = (offset + CHUNK_LEN).min(payload.len());
            let chunk = TransferChunk {
                total_len: payload.len() as u32,
                offset: offset as u32,
                payload_crc: crc,
                bytes: Vec::from_slice(&payload[offset..end]).unwrap(),
            };
            for _ in 0..100 {
                let answers = self.exchange(agent, meter, &wrap(chunk.clone()));
                let done = answers.into_iter().find(|a| match a {
                    BoardMessage::ConfigureAck { received_len }
                    | BoardMessage::SnapshotPutAck { received_len } => {
                        *received_len as usize >= end
                    }
                    BoardMessage::Configured { .. } => true,
                    BoardMessage::Error { code, .. } => *code != ErrorCode::BadFrame,
                    _ => false,
                });
                if let Some(answer) = done {
                    if end == payload.len() {
                        return answer;
                    }
                    break;
                }
            }
            offset = end;
        }
    }

    /// One lockstep tick: retransmits the sensor frame until its action
    /// frame arrives.
    fn tick<M: TickCostMeter>(
        &mut self,
        agent: &mut Agent<'_, SENSORS, ACTUATORS, CAP>,
        meter: &mut M,
        seq: u32,
        frame: &SensorFrame<SENSORS>,
    ) -> ActionFrameMsg<ACTUATORS> {
        let m = HostMessage::Sensor(SensorFrameMsg::from_frame(seq, frame, SENSORS));
        for _ in 0..100 {
            for a in self.exchange(agent, meter, &m) {
                if let BoardMessage::Action(action) = a
                    && action.seq == seq
                {
                    return action;
                }
            }
        }
        panic!("seq {seq} never answered");
    }

    fn snapshot<M: TickCostMeter>(
        &mut self,
        agent: &mut Agent<'_, SENSORS, ACTUATORS, CAP>,
        meter: &mut M,
    ) -> StdVec<u8> {
        let mut blob = StdVec::new();
        loop {
            let offset = blob.len() as u32;
            let get = HostMessage::SnapshotGet {
                offset,
                max_len: self.chunk_len,
            };
            let answers = self.exchange(agent, meter, &get);
            let Some(BoardMessage::SnapshotChunk(c)) = answers.into_iter().next() else {
                panic!("no snapshot chunk at {offset}");
            };
            assert_eq!(c.offset, offset);
            assert!(c.bytes.len() <= usize::from(self.chunk_len));
            blob.extend_from_slice(&c.bytes);
            if blob.len() == c.total_len as usize {
                assert_eq!(crate::CRC32.checksum(&blob), c.payload_crc);
                return blob;
            }
        }
    }
}

fn config(seed: u64) -> OrganismConfig<SENSORS, ACTUATORS> {
    reference_config::<SENSORS, ACTUATORS>(seed).unwrap()
}

fn config_bytes(seed: u64) -> StdVec<u8> {
    let mut buf = vec![0u8; MAX_CONFIG_LEN];
    let n = encode_config(&config(seed), &mut buf).unwrap();
    buf.truncate(n);
    buf
}

/// A deterministic sensor stream that sweeps every channel's range.
fn sensors(tick: u32) -> SensorFrame<SENSORS> {
    let cfg = config(0);
    let mut frame = SensorFrame::zeroed(tick);
    for (i, (c, ch)) in frame.counts.iter_mut().zip(&cfg.schema.sensors).enumerate() {
        let span = i64::from(ch.max) - i64::from(ch.min);
        let x = (u64::from(tick) * 2_654_435_761 + i as u64 * 40_503) % 1000;
        *c = (i64::from(ch.min) + span * x as i64 / 1000) as i16;
    }
    frame
}

fn direct_actions(seed: u64, ticks: u32) -> StdVec<ActionFrame<ACTUATORS>> {
    let mut o = Box::new(Body::new());
    o.configure(&config(seed)).unwrap();
    (0..ticks).map(|t| o.tick(&sensors(t))).collect()
}

fn boxed_organism() -> Box<Body> {
    Box::new(Body::new())
}

fn configure<M: TickCostMeter>(
    host: &mut Host,
    agent: &mut Agent<'_, SENSORS, ACTUATORS, CAP>,
    meter: &mut M,
    seed: u64,
) {
    let answer = host.transfer(agent, meter, &config_bytes(seed), HostMessage::Configure);
    assert_eq!(
        answer,
        BoardMessage::Configured {
            fingerprint: config(seed).schema.fingerprint()
        }
    );
}

#[test]
fn the_board_says_hello_at_boot_and_on_request() {
    let mut organism = boxed_organism();
    let mut snap = [0u8; 16];
    let mut agent = Agent::new(&mut organism, &mut snap);
    let mut host = Host::new();
    let meter = &mut CountingMeter::default();
    agent
        .announce(&mut BoardPort(&mut host.line), meter)
        .unwrap();
    let boot = host.pump(&mut agent, meter);
    let asked = host.exchange(&mut agent, meter, &HostMessage::RequestHello);
    assert_eq!(boot, asked);
    let BoardMessage::Hello(hello) = &boot[0] else {
        panic!("{boot:?}")
    };
    assert_eq!(hello.protocol_version, wire::PROTOCOL_VERSION);
    assert_eq!(hello.fingerprint, 0);
    assert_eq!(
        (hello.max_sensors, hello.max_actuators, hello.capacity),
        (SENSORS as u8, ACTUATORS as u8, CAP as u16)
    );
    assert!(hello.capabilities.contains(Capabilities::CYCLE_COUNT));
    assert!(hello.capabilities.contains(Capabilities::SNAPSHOTS));
    configure(&mut host, &mut agent, meter, 1);
    let after = host.exchange(&mut agent, meter, &HostMessage::RequestHello);
    let BoardMessage::Hello(hello) = &after[0] else {
        panic!()
    };
    assert_eq!(hello.fingerprint, config(1).schema.fingerprint());
}

#[test]
fn an_unconfigured_board_answers_a_sensor_frame_with_an_error_and_never_ticks() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut CountingMeter::default();
    let m = HostMessage::Sensor(SensorFrameMsg::from_frame(3, &sensors(0), SENSORS));
    let answers = host.exchange(&mut agent, meter, &m);
    assert_eq!(
        answers,
        [BoardMessage::Error {
            code: ErrorCode::NotConfigured,
            context: 3
        }]
    );
    assert_eq!((meter.starts, agent.stats().ticks), (0, 0));
    assert_eq!(agent.organism().age(), 0);
}

#[test]
fn a_thousand_lockstep_ticks_equal_ticking_the_organism_directly() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut CountingMeter::default();
    configure(&mut host, &mut agent, meter, 42);
    let expected = direct_actions(42, 1000);
    for (t, want) in expected.iter().enumerate() {
        let got = host.tick(&mut agent, meter, t as u32 + 100, &sensors(t as u32));
        let mut want = *want;
        want.cost.cycles = 1234;
        assert_eq!(got.to_frame(), want, "tick {t}");
    }
    assert_eq!(agent.stats().ticks, 1000);
    assert_eq!((meter.starts, meter.stops), (1000, 1000));
    assert_eq!(agent.organism().age(), 1000);
}

#[test]
fn a_repeated_sequence_number_gets_the_cached_answer_and_no_second_tick() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut CountingMeter::default();
    configure(&mut host, &mut agent, meter, 5);
    let m = HostMessage::Sensor(SensorFrameMsg::from_frame(9, &sensors(0), SENSORS));
    let first = host.exchange(&mut agent, meter, &m);
    // Even a retransmission carrying other counts is the same tick.
    let other = HostMessage::Sensor(SensorFrameMsg::from_frame(9, &sensors(77), SENSORS));
    for _ in 0..5 {
        assert_eq!(host.exchange(&mut agent, meter, &m), first);
        assert_eq!(host.exchange(&mut agent, meter, &other), first);
    }
    assert_eq!(agent.organism().age(), 1);
    assert_eq!(meter.starts, 1);
    assert_eq!(agent.stats().replays, 10);
}

#[test]
fn a_stale_sequence_number_is_dropped_and_a_gap_resyncs() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut CountingMeter::default();
    configure(&mut host, &mut agent, meter, 5);
    host.tick(&mut agent, meter, u32::MAX, &sensors(0));
    // Wrapping: 0 follows u32::MAX.
    host.tick(&mut agent, meter, 0, &sensors(1));
    let stale = HostMessage::Sensor(SensorFrameMsg::from_frame(u32::MAX, &sensors(0), SENSORS));
    assert_eq!(host.exchange(&mut agent, meter, &stale), []);
    let gap = host.tick(&mut agent, meter, 10, &sensors(2));
    assert_eq!(gap.seq, 10);
    let stats = agent.stats();
    assert_eq!((stats.ticks, stats.stale, stats.gaps), (3, 1, 1));
    // The resynced tick is the organism's third: the gap lost no tick of its own.
    let want = direct_actions(5, 3)[2];
    assert_eq!(gap.counts.as_slice(), &want.counts[..]);
}

#[test]
fn a_sensor_frame_with_the_wrong_channel_count_is_refused_without_a_tick() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut CountingMeter::default();
    configure(&mut host, &mut agent, meter, 5);
    let short = HostMessage::Sensor(SensorFrameMsg::from_frame(1, &sensors(0), SENSORS - 1));
    assert_eq!(
        host.exchange(&mut agent, meter, &short),
        [BoardMessage::Error {
            code: ErrorCode::SensorCountMismatch,
            context: 1
        }]
    );
    assert_eq!(agent.organism().age(), 0);
}

#[test]
fn a_faulty_link_that_corrupts_drops_and_duplicates_bytes_cannot_change_the_run() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    host.line.faults_in = Some(Faults {
        state: 0x9E37_79B9_7F4A_7C15,
        every: 300,
    });
    host.line.faults_out = Some(Faults {
        state: 0xD1B5_4A32_D192_ED03,
        every: 300,
    });
    let meter = &mut NoTickCost;
    configure(&mut host, &mut agent, meter, 77);
    let expected = direct_actions(77, 1000);
    for (t, want) in expected.iter().enumerate() {
        let got = host.tick(&mut agent, meter, t as u32, &sensors(t as u32));
        assert_eq!(got.to_frame(), *want, "tick {t}");
    }
    let stats = agent.stats();
    assert_eq!(stats.ticks, 1000);
    assert_eq!(agent.organism().age(), 1000);
    assert!(stats.bad_frames > 10, "{stats:?}");
    assert!(stats.replays > 10, "{stats:?}");
}

#[test]
fn a_retransmitted_final_configure_chunk_does_not_restart_the_life() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut NoTickCost;
    configure(&mut host, &mut agent, meter, 3);
    host.tick(&mut agent, meter, 0, &sensors(0));
    configure(&mut host, &mut agent, meter, 3);
    assert_eq!(agent.organism().age(), 1);
    // A new configuration does start a new life.
    configure(&mut host, &mut agent, meter, 4);
    assert_eq!(agent.organism().age(), 0);
}

#[test]
fn a_configure_transfer_with_a_wrong_crc_or_a_bad_payload_is_refused() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut NoTickCost;
    let bytes = config_bytes(3);
    let chunk = TransferChunk {
        total_len: 10,
        offset: 0,
        payload_crc: 1,
        bytes: Vec::from_slice(&bytes[..10]).unwrap(),
    };
    assert_eq!(
        host.exchange(&mut agent, meter, &HostMessage::Configure(chunk)),
        [BoardMessage::Error {
            code: ErrorCode::TransferCrc,
            context: 0
        }]
    );
    let answer = host.transfer(&mut agent, meter, &bytes[..10], HostMessage::Configure);
    assert_eq!(
        answer,
        BoardMessage::Error {
            code: ErrorCode::ConfigMalformed,
            context: 0
        }
    );
    let mut bad = config(3);
    bad.schema.sensors[0].max = bad.schema.sensors[0].min;
    let mut buf = vec![0u8; MAX_CONFIG_LEN];
    let n = encode_config(&bad, &mut buf).unwrap();
    let answer = host.transfer(&mut agent, meter, &buf[..n], HostMessage::Configure);
    assert_eq!(
        answer,
        BoardMessage::Error {
            code: ErrorCode::ConfigRejected,
            context: 0
        }
    );
    assert!(!agent.is_configured());
}

#[test]
fn a_snapshot_got_over_the_link_and_put_back_resumes_the_same_life() {
    let mut organism = boxed_organism();
    let mut snap = vec![0u8; life_state::max_blob_len(SENSORS, ACTUATORS, CAP)];
    let mut agent = Agent::new(&mut organism, &mut snap);
    let mut host = Host::new();
    let meter = &mut NoTickCost;
    configure(&mut host, &mut agent, meter, 11);
    for t in 0..300 {
        host.tick(&mut agent, meter, t, &sensors(t));
    }
    let blob = host.snapshot(&mut agent, meter);
    host.chunk_len = 16;
    assert_eq!(
        host.snapshot(&mut agent, meter),
        blob,
        "short chunks carry the same blob"
    );
    let mut direct = Box::new(Body::new());
    direct.configure(&config(11)).unwrap();
    for t in 0..300 {
        direct.tick(&sensors(t));
    }
    let mut want = vec![0u8; blob.len() + 64];
    let n = life_state::encode(&*direct, 0, &mut want).unwrap();
    assert_eq!(blob, want[..n]);
    let later: StdVec<_> = (300..400).map(|t| direct.tick(&sensors(t))).collect();

    // Live on, then reset to a newborn and put the snapshot back.
    for t in 300..350 {
        host.tick(&mut agent, meter, t, &sensors(t));
    }
    let ack = host.transfer(&mut agent, meter, &blob, HostMessage::SnapshotPut);
    assert_eq!(
        ack,
        BoardMessage::SnapshotPutAck {
            received_len: blob.len() as u32
        }
    );
    let answers = host.exchange(
        &mut agent,
        meter,
        &HostMessage::Reset {
            restore_snapshot: true,
        },
    );
    assert!(
        matches!(answers[..], [BoardMessage::Hello(_)]),
        "{answers:?}"
    );
    assert_eq!(agent.organism().age(), 300);
    for (i, want) in later.iter().enumerate() {
        let t = 300 + i as u32;
        // Sequence numbers restart after a reset.
        let got = host.tick(&mut agent, meter, i as u32, &sensors(t));
        assert_eq!(got.to_frame(), *want, "tick {t}");
    }
}

#[test]
fn a_reset_makes_a_newborn_of_the_configuration_in_force() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut NoTickCost;
    configure(&mut host, &mut agent, meter, 8);
    let first: StdVec<_> = (0..20)
        .map(|t| host.tick(&mut agent, meter, t, &sensors(t)))
        .collect();
    let answers = host.exchange(
        &mut agent,
        meter,
        &HostMessage::Reset {
            restore_snapshot: false,
        },
    );
    assert!(matches!(answers[..], [BoardMessage::Hello(h)] if h.fingerprint != 0));
    let again: StdVec<_> = (0..20)
        .map(|t| host.tick(&mut agent, meter, t, &sensors(t)))
        .collect();
    assert_eq!(first, again);
    let refused = host.exchange(
        &mut agent,
        meter,
        &HostMessage::Reset {
            restore_snapshot: true,
        },
    );
    assert!(matches!(
        refused[..],
        [BoardMessage::Error {
            code: ErrorCode::NoSnapshot,
            ..
        }]
    ));
}

#[test]
fn snapshot_requests_without_a_snapshot_buffer_or_past_the_end_are_refused() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut NoTickCost;
    let get = HostMessage::SnapshotGet {
        offset: 0,
        max_len: u16::MAX,
    };
    assert!(matches!(
        host.exchange(&mut agent, meter, &get)[..],
        [BoardMessage::Error {
            code: ErrorCode::SnapshotsUnsupported,
            ..
        }]
    ));
    drop(agent);
    let mut snap = vec![0u8; life_state::max_blob_len(SENSORS, ACTUATORS, CAP)];
    let mut agent = Agent::new(&mut organism, &mut snap);
    configure(&mut host, &mut agent, meter, 1);
    let far = HostMessage::SnapshotGet {
        offset: 5,
        max_len: u16::MAX,
    };
    assert!(matches!(
        host.exchange(&mut agent, meter, &far)[..],
        [BoardMessage::Error {
            code: ErrorCode::SnapshotOffset,
            context: 0
        }]
    ));
    let blob = host.snapshot(&mut agent, meter);
    let past = HostMessage::SnapshotGet {
        offset: blob.len() as u32 + 1,
        max_len: u16::MAX,
    };
    assert!(matches!(
        host.exchange(&mut agent, meter, &past)[..],
        [BoardMessage::Error {
            code: ErrorCode::SnapshotOffset,
            ..
        }]
    ));
    // A put whose payload is no life-state blob is refused on completion.
    let answer = host.transfer(&mut agent, meter, &[1, 2, 3], HostMessage::SnapshotPut);
    assert!(matches!(
        answer,
        BoardMessage::Error {
            code: ErrorCode::SnapshotRejected,
            ..
        }
    ));
}

#[test]
fn garbage_and_an_oversized_frame_are_dropped_and_counted_and_the_next_frame_is_served() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let meter = &mut NoTickCost;
    host.line.to_board.extend([7u8; 3 * MAX_FRAME_LEN]);
    host.line.to_board.push_back(0);
    host.line.to_board.extend([1u8, 2, 3, 0]);
    let answers = host.exchange(&mut agent, meter, &HostMessage::RequestHello);
    assert_eq!(answers.len(), 3, "{answers:?}");
    assert!(matches!(answers[2], BoardMessage::Hello(_)));
    assert_eq!(agent.stats().bad_frames, 2);
}

#[test]
fn poll_returns_idle_without_input_and_end_of_stream_when_the_far_end_closes() {
    struct Closed;
    impl embedded_io::ErrorType for Closed {
        type Error = ErrorKind;
    }
    impl Read for Closed {
        fn read(&mut self, _: &mut [u8]) -> Result<usize, ErrorKind> {
            Ok(0)
        }
    }
    impl ReadReady for Closed {
        fn read_ready(&mut self) -> Result<bool, ErrorKind> {
            Ok(true)
        }
    }
    impl Write for Closed {
        fn write(&mut self, _: &[u8]) -> Result<usize, ErrorKind> {
            Ok(0)
        }
        fn flush(&mut self) -> Result<(), ErrorKind> {
            Ok(())
        }
    }
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut line = Line::default();
    assert_eq!(
        agent.poll(&mut BoardPort(&mut line), &mut NoTickCost),
        Ok(Event::Idle)
    );
    assert_eq!(
        agent.poll(&mut Closed, &mut NoTickCost),
        Err(AgentError::EndOfStream)
    );
    assert_eq!(
        agent.announce(&mut Closed, &NoTickCost),
        Err(AgentError::WriteZero)
    );
}

#[test]
fn a_log_line_is_cut_at_a_character_boundary() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    let long = "é".repeat(LOG_TEXT_LEN);
    agent
        .log(&mut BoardPort(&mut host.line), LogLevel::Info, &long)
        .unwrap();
    let answers = host.pump(&mut agent, &mut NoTickCost);
    let BoardMessage::Log { text, .. } = &answers[0] else {
        panic!()
    };
    assert_eq!(text.len(), LOG_TEXT_LEN);
    assert_eq!(FIRMWARE_VERSION, [0, 1, 0]);
}

#[test]
fn a_defmt_frame_goes_out_whole_and_a_longer_one_is_refused() {
    let mut organism = boxed_organism();
    let mut agent = Agent::new(&mut organism, &mut []);
    let mut host = Host::new();
    agent
        .send_defmt(&mut BoardPort(&mut host.line), &[3, 0, 2, 0])
        .unwrap();
    let answers = host.pump(&mut agent, &mut NoTickCost);
    assert_eq!(
        answers,
        [BoardMessage::Defmt {
            frame: Vec::from_slice(&[3, 0, 2, 0]).unwrap()
        }]
    );
    assert_eq!(
        agent.send_defmt(
            &mut BoardPort(&mut host.line),
            &[1; wire::DEFMT_FRAME_LEN + 1]
        ),
        Err(AgentError::Encode(WireError::TooLong))
    );
    assert!(host.line.to_host.is_empty());
}
