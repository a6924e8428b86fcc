//! The run's telemetry as MCAP: one JSON channel per stream, each with a
//! JSON schema so Foxglove can plot it, plus a compact `/frames` channel
//! from which a replay needs nothing else.
//!
//! Channels (message encoding `json`, schema encoding `jsonschema`):
//! - `/sensors`: `tick`, `sim_s`, `counts` by channel name (only while powered);
//! - `/actions`: `tick`, `sim_s`, `counts` by actuator name (only while powered);
//! - `/physiology`, `/drives`: `tick`, `sim_s` and one field per variable;
//! - `/fuzz`: `tick`, `sim_s`, `fuzz`;
//! - `/truth/pose`: `x_m`, `y_m`, `yaw_deg`;
//! - `/truth/contact`: `contact`, `pin_compression_m`, `pin_force_n` (two
//!   pins each), `charge_current_a`;
//! - `/truth/soc`: `soc`, `battery_v`, `powered`;
//! - `/station`: `state` (name) and `state_code` (0 idle .. 3 fault);
//! - `/events`: each [`Event`] exactly as it serialises;
//! - `/frames`: `tick`, `powered`, `sensors` and `actions` as count arrays.
//!
//! And in Foxglove's well-known schemas (protobuf), so its 3D panel draws the
//! run with no set-up: `/scene`, `/tf`, `/truth/trail` and `/log` (see
//! [`super::scene`]).
//!
//! Every message can also go to a [`Mirror`] as it is written: the live
//! view publishes the same channels, bytes and times as the file.
//!
//! Metadata records: `scenario` (`name`, `toml`: the resolved scenario
//! text) and `run` (`seed`, `tick_hz`, `physics_hz`, `rig_version`,
//! `fingerprint`, `sensor_names`, `actuator_names`).
//!
//! What it must not know: the loop, the firmware, or the wall clock. Log and
//! publish times are virtual: `tick * 1e9 / tick_hz` nanoseconds, so the same
//! run gives the same bytes.
//!
//! Invariants:
//! - memory does not grow with the run: messages stream into zstd chunks of
//!   about 1 MiB, compressed on the calling thread (deterministic bytes);
//!   about 11 MB per simulated hour at 20 Hz;
//! - [`read_recording`] of a file [`TelemetryWriter::finish`] wrote gives back
//!   exactly the frames, events and [`RunMeta`] that went in;
//! - [`read_recording`] never panics: a corrupted or foreign file is a
//!   [`RecordError`] (chunk, data-section and summary CRCs are checked,
//!   record sizes are bounded); a file that ends early (a killed run) gives
//!   the ticks of its complete chunks and says where it ends.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use mcap::McapError;
use mcap::records::{ChunkHeader, MessageHeader, Metadata, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};
use serde_json::json;

use foxglove::Encode;

use super::RecordError;
use super::scene::Scene;
use crate::signals::{Event, MemoryFigures, TickRecord, VARIABLES};

/// What a run was: everything besides the ticks that a replay or a report
/// needs, written as MCAP metadata.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunMeta {
    /// The resolved scenario, as TOML text.
    pub scenario_toml: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario's seed.
    pub seed: u64,
    /// Control ticks per simulated second.
    pub tick_hz: u32,
    /// Physics substeps per simulated second.
    pub physics_hz: u32,
    /// The body schema's fingerprint (CRC-32).
    pub fingerprint: u32,
    /// Sensor channel names, in frame order.
    pub sensor_names: Vec<String>,
    /// Actuator names, in frame order.
    pub actuator_names: Vec<String>,
    /// The life-state blob the run started from (`rig run --life`), kept
    /// as an MCAP attachment so a replay needs nothing else.
    pub initial_life: Option<Vec<u8>>,
}

/// One tick as a replay needs it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedFrame {
    /// Virtual time, ticks since the run started.
    pub tick: u32,
    /// Whether the firmware was powered (otherwise both frames are empty).
    pub powered: bool,
    /// The sensor frame the firmware got, raw counts.
    pub sensors: Vec<i16>,
    /// The action frame it answered, counts.
    pub actions: Vec<i16>,
}

/// A recording read back from MCAP.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// What the run was.
    pub meta: RunMeta,
    /// Every tick, in recording order.
    pub frames: Vec<RecordedFrame>,
    /// Every event, in recording order.
    pub events: Vec<Event>,
    /// Set when the file ends early (a killed run): its length in bytes.
    /// `frames` and `events` then hold what its complete chunks carried.
    pub ends_early_at: Option<u64>,
}

