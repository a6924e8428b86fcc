//! A synthetic run written through every recording output: the MCAP
//! round-trips exactly, every channel has a schema, the summary counts what
//! happened, the JUnit carries failures and the report stays small and
//! well-formed.

mod record_common;

use std::collections::BTreeMap;

use emergent_hil::record::{
    ExpectationResult, ReportBuilder, Summary, SummaryBuilder, TelemetryWriter, read_recording,
    write_junit,
};
use emergent_hil::signals::Event;
use emergent_twin::world::config::WorldConfig;
use record_common::{TICK_HZ, events, meta, record, scene, scratch};

const TICKS: u32 = 400;
const OFF: std::ops::Range<u32> = 300..340;

fn docked() -> Vec<std::ops::Range<u32>> {
    vec![100..150, 200..260]
}

fn expectations() -> Vec<ExpectationResult> {
    vec![
        ExpectationResult {
            name: "docks_within(7200 s)".into(),
            passed: true,
            detail: "first contact at tick 100".into(),
        },
        ExpectationResult {
            name: "summary.brownouts == 0".into(),
            passed: false,
            detail: "brownouts = 1 (tick 300) <expected 0 & none>".into(),
        },
    ]
}

/// Runs the synthetic stream through all four outputs and returns the
/// events fed in and the summary.
fn write_all(dir: &std::path::Path, ticks: u32) -> (Vec<Event>, Summary) {
    let docked = docked();
    let mut telemetry =
        TelemetryWriter::create(&dir.join("run.mcap"), &meta(), scene(), None).expect("create");
    let mut summary = SummaryBuilder::new("synthetic", 7, TICK_HZ, (3.0, 3.0));
    let mut report = ReportBuilder::new();
    let mut all_events = Vec::new();
    for i in 0..ticks {
        let r = record(i, &docked, &OFF);
        let ev = events(i, &docked, &OFF);
        telemetry.tick(&r).expect("tick");
        telemetry.events(&ev).expect("events");
        summary.observe(&r, &ev, 1000 + u64::from(i % 10) * 100);
        report.observe(&r, &ev);
        all_events.extend(ev);
    }
    telemetry.finish().expect("finish");
    let summary = summary.finish(0.5, 0x0123_4567_89ab_cdef, 3, expectations());
    summary.write(&dir.join("summary.json")).expect("summary");
    report
        .finish(&summary, &WorldConfig::default(), &dir.join("report.html"))
        .expect("report");
    write_junit(&summary, &dir.join("junit.xml")).expect("junit");
    (all_events, summary)
}

#[test]
fn a_synthetic_run_writes_all_four_outputs() {
    let dir = scratch("all-four");
    write_all(&dir, TICKS);
    for f in ["run.mcap", "summary.json", "report.html", "junit.xml"] {
        let len = std::fs::metadata(dir.join(f)).expect(f).len();
        assert!(len > 0, "{f} is empty");
    }
}

#[test]
fn the_mcap_round_trips_frames_events_and_meta_exactly() {
    let dir = scratch("round-trip");
    let (events, _) = write_all(&dir, TICKS);
    let rec = read_recording(&dir.join("run.mcap")).expect("read");
    assert_eq!(rec.meta, meta());
    assert_eq!(rec.events, events);
    assert_eq!(rec.frames.len(), TICKS as usize);
    let docked = docked();
    for (i, f) in rec.frames.iter().enumerate() {
        let r = record(i as u32, &docked, &OFF);
        assert_eq!(f.tick, r.tick);
        assert_eq!(f.powered, r.truth.powered);
        assert_eq!(f.sensors, r.sensors);
        assert_eq!(f.actions, r.actions);
    }
}

#[test]
fn a_record_claiming_a_huge_length_is_refused_without_reading_it() {
    let dir = scratch("huge-length");
    write_all(&dir, 50);
    let mut bytes = std::fs::read(dir.join("run.mcap")).expect("read");
    // After the 8-byte magic: the header record's opcode, then its length.
    bytes[9..17].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    let e = emergent_hil::record::telemetry::read_recording_bytes(&bytes)
        .expect_err("a 2^63-byte record");
    assert!(
        matches!(e, emergent_hil::record::RecordError::Damaged { offset, .. } if offset < 64 * 1024),
        "{e:?}"
    );
}

