//! `rig run --live`, from a WebSocket client's side: it connects with the
//! Foxglove protocol, subscribes, sees the scene and a pose that moves,
//! pauses the run, switches a light, and the scenario the run writes out
//! replays to the same state hash. A live run nobody watches is the same
//! run as one that is not live.

#![cfg(feature = "live")]

use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use emergent_hil::backend::native_link;
use emergent_hil::live::Speed;
use emergent_hil::lockstep::{self, Outputs, RunOptions, Watch};
use emergent_hil::progress::Progress;
use emergent_hil::record::Summary;
use emergent_hil::scenario::Scenario;
use foxglove::Decode;
use foxglove::messages::{FrameTransforms, SceneUpdate};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

fn first_life(duration_s: f64) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/first-life.toml");
    Scenario::load(&path)
        .expect("first-life parses")
        .with_overrides(None, Some(duration_s))
        .expect("duration")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rig-live-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(scenario: &Scenario, dir: &Path, watch: Watch) -> Summary {
    let mut link = native_link(scenario).expect("native link");
    let options = RunOptions {
        out_dir: dir.to_path_buf(),
        outputs: Outputs::All,
        life: None,
        progress: Progress::Hidden,
        backend: "native".into(),
        watch,
    };
    lockstep::run(scenario, &mut *link, &options)
        .expect("runs")
        .summary
}

/// A loopback address nobody listens on now.
fn free_addr() -> SocketAddr {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
}

/// A Foxglove WebSocket client, as the app speaks to the server.
struct Client {
    socket: WebSocket<MaybeTlsStream<TcpStream>>,
    /// Channel id by topic, from the server's advertisements.
    channels: BTreeMap<String, u64>,
    /// Service id by name.
    services: BTreeMap<String, u64>,
    /// Topic by subscription id.
    subscriptions: BTreeMap<u32, String>,
}

impl Client {
    /// Connects to `addr`, retrying while the run starts its server.
    fn connect(addr: SocketAddr) -> Self {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let mut request = format!("ws://{addr}").into_client_request().expect("url");
            request.headers_mut().insert(
                "Sec-WebSocket-Protocol",
                "foxglove.sdk.v1".parse().expect("header"),
            );
            match tungstenite::connect(request) {
                Ok((socket, _)) => {
                    if let MaybeTlsStream::Plain(s) = socket.get_ref() {
                        s.set_read_timeout(Some(Duration::from_millis(200)))
                            .expect("timeout");
                    }
                    return Self {
                        socket,
                        channels: BTreeMap::new(),
                        services: BTreeMap::new(),
                        subscriptions: BTreeMap::new(),
                    };
                }
                Err(e) if Instant::now() > deadline => panic!("no live server on {addr}: {e}"),
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        }
    }

    /// The next message: JSON ones are taken in (advertisements), binary
    /// message data returned as (topic, payload).
    fn next(&mut self) -> Option<(String, Vec<u8>)> {
        match self.socket.read() {
            Ok(Message::Text(text)) => {
                let v: serde_json::Value = serde_json::from_str(&text).expect("json");
                match v["op"].as_str() {
                    Some("advertise") => {
                        for c in v["channels"].as_array().expect("channels") {
                            let topic = c["topic"].as_str().expect("topic").to_owned();
                            self.channels.insert(topic, c["id"].as_u64().expect("id"));
                        }
                    }
                    Some("advertiseServices") => {
                        for s in v["services"].as_array().expect("services") {
                            let name = s["name"].as_str().expect("name").to_owned();
                            self.services.insert(name, s["id"].as_u64().expect("id"));
                        }
                    }
                    Some("serviceCallFailure") => panic!("a service call failed: {v}"),
                    _ => {}
                }
                None
            }
            // Opcode 1: message data (subscription, log time, payload).
            Ok(Message::Binary(b)) if b.first() == Some(&1) => {
                let id = u32::from_le_bytes(b[1..5].try_into().expect("id"));
                let topic = self.subscriptions.get(&id).cloned().unwrap_or_default();
                Some((topic, b[13..].to_vec()))
            }
            Ok(_) => None,
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                None
            }
            Err(e) => panic!("the connection broke: {e}"),
        }
    }

    /// Reads until `done` says so, or fails after `seconds`.
    fn until(&mut self, seconds: u64, what: &str, mut done: impl FnMut(&mut Self) -> bool) {
        let deadline = Instant::now() + Duration::from_secs(seconds);
        while !done(self) {
            assert!(Instant::now() < deadline, "waited {seconds} s for {what}");
        }
    }

    fn subscribe(&mut self, topics: &[&str]) {
        self.until(10, "the advertisements", |c| {
            c.next();
            topics.iter().all(|t| c.channels.contains_key(*t)) && c.services.contains_key("perturb")
        });
        let subscriptions: Vec<serde_json::Value> = topics
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let id = i as u32 + 1;
                self.subscriptions.insert(id, (*t).to_owned());
                serde_json::json!({"id": id, "channelId": self.channels[*t]})
            })
            .collect();
        let msg = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
        self.socket
            .send(Message::text(msg.to_string()))
            .expect("subscribe");
    }

    /// Calls service `name` with a JSON request (opcode 2).
    fn call(&mut self, name: &str, request: serde_json::Value, call_id: u32) {
        let mut b = vec![2u8];
        b.extend((self.services[name] as u32).to_le_bytes());
        b.extend(call_id.to_le_bytes());
        b.extend(4u32.to_le_bytes());
        b.extend(b"json");
        b.extend(request.to_string().as_bytes());
        self.socket.send(Message::binary(b)).expect("service call");
    }
}