/// The channels, in the order they are registered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Topic {
    Sensors,
    Actions,
    Physiology,
    Drives,
    Fuzz,
    Pose,
    Contact,
    Soc,
    Station,
    Events,
    Frames,
    Organism,
    Scene,
    Transforms,
    Trail,
    Log,
}

impl Topic {
    const ALL: [Topic; 16] = [
        Topic::Sensors,
        Topic::Actions,
        Topic::Physiology,
        Topic::Drives,
        Topic::Fuzz,
        Topic::Pose,
        Topic::Contact,
        Topic::Soc,
        Topic::Station,
        Topic::Events,
        Topic::Frames,
        Topic::Organism,
        Topic::Scene,
        Topic::Transforms,
        Topic::Trail,
        Topic::Log,
    ];

    fn name(self) -> &'static str {
        match self {
            Topic::Sensors => "/sensors",
            Topic::Actions => "/actions",
            Topic::Physiology => "/physiology",
            Topic::Drives => "/drives",
            Topic::Fuzz => "/fuzz",
            Topic::Pose => "/truth/pose",
            Topic::Contact => "/truth/contact",
            Topic::Soc => "/truth/soc",
            Topic::Station => "/station",
            Topic::Events => "/events",
            Topic::Frames => "/frames",
            Topic::Organism => "/organism",
            Topic::Scene => "/scene",
            Topic::Transforms => "/tf",
            Topic::Trail => "/truth/trail",
            Topic::Log => "/log",
        }
    }

    /// Foxglove's well-known schema of the channel, if it has one.
    fn known_schema(self) -> Option<foxglove::Schema> {
        match self {
            Topic::Scene | Topic::Trail => foxglove::messages::SceneUpdate::get_schema(),
            Topic::Transforms => foxglove::messages::FrameTransforms::get_schema(),
            Topic::Log => foxglove::messages::Log::get_schema(),
            _ => None,
        }
    }

    /// `protobuf` for Foxglove's well-known schemas, `json` for the rest.
    fn message_encoding(self) -> &'static str {
        if self.known_schema().is_some() {
            "protobuf"
        } else {
            "json"
        }
    }

    /// How the channel is registered: its schema and message encoding.
    fn spec(self, meta: &RunMeta) -> Result<ChannelSpec, serde_json::Error> {
        Ok(match self.known_schema() {
            Some(known) => ChannelSpec {
                topic: self.name(),
                schema_name: known.name,
                schema_encoding: known.encoding,
                schema: known.data.into_owned(),
                message_encoding: self.message_encoding(),
            },
            None => ChannelSpec {
                topic: self.name(),
                schema_name: self.schema_name().into(),
                schema_encoding: "jsonschema".into(),
                schema: serde_json::to_vec(&self.schema(meta))?,
                message_encoding: self.message_encoding(),
            },
        })
    }

    /// The schema's name, shown by Foxglove next to the topic.
    fn schema_name(self) -> &'static str {
        match self {
            Topic::Sensors => "emergent.SensorCounts",
            Topic::Actions => "emergent.ActionCounts",
            Topic::Physiology => "emergent.Physiology",
            Topic::Drives => "emergent.Drives",
            Topic::Fuzz => "emergent.Fuzz",
            Topic::Pose => "emergent.TruthPose",
            Topic::Contact => "emergent.TruthContact",
            Topic::Soc => "emergent.TruthSoc",
            Topic::Station => "emergent.StationState",
            Topic::Events => "emergent.Event",
            Topic::Frames => "emergent.Frame",
            Topic::Organism => "emergent.MemoryHealth",
            Topic::Scene | Topic::Trail => "foxglove.SceneUpdate",
            Topic::Transforms => "foxglove.FrameTransforms",
            Topic::Log => "foxglove.Log",
        }
    }

    fn schema(self, meta: &RunMeta) -> serde_json::Value {
        let int = json!({"type": "integer"});
        let num = json!({"type": "number"});
        let boolean = json!({"type": "boolean"});
        let pair = json!({"type": "array", "items": num, "minItems": 2, "maxItems": 2});
        let counts = |names: &[String]| {
            let props: serde_json::Map<String, serde_json::Value> =
                names.iter().map(|n| (n.clone(), int.clone())).collect();
            json!({"type": "object", "properties": props})
        };
        let variables = || {
            let mut props = serde_json::Map::new();
            props.insert("tick".into(), int.clone());
            props.insert("sim_s".into(), num.clone());
            for v in VARIABLES {
                props.insert(v.into(), num.clone());
            }
            props
        };
        let object = |props: serde_json::Value| json!({"type": "object", "properties": props});
        match self {
            Topic::Sensors => {
                object(json!({"tick": int, "sim_s": num, "counts": counts(&meta.sensor_names)}))
            }
            Topic::Actions => {
                object(json!({"tick": int, "sim_s": num, "counts": counts(&meta.actuator_names)}))
            }
            Topic::Physiology | Topic::Drives => {
                json!({"type": "object", "properties": variables()})
            }
            Topic::Fuzz => object(json!({"tick": int, "sim_s": num, "fuzz": num})),
            Topic::Pose => {
                object(json!({"tick": int, "sim_s": num, "x_m": num, "y_m": num, "yaw_deg": num}))
            }
            Topic::Contact => object(json!({
                "tick": int, "sim_s": num, "contact": boolean,
                "pin_compression_m": pair, "pin_force_n": pair, "charge_current_a": num
            })),
            Topic::Soc => object(json!({
                "tick": int, "sim_s": num, "soc": num, "battery_v": num, "powered": boolean
            })),
            Topic::Station => object(json!({
                "tick": int, "sim_s": num,
                "state": {"type": "string", "enum": ["idle", "charging", "full", "fault"]},
                "state_code": int
            })),
            Topic::Events => object(json!({"tick": int, "kind": {"type": "object"}})),
            Topic::Frames => object(json!({
                "tick": int, "powered": boolean,
                "sensors": {"type": "array", "items": int},
                "actions": {"type": "array", "items": int}
            })),
            Topic::Organism => object(json!({
                "tick": int, "sim_s": num, "age_ticks": int,
                "live_contingencies": int, "contexts": int,
                "credited": int, "discredited": int, "place_cells": int,
                "place_entropy": num, "place_value_spread": num
            })),
            // Protobuf, described by Foxglove's own schemas (`spec`).
            Topic::Scene | Topic::Transforms | Topic::Trail | Topic::Log => json!({}),
        }
    }
}