#[test]
fn the_same_run_gives_the_same_mcap_bytes() {
    let a = scratch("determinism-a");
    let b = scratch("determinism-b");
    write_all(&a, 200);
    write_all(&b, 200);
    let read = |d: &std::path::Path| std::fs::read(d.join("run.mcap")).expect("read");
    assert_eq!(read(&a), read(&b));
}

#[test]
fn the_mcap_has_every_channel_with_a_schema_and_both_metadata_records() {
    let dir = scratch("channels");
    write_all(&dir, TICKS);
    let bytes = std::fs::read(dir.join("run.mcap")).expect("read");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("present");
    let mut topics = BTreeMap::new();
    let well_known = ["/scene", "/tf", "/truth/trail", "/log"];
    for c in summary.channels.values() {
        let schema = c.schema.as_ref().expect("schema");
        topics.insert(c.topic.clone(), c.id);
        if well_known.contains(&c.topic.as_str()) {
            assert_eq!(schema.encoding, "protobuf", "{}", c.topic);
            assert_eq!(c.message_encoding, "protobuf", "{}", c.topic);
            assert!(schema.name.starts_with("foxglove."), "{}", c.topic);
            continue;
        }
        assert_eq!(schema.encoding, "jsonschema", "{}", c.topic);
        assert_eq!(c.message_encoding, "json", "{}", c.topic);
        let doc: serde_json::Value = serde_json::from_slice(&schema.data).expect("schema json");
        assert_eq!(doc["type"], "object", "{}", c.topic);
    }
    let expected = [
        "/sensors",
        "/actions",
        "/physiology",
        "/drives",
        "/fuzz",
        "/truth/pose",
        "/truth/contact",
        "/truth/soc",
        "/station",
        "/events",
        "/frames",
        "/organism",
        "/scene",
        "/tf",
        "/truth/trail",
        "/log",
    ];
    for t in expected {
        assert!(topics.contains_key(t), "missing {t}");
    }
    assert_eq!(topics.len(), expected.len());
    let stats = summary.stats.expect("stats");
    let powered_ticks = TICKS - (OFF.end - OFF.start);
    assert_eq!(
        stats.channel_message_counts[&topics["/frames"]],
        u64::from(TICKS)
    );
    assert_eq!(
        stats.channel_message_counts[&topics["/sensors"]],
        u64::from(powered_ticks)
    );
    // Log time is virtual: the last tick at (TICKS - 1) / 20 Hz.
    assert_eq!(stats.message_end_time, u64::from(TICKS - 1) * 50_000_000);
    let names: Vec<&str> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(names, ["scenario", "run"]);

    // A /sensors message names its channels.
    let mut found = false;
    for m in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        if m.channel.topic == "/sensors" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).expect("json");
            assert_eq!(v["counts"]["battery_mv"], 3700);
            assert_eq!(v["counts"]["light"], -3);
            found = true;
            break;
        }
    }
    assert!(found);
}

#[test]
fn summary_fields_count_what_the_synthetic_stream_did() {
    let dir = scratch("summary");
    let (events, s) = write_all(&dir, TICKS);
    assert_eq!(s.ticks, u64::from(TICKS));
    assert_eq!(s.sim_s, f64::from(TICKS) / f64::from(TICK_HZ));
    assert_eq!(s.dock_contacts, 2, "two contact episodes");
    assert_eq!(s.charging_s, (50.0 + 60.0) / f64::from(TICK_HZ));
    assert_eq!(s.brownouts, 1);
    assert_eq!(s.rescues, 1);
    let collisions = events
        .iter()
        .filter(|e| matches!(e.kind, emergent_hil::signals::EventKind::Collision))
        .count();
    assert_eq!(s.collisions as usize, collisions);
    assert!(s.min_soc < 0.9 && s.min_soc > 0.89);
    assert!((s.final_soc - f64::from(record(TICKS - 1, &docked(), &OFF).truth.soc)).abs() < 1e-9);
    // An ellipse of semi-axes 0.8 and 0.6 m swept 4 rad, minus the rescue step.
    assert!(s.distance_m > 2.2 && s.distance_m < 3.0, "{}", s.distance_m);
    assert_eq!(s.state_hash, "0123456789abcdef");
    assert_eq!(s.clamped_inputs, 3);
    assert_eq!(s.real_time_factor, 40.0);
    // Durations 1000..=1900 ns, 40 ticks each: the median is 1400 ns, within
    // the histogram's 1/16 resolution.
    let p50 = s.tick_ns.p50 as f64;
    assert!((p50 / 1400.0 - 1.0).abs() < 1.0 / 16.0, "{:?}", s.tick_ns);
    assert_eq!(s.tick_ns.max, 1900);
    assert_eq!(s.field("dock_contacts"), Some(2.0));
    assert_eq!(s.field("charging_s"), Some(5.5));
    assert_eq!(s.field("no_such_field"), None);
    // Figures of things this stream never shows (no station `full`, no
    // memory health) are absent, never a made-up number.
    let absent = [
        "full_to_leave_s_median",
        "memory.live_contingencies",
        "memory.contexts",
        "memory.place_cells",
        "memory.place_value_spread",
    ];
    for f in Summary::FIELDS {
        assert_eq!(s.field(f).is_some(), !absent.contains(&f), "{f}");
    }
    assert_eq!(Summary::read(&dir.join("summary.json")).expect("read"), s);
}

