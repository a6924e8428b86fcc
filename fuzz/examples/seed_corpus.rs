//! Writes the seed inputs of every fuzz target into `fuzz/corpus/`: real
//! encodings of each message, configuration, blob and snapshot the firmware
//! makes, each as it is (mode byte 0) and as the bare payload the harness
//! seals (mode byte 1). Fuzzing grows the corpus from these.
//!
//! The rig's input files are seeded from the shipped scenarios, sweeps and
//! dock designs and a two-second run's recording, whole and cut short.
//!
//! `cargo run -p emergent-fuzz-harness --example seed_corpus`

use emergent_firmware::board::reference::{ACTUATORS as A, SENSORS as S};
use emergent_firmware::board::reference_couplings::reference_config;
use emergent_firmware::frame::SensorFrame;
use emergent_firmware::life_state::{self, HEADER_LEN};
use emergent_firmware::organism::health::MemoryHealth;
use emergent_firmware::organism::{DEFAULT_CAPACITY, Organism};
use emergent_firmware::wire::{
    self, ActionFrameMsg, BoardMessage, Capabilities, ErrorCode, Hello, HostMessage,
    MAX_CONFIG_LEN, MAX_FRAME_LEN, SensorFrameMsg, TransferChunk,
};
use std::path::{Path, PathBuf};

fn main() -> std::io::Result<()> {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    let config = reference_config::<S, A>(7).expect("the reference body builds");
    let mut config_bytes = vec![0u8; MAX_CONFIG_LEN];
    let n = wire::encode_config(&config, &mut config_bytes).expect("encodes");
    config_bytes.truncate(n);

    let chunk = |bytes: &[u8], offset: u32| TransferChunk {
        total_len: n as u32,
        offset,
        payload_crc: emergent_firmware::CRC32.checksum(&config_bytes),
        bytes: heapless::Vec::from_slice(&bytes[..bytes.len().min(wire::CHUNK_LEN)])
            .expect("fits a chunk"),
    };
    let frame = SensorFrame {
        tick: 42,
        counts: [1234; S],
    };
    let host: Vec<HostMessage<S>> = vec![
        HostMessage::RequestHello,
        HostMessage::Configure(chunk(&config_bytes, 0)),
        HostMessage::Sensor(SensorFrameMsg::from_frame(9, &frame, S)),
        HostMessage::SnapshotGet {
            offset: 0,
            max_len: 256,
        },
        HostMessage::SnapshotPut(chunk(&config_bytes[..64], 64)),
        HostMessage::Reset {
            restore_snapshot: true,
        },
        HostMessage::StatisticsGet,
    ];
    let out = encoded(&host, wire::encode_host_message);
    write_frames(&corpus.join("host_frame"), &out)?;

    let mut organism = Box::new(Organism::<S, A, DEFAULT_CAPACITY>::new());
    organism.configure(&config).expect("valid");
    for tick in 0..200 {
        let _ = organism.tick(&SensorFrame {
            tick,
            counts: [(tick * 37 % 2000) as i16; S],
        });
    }
    let action = organism.tick(&frame);
    let board: Vec<BoardMessage<A>> = vec![
        BoardMessage::Hello(Hello {
            protocol_version: 3,
            firmware_version: [0, 1, 0],
            fingerprint: config.schema.fingerprint(),
            max_sensors: S as u8,
            max_actuators: A as u8,
            capacity: DEFAULT_CAPACITY as u16,
            capabilities: Capabilities::SNAPSHOTS,
        }),
        BoardMessage::ConfigureAck { received_len: 64 },
        BoardMessage::Configured {
            fingerprint: config.schema.fingerprint(),
        },
        BoardMessage::Action(ActionFrameMsg::from_frame(9, &action, A)),
        BoardMessage::SnapshotChunk(chunk(&config_bytes, 0)),
        BoardMessage::SnapshotPutAck { received_len: 128 },
        BoardMessage::Error {
            code: ErrorCode::TransferCrc,
            context: 3,
        },
        BoardMessage::Log {
            level: wire::LogLevel::Warn,
            text: heapless::String::try_from("low battery").expect("fits"),
        },
        BoardMessage::Statistics(MemoryHealth::default()),
        BoardMessage::Defmt {
            frame: heapless::Vec::from_slice(&[1, 2, 3, 4]).expect("fits"),
        },
    ];
    let out = encoded(&board, wire::encode_board_message);
    write_frames(&corpus.join("board_frame"), &out)?;

    let mut configs = vec![config_bytes.clone()];
    for seed in [0u64, u64::MAX] {
        let mut c = reference_config::<S, A>(seed).expect("builds");
        c.ablations.no_noise = true;
        c.ablations.masked_channels = 0b1010;
        let mut b = vec![0u8; MAX_CONFIG_LEN];
        let len = wire::encode_config(&c, &mut b).expect("encodes");
        b.truncate(len);
        configs.push(b);
    }
    write_all(&corpus.join("configuration"), "config", &configs)?;

    let mut blob = vec![0u8; life_state::max_blob_len(S, A, DEFAULT_CAPACITY)];
    let len = life_state::encode(&organism, 5, &mut blob).expect("encodes");
    blob.truncate(len);
    let body = &blob[HEADER_LEN..];
    let mut blobs = Vec::new();
    for cut in [len, len - 1, len / 2, HEADER_LEN, 3] {
        blobs.push([&[0u8][..], &blob[..cut]].concat());
    }
    for cut in [body.len(), 64, 1] {
        blobs.push([&[1u8][..], &body[..cut]].concat());
    }
    write_all(&corpus.join("life_state_blob"), "blob", &blobs)?;

    // Two slots: the same life twice (sealed by the harness), one slot
    // only, and one damaged.
    let mut slots = Vec::new();
    let pair = [body, body].concat();
    slots.push([&[0b11u8][..], &pair].concat());
    slots.push([&[0b01u8][..], &pair].concat());
    let mut damaged = pair.clone();
    damaged[10] ^= 0x40;
    slots.push([&[0b10u8][..], &damaged].concat());
    slots.push([&[0u8][..], &blob, &blob].concat());
    write_all(&corpus.join("snapshot_slots"), "slots", &slots)?;

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (target, folder) in [
        ("scenario", "scenarios"),
        ("sweep", "sweeps"),
        ("dock_design", "docks"),
    ] {
        write_all(
            &corpus.join(target),
            "seed",
            &text_files(&root.join(folder))?,
        )?;
    }
    write_all(&corpus.join("recording"), "seed", &recordings(&root)?)?;
    Ok(())
}