/// Counts keyed by channel name, serialised as a JSON object without
/// building a map per message.
struct NamedCounts<'a> {
    names: &'a [String],
    counts: &'a [i16],
}

impl Serialize for NamedCounts<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.counts.len()))?;
        for (i, count) in self.counts.iter().enumerate() {
            // A frame longer than the schema (a bug upstream) still records
            // every value rather than silently dropping it.
            match self.names.get(i) {
                Some(name) => map.serialize_entry(name, count)?,
                None => map.serialize_entry(&format!("channel_{i}"), count)?,
            }
        }
        map.end()
    }
}

/// Seven variables keyed by name.
struct Variables<'a> {
    tick: u32,
    sim_s: f64,
    values: &'a [f32; VARIABLES.len()],
}

impl Serialize for Variables<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(2 + VARIABLES.len()))?;
        map.serialize_entry("tick", &self.tick)?;
        map.serialize_entry("sim_s", &self.sim_s)?;
        for (name, value) in VARIABLES.iter().zip(self.values) {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

#[derive(Serialize)]
struct CountsMsg<'a> {
    tick: u32,
    sim_s: f64,
    counts: NamedCounts<'a>,
}

#[derive(Serialize)]
struct FuzzMsg {
    tick: u32,
    sim_s: f64,
    fuzz: f32,
}

#[derive(Serialize)]
struct PoseMsg {
    tick: u32,
    sim_s: f64,
    x_m: f32,
    y_m: f32,
    yaw_deg: f32,
}

#[derive(Serialize)]
struct ContactMsg {
    tick: u32,
    sim_s: f64,
    contact: bool,
    pin_compression_m: [f32; 2],
    pin_force_n: [f32; 2],
    charge_current_a: f32,
}

#[derive(Serialize)]
struct SocMsg {
    tick: u32,
    sim_s: f64,
    soc: f32,
    battery_v: f32,
    powered: bool,
}

#[derive(Serialize)]
struct StationMsg {
    tick: u32,
    sim_s: f64,
    state: &'static str,
    state_code: u8,
}