#[test]
fn junit_has_a_failure_carrying_the_detail_of_a_failing_expectation() {
    let dir = scratch("junit");
    write_all(&dir, 50);
    let xml = std::fs::read_to_string(dir.join("junit.xml")).expect("read");
    let report = quick_junit::Report::deserialize_from_str(&xml).expect("parses");
    assert_eq!(report.tests, 2);
    assert_eq!(report.failures, 1);
    let suite = &report.test_suites[0];
    assert_eq!(suite.name.as_str(), "synthetic");
    let failed = suite
        .test_cases
        .iter()
        .find(|c| c.name.as_str() == "summary.brownouts == 0")
        .expect("case");
    match &failed.status {
        quick_junit::TestCaseStatus::NonSuccess { kind, message, .. } => {
            assert_eq!(*kind, quick_junit::NonSuccessKind::Failure);
            assert_eq!(
                message.as_ref().map(|m| m.as_str()),
                Some("brownouts = 1 (tick 300) <expected 0 & none>")
            );
        }
        other => panic!("expected a failure, got {other:?}"),
    }
}

/// Checks that `text` is well-formed XML, ignoring the HTML doctype.
fn assert_well_formed(text: &str) {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0i64;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(_)) => depth += 1,
            Ok(quick_xml::events::Event::End(_)) => depth -= 1,
            Ok(quick_xml::events::Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!("not well-formed at {}: {e}", reader.buffer_position()),
        }
        assert!(depth >= 0);
    }
    assert_eq!(depth, 0, "unclosed elements");
}

#[test]
fn the_report_is_well_formed_self_contained_and_shows_the_failure() {
    let dir = scratch("report");
    write_all(&dir, TICKS);
    let html = std::fs::read_to_string(dir.join("report.html")).expect("read");
    assert_well_formed(&html);
    assert!(
        html.matches("<svg").count() >= 6,
        "map and five time charts"
    );
    assert!(html.contains("summary.brownouts == 0"));
    assert!(html.contains("&lt;expected 0 &amp; none&gt;"));
    assert!(!html.contains("<script"));
    assert!(!html.contains("href=\"http"));
    assert!(!html.contains("src="));
}

#[test]
fn a_two_hour_report_stays_under_two_megabytes() {
    let dir = scratch("report-2h");
    let docked: Vec<_> = (0..30).map(|k| k * 4800 + 1000..k * 4800 + 2500).collect();
    let off = 50_000..50_600;
    let mut report = ReportBuilder::new();
    let mut summary = SummaryBuilder::new("synthetic", 7, TICK_HZ, (3.0, 3.0));
    for i in 0..144_000 {
        let mut r = record(i, &docked, &off);
        if i == 99_999 {
            r.physiology[2] = -0.75; // a one-tick dip the plot must keep
        }
        let ev = events(i, &docked, &off);
        summary.observe(&r, &ev, 2000);
        report.observe(&r, &ev);
    }
    let s = summary.finish(10.0, 1, 0, expectations());
    assert_eq!(s.dock_contacts, 30);
    let path = dir.join("report.html");
    report
        .finish(&s, &WorldConfig::default(), &path)
        .expect("report");
    let len = std::fs::metadata(&path).expect("meta").len();
    eprintln!("report for 144000 ticks: {len} bytes");
    assert!(len < 2_000_000, "{len} bytes");
    let html = std::fs::read_to_string(&path).expect("read");
    assert_well_formed(&html);
    assert!(html.contains("<svg"));
}