/// Each shipped file of a folder, and copies cut at every eighth of it.
fn text_files(dir: &Path) -> std::io::Result<Vec<Vec<u8>>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    paths.retain(|p| p.extension().is_some_and(|x| x == "toml"));
    paths.sort();
    let mut inputs = Vec::new();
    for path in paths {
        let text = std::fs::read(&path)?;
        inputs.extend((1..=8).map(|k| text[..text.len() * k / 8].to_vec()));
    }
    Ok(inputs)
}

/// A short run's recording, and copies cut as a killed run leaves them.
fn recordings(root: &Path) -> std::io::Result<Vec<Vec<u8>>> {
    let out = std::env::temp_dir().join(format!("emergent-seed-{}", std::process::id()));
    let scenario = root.join("scenarios/dock-approach.toml");
    let args = [
        "rig",
        "run",
        &scenario.display().to_string(),
        "--out",
        &out.display().to_string(),
    ];
    let args = args
        .into_iter()
        .chain(["--duration-s", "2", "--quiet"])
        .map(Into::into);
    assert_eq!(
        emergent_hil::cli::main_with(args),
        emergent_hil::exit::SUCCESS
    );
    let whole = std::fs::read(out.join("telemetry.mcap"))?;
    std::fs::remove_dir_all(&out)?;
    Ok((1..=16)
        .map(|k| whole[..whole.len() * k / 16].to_vec())
        .collect())
}

/// Each message as a frame.
fn encoded<M>(
    messages: &[M],
    encode: fn(&M, &mut [u8]) -> Result<usize, wire::WireError>,
) -> Vec<Vec<u8>> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    messages
        .iter()
        .map(|m| {
            let len = encode(m, &mut buf).expect("encodes");
            buf[..len].to_vec()
        })
        .collect()
}

/// Each frame as it is (mode 0), and its payload bare for the harness to
/// seal (mode 1), and a few damaged copies.
fn write_frames(dir: &Path, frames: &[Vec<u8>]) -> std::io::Result<()> {
    let mut inputs = Vec::new();
    for f in frames {
        inputs.push([&[0u8][..], f].concat());
        let body = &f[..f.len() - 1];
        let mut decoded = cobs::decode_vec(body).expect("our own frame");
        decoded.truncate(decoded.len() - 4);
        inputs.push([&[1u8][..], &decoded].concat());
        let mut flipped = f.clone();
        flipped[f.len() / 2] ^= 0x01;
        inputs.push([&[0u8][..], &flipped].concat());
    }
    write_all(dir, "seed", &inputs)
}

fn write_all(dir: &Path, stem: &str, inputs: &[Vec<u8>]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for (i, input) in inputs.iter().enumerate() {
        let path: PathBuf = dir.join(format!("{stem}-{i:02}"));
        std::fs::write(path, input)?;
    }
    println!("{}: {} seeds", dir.display(), inputs.len());
    Ok(())
}