#[derive(Serialize)]
struct FrameMsg<'a> {
    tick: u32,
    powered: bool,
    sensors: &'a [i16],
    actions: &'a [i16],
}

/// Names of the metadata records and their keys, shared by writer and reader.
const META_SCENARIO: &str = "scenario";
const META_RUN: &str = "run";
/// Name of the attachment holding the starting life-state blob.
const INITIAL_LIFE: &str = "initial_life";

/// Uncompressed chunk size: large enough for zstd to do well, small enough
/// that memory stays flat.
const CHUNK_BYTES: u64 = 1024 * 1024;

/// One channel as it is registered: in the file and in a [`Mirror`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelSpec {
    /// The topic, `/sensors` ...
    pub topic: &'static str,
    /// The schema's name (`emergent.SensorCounts`, `foxglove.SceneUpdate`).
    pub schema_name: String,
    /// `jsonschema` or `protobuf`.
    pub schema_encoding: String,
    /// The schema itself.
    pub schema: Vec<u8>,
    /// `json` or `protobuf`.
    pub message_encoding: &'static str,
}

/// Another place the recording's messages go as they are written (the
/// live view). It must not block: a run never waits for a viewer.
pub trait Mirror {
    /// Registers the channels, in [`Mirror::publish`]'s index order; called
    /// once, before any message.
    fn advertise(&mut self, channels: &[ChannelSpec]);
    /// One message on channel `channel`, at virtual time `log_time_ns`.
    fn publish(&mut self, channel: usize, log_time_ns: u64, message: &[u8]);
}

/// Streams a run's telemetry into an MCAP file.
pub struct TelemetryWriter {
    sink: Sink,
    scene: Scene,
    sensor_names: Vec<String>,
    actuator_names: Vec<String>,
}

/// The MCAP writer and per-channel state, apart from the names so a message
/// can borrow both.
struct Sink {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    mirror: Option<Box<dyn Mirror>>,
    channel_ids: [u16; Topic::ALL.len()],
    sequences: [u32; Topic::ALL.len()],
    tick_hz: u64,
    /// Reused for every message so a tick does not allocate a new buffer.
    buf: Vec<u8>,
}