#[test]
fn the_mcap_draws_in_foxglove_with_well_known_schemas() {
    use foxglove::Decode;
    use foxglove::messages::{FrameTransforms, SceneUpdate};

    let dir = scratch("well-known");
    write_all(&dir, TICKS);
    let bytes = std::fs::read(dir.join("run.mcap")).expect("read");
    let mut tf = Vec::new();
    let mut scenes = Vec::new();
    let mut trail_points = 0;
    for message in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = message.expect("message");
        let schema = m.channel.schema.as_ref().map(|s| s.name.as_str());
        match m.channel.topic.as_str() {
            "/tf" => {
                assert_eq!(schema, Some("foxglove.FrameTransforms"));
                tf.push(FrameTransforms::decode(&m.data[..]).expect("tf"));
            }
            "/scene" => {
                assert_eq!(schema, Some("foxglove.SceneUpdate"));
                scenes.push(SceneUpdate::decode(&m.data[..]).expect("scene"));
            }
            "/truth/trail" => {
                let u = SceneUpdate::decode(&m.data[..]).expect("trail");
                trail_points += u.entities[0].lines[0].points.len();
            }
            _ => {}
        }
    }
    // Every tick moves the robot's frame, as the truth has it.
    assert_eq!(tf.len(), TICKS as usize);
    let docked = docked();
    let last = record(TICKS - 1, &docked, &OFF);
    let t = &tf[TICKS as usize - 1].transforms[0];
    assert_eq!(
        (t.parent_frame_id.as_str(), t.child_frame_id.as_str()),
        ("world", "robot")
    );
    let at = t.translation.expect("translation");
    assert!((at.x - f64::from(last.truth.x_m)).abs() < 1e-6, "{at:?}");
    // One layout at the start, in frames the transforms reach.
    assert_eq!(scenes.len(), 1);
    for e in &scenes[0].entities {
        assert!(
            ["world", "robot"].contains(&e.frame_id.as_str()),
            "{}",
            e.frame_id
        );
    }
    // The trail holds every tick of each completed second, plus the joint
    // to the next second.
    let seconds = (TICKS / TICK_HZ - 1) as usize;
    assert_eq!(trail_points, seconds * (TICK_HZ as usize + 1));
}

#[test]
fn the_shipped_foxglove_layout_names_only_what_a_recording_has() {
    let dir = scratch("layout");
    write_all(&dir, 60);
    let bytes = std::fs::read(dir.join("run.mcap")).expect("read");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("present");
    // Topic → its JSON schema's fields (empty for protobuf channels).
    let channels: BTreeMap<String, Vec<String>> = summary
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().expect("schema");
            let fields = serde_json::from_slice::<serde_json::Value>(&schema.data)
                .ok()
                .and_then(|d| {
                    d["properties"]
                        .as_object()
                        .map(|p| p.keys().cloned().collect())
                })
                .unwrap_or_default();
            (c.topic.clone(), fields)
        })
        .collect();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/foxglove-layout.json");
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("layout")).expect("json");
    let mut named = 0;
    for (id, panel) in layout["configById"].as_object().expect("panels") {
        for topic in panel["topics"]
            .as_object()
            .into_iter()
            .flat_map(|t| t.keys())
        {
            assert!(channels.contains_key(topic), "{id}: no channel {topic}");
            named += 1;
        }
        if let Some(topic) = panel["topicToRender"].as_str() {
            assert!(channels.contains_key(topic), "{id}: no channel {topic}");
            named += 1;
        }
        for p in panel["paths"].as_array().into_iter().flatten() {
            let value = p["value"].as_str().expect("a path");
            let (topic, field) = value.split_once('.').expect("topic.field");
            let fields = channels
                .get(topic)
                .unwrap_or_else(|| panic!("{id}: no channel {topic}"));
            assert!(
                fields.iter().any(|f| f == field),
                "{id}: {topic} has no {field}"
            );
            named += 1;
        }
    }
    assert!(named >= 8, "the layout names {named} topics and fields");
}