#[test]
fn a_client_watches_pauses_and_switches_a_light_and_the_run_replays() {
    let scenario = first_life(60.0);
    let lamp = scenario.world.arena.lights[0].id.clone();
    let addr = free_addr();
    let dir = scratch("watched");
    let live = {
        let (scenario, dir) = (scenario.clone(), dir.clone());
        std::thread::spawn(move || {
            let watch = Watch {
                speed: Some(Speed::Times(10.0)),
                live: Some(addr),
            };
            run(&scenario, &dir, watch)
        })
    };

    let mut client = Client::connect(addr);
    client.subscribe(&["/scene", "/tf"]);

    // The layout arrives even though it was sent before we subscribed.
    let mut scenes = Vec::new();
    let mut xs = Vec::new();
    client.until(20, "the scene and a moving pose", |c| {
        match c.next() {
            Some((t, p)) if t == "/scene" => {
                scenes.push(SceneUpdate::decode(&p[..]).expect("scene"))
            }
            Some((t, p)) if t == "/tf" => {
                let tf = FrameTransforms::decode(&p[..]).expect("tf");
                xs.push(tf.transforms[0].translation.expect("translation").x);
            }
            _ => {}
        }
        let moved = xs.iter().any(|x| (x - xs[0]).abs() > 1e-3);
        !scenes.is_empty() && moved
    });
    let light = |u: &SceneUpdate| {
        u.entities
            .iter()
            .find(|e| e.id == format!("light/{lamp}"))
            .and_then(|e| e.spheres[0].color)
            .map(|c| (c.r, c.g, c.b))
    };
    let lit = light(&scenes[0]).expect("the lamp is in the scene");
    client.call("pause", serde_json::json!({}), 1);

    // Paused, switch the lamp off, then step: the scene shows it off.
    client.call(
        "perturb",
        serde_json::json!({"action": "switch_light", "id": lamp, "on": false}),
        2,
    );
    client.call("step", serde_json::json!({"ticks": 5}), 3);
    client.until(20, "the lamp switched off in the scene", |c| {
        match c.next() {
            Some((t, p)) if t == "/scene" => {
                let u = SceneUpdate::decode(&p[..]).expect("scene");
                light(&u).is_some_and(|now| now != lit)
            }
            _ => false,
        }
    });
    client.call("resume", serde_json::json!({}), 4);
    drop(client);
    let watched = live.join().expect("the live run");

    // The stimulus is in the scenario written out, and that scenario run
    // again without anyone watching is the same run.
    let written = dir.join("scenario.toml");
    let text = std::fs::read_to_string(&written).expect("scenario.toml");
    assert!(text.contains("switch_light"), "{text}");
    let again = Scenario::load(&written).expect("the written scenario parses");
    assert_eq!(again.perturbations.len(), 1);
    let replayed = run(&again, &scratch("replayed"), Watch::default());
    assert_eq!(watched.state_hash, replayed.state_hash);
    // And the light made a difference: without it, another run.
    let unperturbed = run(&scenario, &scratch("unperturbed"), Watch::default());
    assert_ne!(watched.state_hash, unperturbed.state_hash);
}

#[test]
fn a_live_run_nobody_watches_is_the_same_run() {
    let scenario = first_life(20.0);
    let plain = run(&scenario, &scratch("plain"), Watch::default());
    let watch = Watch {
        speed: Some(Speed::Max),
        live: Some(free_addr()),
    };
    let live = run(&scenario, &scratch("unwatched"), watch);
    assert_eq!(plain.state_hash, live.state_hash);
    assert_eq!(plain.distance_m, live.distance_m);
}