impl TelemetryWriter {
    /// Creates `path`, registers every channel with its schema (in `mirror`
    /// too), writes the `scenario` and `run` metadata records, and the
    /// `scene`'s layout at tick 0.
    pub fn create(
        path: &Path,
        meta: &RunMeta,
        scene: Scene,
        mut mirror: Option<Box<dyn Mirror>>,
    ) -> Result<Self, RecordError> {
        if meta.tick_hz == 0 {
            return Err(RecordError::InvalidMeta {
                what: "tick_hz is 0, so virtual time cannot be stamped".into(),
            });
        }
        let io = |source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mcap_err = |source| RecordError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(io)?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // Level 1: measured on `first-life`, zstd's share of the run
            // fell from 6.4 % to 5.1 % against level 3, for a file 14 % larger.
            .compression_level(1)
            .chunk_size(Some(CHUNK_BYTES))
            // Multithreaded zstd frames differ from single-threaded ones;
            // compressing on the caller keeps the bytes host-independent.
            .compression_threads(0)
            // Per-message indexes are 16 uncompressed bytes per message,
            // half of the file at 11 messages a tick. Chunk indexes remain,
            // so readers still seek to within one chunk (about 30 s).
            .emit_message_indexes(false)
            // A chunk is written whole once full, never as a placeholder
            // header patched later, so a killed run leaves complete chunks
            // and one cut record: readable up to that record.
            .disable_seeking(true)
            .profile("")
            .library(format!("emergent-hil {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;

        let specs = Topic::ALL
            .iter()
            .map(|topic| {
                topic.spec(meta).map_err(|source| RecordError::Json {
                    path: path.to_path_buf(),
                    context: format!("schema of {}", topic.name()),
                    source,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut channel_ids = [0u16; Topic::ALL.len()];
        for (slot, spec) in channel_ids.iter_mut().zip(&specs) {
            let schema_id = writer
                .add_schema(&spec.schema_name, &spec.schema_encoding, &spec.schema)
                .map_err(mcap_err)?;
            *slot = writer
                .add_channel(
                    schema_id,
                    spec.topic,
                    spec.message_encoding,
                    &BTreeMap::new(),
                )
                .map_err(mcap_err)?;
        }
        if let Some(mirror) = &mut mirror {
            mirror.advertise(&specs);
        }

        let json_list = |names: &[String], key: &str| {
            serde_json::to_string(names).map_err(|source| RecordError::Json {
                path: path.to_path_buf(),
                context: format!("metadata run.{key}"),
                source,
            })
        };
        let scenario = BTreeMap::from([
            ("name".to_string(), meta.scenario_name.clone()),
            ("toml".to_string(), meta.scenario_toml.clone()),
        ]);
        let run = BTreeMap::from([
            ("seed".to_string(), meta.seed.to_string()),
            ("tick_hz".to_string(), meta.tick_hz.to_string()),
            ("physics_hz".to_string(), meta.physics_hz.to_string()),
            (
                "rig_version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
            (
                "fingerprint".to_string(),
                format!("{:#010x}", meta.fingerprint),
            ),
            (
                "sensor_names".to_string(),
                json_list(&meta.sensor_names, "sensor_names")?,
            ),
            (
                "actuator_names".to_string(),
                json_list(&meta.actuator_names, "actuator_names")?,
            ),
        ]);
        for (name, metadata) in [(META_SCENARIO, scenario), (META_RUN, run)] {
            writer
                .write_metadata(&Metadata {
                    name: name.into(),
                    metadata,
                })
                .map_err(mcap_err)?;
        }
        if let Some(blob) = &meta.initial_life {
            writer
                .attach(&mcap::Attachment {
                    log_time: 0,
                    create_time: 0,
                    name: INITIAL_LIFE.into(),
                    media_type: "application/octet-stream".into(),
                    data: std::borrow::Cow::Borrowed(blob),
                })
                .map_err(mcap_err)?;
        }

        let mut sink = Sink {
            path: path.to_path_buf(),
            writer,
            mirror,
            channel_ids,
            sequences: [0; Topic::ALL.len()],
            tick_hz: u64::from(meta.tick_hz),
            buf: Vec::with_capacity(512),
        };
        sink.put_known(Topic::Scene, 0, &scene.layout(0))?;
        Ok(Self {
            sink,
            scene,
            sensor_names: meta.sensor_names.clone(),
            actuator_names: meta.actuator_names.clone(),
        })
    }

    /// Records one tick on every channel (`/sensors` and `/actions` only
    /// while the firmware had a frame to exchange).
    pub fn tick(&mut self, r: &TickRecord) -> Result<(), RecordError> {
        let (tick, sim_s, t) = (r.tick, r.sim_s, &r.truth);
        let sink = &mut self.sink;
        if !r.sensors.is_empty() {
            let counts = NamedCounts {
                names: &self.sensor_names,
                counts: &r.sensors,
            };
            sink.put(
                Topic::Sensors,
                tick,
                &CountsMsg {
                    tick,
                    sim_s,
                    counts,
                },
            )?;
        }
        if !r.actions.is_empty() {
            let counts = NamedCounts {
                names: &self.actuator_names,
                counts: &r.actions,
            };
            sink.put(
                Topic::Actions,
                tick,
                &CountsMsg {
                    tick,
                    sim_s,
                    counts,
                },
            )?;
        }
        let physiology = Variables {
            tick,
            sim_s,
            values: &r.physiology,
        };
        sink.put(Topic::Physiology, tick, &physiology)?;
        let drives = Variables {
            tick,
            sim_s,
            values: &r.drives,
        };
        sink.put(Topic::Drives, tick, &drives)?;
        let fuzz = r.fuzz;
        sink.put(Topic::Fuzz, tick, &FuzzMsg { tick, sim_s, fuzz })?;
        let pose = PoseMsg {
            tick,
            sim_s,
            x_m: t.x_m,
            y_m: t.y_m,
            yaw_deg: t.yaw_deg,
        };
        sink.put(Topic::Pose, tick, &pose)?;
        let contact = ContactMsg {
            tick,
            sim_s,
            contact: t.contact,
            pin_compression_m: t.pin_compression_m,
            pin_force_n: t.pin_force_n,
            charge_current_a: t.charge_current_a,
        };
        sink.put(Topic::Contact, tick, &contact)?;
        let soc = SocMsg {
            tick,
            sim_s,
            soc: t.soc,
            battery_v: t.battery_v,
            powered: t.powered,
        };
        sink.put(Topic::Soc, tick, &soc)?;
        let station = StationMsg {
            tick,
            sim_s,
            state: t.station_state.name(),
            state_code: t.station_state as u8,
        };
        sink.put(Topic::Station, tick, &station)?;
        let frame = FrameMsg {
            tick,
            powered: t.powered,
            sensors: &r.sensors,
            actions: &r.actions,
        };
        sink.put(Topic::Frames, tick, &frame)?;
        let scene = &mut self.scene;
        sink.put_known(Topic::Transforms, tick, &scene.transforms(r))?;
        if let Some(trail) = scene.trail(r) {
            sink.put_known(Topic::Trail, tick, &trail)?;
        }
        if let Some(layout) = scene.changed_layout(tick) {
            sink.put_known(Topic::Scene, tick, &layout)?;
        }
        Ok(())
    }

    /// Where the other robots of a population are this tick, for the next
    /// [`TelemetryWriter::tick`]'s transforms.
    pub fn place_others(
        &mut self,
        poses: impl IntoIterator<Item = emergent_twin::world::PlanarPose>,
    ) {
        self.scene.place_others(poses);
    }

    /// Takes a perturbation added during the run into the scene's layout.
    pub fn schedule(&mut self, p: crate::scenario::Perturbation) {
        self.scene.schedule(p);
    }

    /// Records the organism's memory health on `/organism` (the rig asks
    /// for it about once a simulated second).
    pub fn memory(&mut self, tick: u32, sim_s: f64, m: &MemoryFigures) -> Result<(), RecordError> {
        #[derive(Serialize)]
        struct MemoryMsg<'a> {
            tick: u32,
            sim_s: f64,
            #[serde(flatten)]
            figures: &'a MemoryFigures,
        }
        self.sink.put(
            Topic::Organism,
            tick,
            &MemoryMsg {
                tick,
                sim_s,
                figures: m,
            },
        )
    }

    /// Records events (power, dock, collisions, rescues, perturbations) on
    /// `/events`, each at its own tick.
    pub fn events(&mut self, events: &[Event]) -> Result<(), RecordError> {
        for e in events {
            self.sink.put(Topic::Events, e.tick, e)?;
            self.sink
                .put_known(Topic::Log, e.tick, &self.scene.log(e))?;
        }
        Ok(())
    }

    /// Writes the summary section and footer and flushes the file. Dropping
    /// the writer also finishes the file but swallows any error, so call
    /// this. A file cut short (a killed run) has no footer and is, by
    /// design, an error for [`read_recording`].
    pub fn finish(self) -> Result<(), RecordError> {
        let Sink {
            path, mut writer, ..
        } = self.sink;
        writer.finish().map_err(|source| RecordError::Mcap {
            path: path.clone(),
            source,
        })?;
        let mut buffered = writer.into_inner();
        buffered
            .flush()
            .and_then(|()| buffered.get_ref().sync_all())
            .map_err(|source| RecordError::Io { path, source })
    }
}

impl Sink {
    /// Virtual time of `tick` in nanoseconds.
    fn log_time_ns(&self, tick: u32) -> u64 {
        // u32 ticks * 1e9 fits in u64 with room to spare.
        u64::from(tick) * 1_000_000_000 / self.tick_hz
    }

    /// Writes a message of a JSON channel.
    fn put<T: Serialize>(&mut self, topic: Topic, tick: u32, msg: &T) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|source| RecordError::Json {
            path: self.path.clone(),
            context: topic.name().into(),
            source,
        })?;
        self.write(topic, tick)
    }

    /// Writes a message of a well-known (protobuf) channel.
    fn put_known<T: Encode>(
        &mut self,
        topic: Topic,
        tick: u32,
        msg: &T,
    ) -> Result<(), RecordError> {
        self.buf.clear();
        // A Vec grows as needed, so encoding into it cannot run short.
        msg.encode(&mut self.buf)
            .map_err(|e| RecordError::Protobuf {
                path: self.path.clone(),
                topic: topic.name(),
                what: e.to_string(),
            })?;
        self.write(topic, tick)
    }

    /// Writes `buf` on `topic` at `tick`, and mirrors it.
    fn write(&mut self, topic: Topic, tick: u32) -> Result<(), RecordError> {
        let i = topic as usize;
        let time = self.log_time_ns(tick);
        let header = MessageHeader {
            channel_id: self.channel_ids[i],
            sequence: self.sequences[i],
            log_time: time,
            publish_time: time,
        };
        self.sequences[i] = self.sequences[i].wrapping_add(1);
        if let Some(mirror) = &mut self.mirror {
            mirror.publish(i, time, &self.buf);
        }
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(|source| RecordError::Mcap {
                path: self.path.clone(),
                source,
            })
    }
}

/// Reads a recording written by [`TelemetryWriter`], for `rig replay`.
pub fn read_recording(path: &Path) -> Result<Recording, RecordError> {
    let file = File::open(path).map_err(|source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_recording(file, path)
}

/// Largest record or decompressed chunk accepted: far above what the writer
/// produces (1 MiB chunks), far below what a corrupt length could ask for.
const RECORD_LIMIT_BYTES: usize = 64 * 1024 * 1024;

fn parse_recording(mut input: impl Read, path: &Path) -> Result<Recording, RecordError> {
    let malformed = |what: String| RecordError::Malformed {
        path: path.to_path_buf(),
        what,
    };
    let json_err = |context: &str, source| RecordError::Json {
        path: path.to_path_buf(),
        context: context.into(),
        source,
    };

    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(RECORD_LIMIT_BYTES),
    );
    let mut topics: BTreeMap<u16, Topic> = BTreeMap::new();
    let mut frames = Vec::new();
    let mut events = Vec::new();
    let mut scenario: Option<BTreeMap<String, String>> = None;
    let mut run: Option<BTreeMap<String, String>> = None;
    let mut footer_seen = false;
    let mut initial_life = None;
    let mut offset = 0u64;
    let mut ends_early_at = None;
    let mut at_end = false;
    let damaged = |offset, source| RecordError::Damaged {
        path: path.to_path_buf(),
        offset,
        source,
    };
    let mut take = |record: Record<'_>| -> Result<(), RecordError> {
        match record {
            Record::Channel(c) => {
                let Some(topic) = Topic::ALL.into_iter().find(|t| t.name() == c.topic) else {
                    return Err(malformed(format!("unknown channel {:?}", c.topic)));
                };
                let expected = topic.message_encoding();
                if c.message_encoding != expected {
                    return Err(malformed(format!(
                        "channel {} has encoding {:?}, not {expected}",
                        c.topic, c.message_encoding
                    )));
                }
                topics.insert(c.id, topic);
            }
            Record::Message { header, data } => match topics.get(&header.channel_id) {
                Some(Topic::Frames) => frames.push(
                    serde_json::from_slice::<RecordedFrame>(&data)
                        .map_err(|e| json_err("/frames", e))?,
                ),
                Some(Topic::Events) => events.push(
                    serde_json::from_slice::<Event>(&data).map_err(|e| json_err("/events", e))?,
                ),
                Some(_) => {}
                None => {
                    return Err(malformed(format!(
                        "message on channel {} before its channel record",
                        header.channel_id
                    )));
                }
            },
            Record::Metadata(m) if m.name == META_SCENARIO => scenario = Some(m.metadata),
            Record::Metadata(m) if m.name == META_RUN => run = Some(m.metadata),
            Record::Attachment { header, data, .. } if header.name == INITIAL_LIFE => {
                initial_life = Some(data.into_owned());
            }
            Record::Footer(_) => footer_seen = true,
            _ => {}
        }
        Ok(())
    };

    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(event) => event,
            // A killed run: what its complete chunks hold is readable.
            Err(mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc) if at_end => {
                ends_early_at = Some(offset);
                break;
            }
            Err(source) => return Err(damaged(offset, source)),
        };
        match event {
            LinearReadEvent::ReadRequest(need) => {
                let n = input
                    .read(reader.insert(need))
                    .map_err(|source| RecordError::Io {
                        path: path.to_path_buf(),
                        source,
                    })?;
                reader.notify_read(n);
                offset += n as u64;
                at_end = n == 0;
            }
            LinearReadEvent::Record { opcode, data } => {
                match mcap::parse_record(opcode, data).map_err(|e| damaged(offset, e))? {
                    Record::Chunk { header, data } => {
                        let content =
                            chunk_content(&header, &data).map_err(|e| damaged(offset, e))?;
                        for record in chunk_records(&content) {
                            let (opcode, body) = record.map_err(|e| damaged(offset, e))?;
                            take(
                                mcap::parse_record(opcode, body).map_err(|e| damaged(offset, e))?,
                            )?;
                        }
                    }
                    record => take(record)?,
                }
            }
        }
    }
    if !footer_seen && ends_early_at.is_none() {
        return Err(malformed("no footer: the file ends early".into()));
    }
    if ends_early_at.is_some() && frames.is_empty() {
        return Err(RecordError::EndsEarly {
            path: path.to_path_buf(),
            offset,
        });
    }
    let scenario = scenario.ok_or_else(|| malformed("no `scenario` metadata".into()))?;
    let run = run.ok_or_else(|| malformed("no `run` metadata".into()))?;
    let get = |map: &BTreeMap<String, String>, record: &str, key: &str| {
        map.get(key)
            .cloned()
            .ok_or_else(|| malformed(format!("metadata `{record}` lacks `{key}`")))
    };
    let number = |key: &str| -> Result<u64, RecordError> {
        let text = get(&run, META_RUN, key)?;
        text.parse()
            .map_err(|_| malformed(format!("metadata run.{key} = {text:?} is not a number")))
    };
    let small = |key: &str| -> Result<u32, RecordError> {
        u32::try_from(number(key)?)
            .map_err(|_| malformed(format!("metadata run.{key} is out of range")))
    };
    let fingerprint = {
        let text = get(&run, META_RUN, "fingerprint")?;
        let hex = text.strip_prefix("0x").unwrap_or(&text);
        u32::from_str_radix(hex, 16)
            .map_err(|_| malformed(format!("metadata run.fingerprint = {text:?} is not hex")))?
    };
    let names = |key: &str| -> Result<Vec<String>, RecordError> {
        let text = get(&run, META_RUN, key)?;
        serde_json::from_str(&text).map_err(|e| json_err(&format!("metadata run.{key}"), e))
    };
    let meta = RunMeta {
        scenario_toml: get(&scenario, META_SCENARIO, "toml")?,
        scenario_name: get(&scenario, META_SCENARIO, "name")?,
        seed: number("seed")?,
        tick_hz: small("tick_hz")?,
        physics_hz: small("physics_hz")?,
        fingerprint,
        sensor_names: names("sensor_names")?,
        actuator_names: names("actuator_names")?,
        initial_life,
    };
    Ok(Recording {
        meta,
        frames,
        events,
        ends_early_at,
    })
}

/// A chunk's records, decompressed and checked against its header's size
/// and CRC. The reader reads them here, not in the MCAP library: its own
/// path through an uncompressed chunk underflows on a record that claims
/// more bytes than the chunk has left (found by fuzzing `rig replay`).
fn chunk_content(header: &ChunkHeader, data: &[u8]) -> Result<Vec<u8>, McapError> {
    let size = usize::try_from(header.uncompressed_size)
        .ok()
        .filter(|s| *s <= RECORD_LIMIT_BYTES)
        .ok_or(McapError::ChunkBufferTooLarge(header.uncompressed_size))?;
    let content = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => zstd::bulk::decompress(data, size)
            .map_err(|e| McapError::DecompressionError(e.to_string()))?,
        other => return Err(McapError::UnsupportedCompression(other.to_owned())),
    };
    if content.len() != size {
        return Err(McapError::BadChunkLength {
            header: header.uncompressed_size,
            available: content.len() as u64,
        });
    }
    let calculated = crc32fast::hash(&content);
    if header.uncompressed_crc != 0 && header.uncompressed_crc != calculated {
        return Err(McapError::BadChunkCrc {
            saved: header.uncompressed_crc,
            calculated,
        });
    }
    Ok(content)
}

/// The (opcode, body) of each record in a chunk's content, every length
/// checked against what is left.
fn chunk_records(mut rest: &[u8]) -> impl Iterator<Item = Result<(u8, &[u8]), McapError>> {
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let record = rest.split_first_chunk::<9>().and_then(|(head, tail)| {
            let len = usize::try_from(u64::from_le_bytes(head[1..].try_into().ok()?)).ok()?;
            let body = tail.get(..len)?;
            Some((head[0], body, &tail[len..]))
        });
        match record {
            Some((opcode, body, tail)) => {
                rest = tail;
                Some(Ok((opcode, body)))
            }
            None => {
                rest = &[];
                Some(Err(McapError::UnexpectedEoc))
            }
        }
    })
}

/// Reads a recording from bytes in memory (tests, fuzzing).
#[doc(hidden)]
pub fn read_recording_bytes(bytes: &[u8]) -> Result<Recording, RecordError> {
    parse_recording(bytes, Path::new("<memory>"))
}
