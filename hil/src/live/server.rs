//! The Foxglove WebSocket server of a live run: it publishes every channel
//! of the recording (same topics, schemas, bytes and virtual times) and
//! offers the session's commands as services.
//!
//! Services (JSON requests, JSON answers):
//! - `pause`, `resume`: `{}`;
//! - `step`: `{"ticks": n}` (1 if absent);
//! - `perturb`: a `[[perturbations]]` entry without `at_s`, e.g.
//!   `{"action": "switch_light", "id": "lamp", "on": false}`; it takes
//!   effect at the next tick, and the answer gives its `at_s`.
//!
//! The layout (`/scene`) is sent once at the start and on each change, so
//! the server keeps the last one and sends it to each client that
//! subscribes later.
//!
//! What it must not do: make the run wait. Publishing never blocks: a
//! client that falls behind loses its oldest messages (the server's queue
//! per client, [`BACKLOG`] messages), and the run goes on.

use std::net::SocketAddr;
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use foxglove::websocket::service::{Request, Service, ServiceSchema};
use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

use super::Command;
use crate::error::RigError;
use crate::record::telemetry::{ChannelSpec, Mirror};

/// Messages queued per client before its oldest are dropped: about ten
/// simulated seconds of every channel at 20 Hz.
pub const BACKLOG: usize = 4096;

/// How long a `perturb` call waits for the run to take it (a paused run
/// takes it at once, a running one at its next tick).
const ANSWER_WAIT: Duration = Duration::from_secs(10);

/// A started server; it stops when dropped.
pub struct LiveServer {
    context: Arc<Context>,
    latched: Arc<Latched>,
    handle: Option<foxglove::WebSocketServerHandle>,
}

impl LiveServer {
    /// Serves on `addr`; the commands of its clients arrive on the returned
    /// receiver.
    ///
    /// # Errors
    /// [`RigError::Live`] if the server cannot bind `addr`.
    pub fn start(addr: SocketAddr) -> Result<(Self, mpsc::Receiver<Command>), RigError> {
        let (commands, received) = mpsc::channel();
        let context = Context::new();
        let latched = Arc::new(Latched::default());
        let handle = WebSocketServer::new()
            .name("emergent rig")
            .bind(addr.ip().to_string(), addr.port())
            .context(&context)
            .capabilities([Capability::Services])
            .supported_encodings(["json"])
            .message_backlog_size(BACKLOG)
            .services(services(&commands))
            .listener(latched.clone())
            .start_blocking()
            .map_err(|e| RigError::Live {
                addr: addr.to_string(),
                what: e.to_string(),
            })?;
        Ok((
            Self {
                context,
                latched,
                handle: Some(handle),
            },
            received,
        ))
    }

    /// The port it listens on (the one chosen, for port 0).
    pub fn port(&self) -> u16 {
        self.handle.as_ref().map_or(0, |h| h.port())
    }

    /// A [`Mirror`] that publishes what the recording writes.
    pub fn mirror(&self) -> Box<dyn Mirror> {
        Box::new(Publisher {
            context: self.context.clone(),
            latched: self.latched.clone(),
            channels: Vec::new(),
        })
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Some(handle) = self.handle.take() {
            handle.stop().wait_blocking();
        }
    }
}

/// Publishes the recording's messages on the server's channels.
struct Publisher {
    context: Arc<Context>,
    latched: Arc<Latched>,
    channels: Vec<Option<Arc<RawChannel>>>,
}

/// Topics whose last message a late subscriber is sent.
const LATCHED: [&str; 1] = ["/scene"];

/// The last message of each [`LATCHED`] topic.
#[derive(Default)]
struct Latched(Mutex<Vec<LastMessage>>);

/// A channel's last message: the channel, the bytes, the virtual time.
type LastMessage = (Arc<RawChannel>, Vec<u8>, u64);

impl ServerListener for Latched {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let last = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        for (c, message, time) in last.iter().filter(|(c, ..)| c.id() == channel.id()) {
            c.log_with_meta_to_sink(
                message,
                PartialMetadata {
                    log_time: Some(*time),
                },
                client.sink_id(),
            );
        }
    }
}

impl Mirror for Publisher {
    fn advertise(&mut self, channels: &[ChannelSpec]) {
        self.channels = channels
            .iter()
            .map(|c| {
                ChannelBuilder::new(c.topic)
                    .context(&self.context)
                    .schema(Schema::new(
                        c.schema_name.clone(),
                        c.schema_encoding.clone(),
                        c.schema.clone(),
                    ))
                    .message_encoding(c.message_encoding)
                    .build_raw()
                    // A topic the context refuses (it never does for
                    // distinct names) is simply not served.
                    .ok()
            })
            .collect();
    }

    fn publish(&mut self, channel: usize, log_time_ns: u64, message: &[u8]) {
        if let Some(Some(c)) = self.channels.get(channel) {
            if LATCHED.contains(&c.topic()) {
                let mut last = self
                    .latched
                    .0
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner);
                last.retain(|(l, ..)| l.id() != c.id());
                last.push((c.clone(), message.to_vec(), log_time_ns));
            }
            c.log_with_meta(
                message,
                PartialMetadata {
                    log_time: Some(log_time_ns),
                },
            );
        }
    }
}

/// The session's services, each sending its command to the run.
fn services(commands: &Sender<Command>) -> Vec<Service> {
    let schema = |name: &str| {
        ServiceSchema::new(name).with_request(
            "json",
            Schema::new(name, "jsonschema", br#"{"type":"object"}"#.to_vec()),
        )
    };
    let simple = |name: &'static str, command: fn(&Request) -> Result<Command, String>| {
        let commands = commands.clone();
        Service::builder(name, schema(name)).handler_fn(move |request: Request| {
            let command = command(&request)?;
            commands
                .send(command)
                .map_err(|_| "the run has ended".to_owned())?;
            Ok::<_, String>(br#"{"ok":true}"#.to_vec())
        })
    };
    let perturb = {
        let commands = commands.clone();
        Service::builder("perturb", schema("perturb")).blocking_handler_fn(
            move |request: Request| {
                let entry: toml::Table = serde_json::from_slice(request.payload())
                    .map_err(|e| format!("not a perturbation table: {e}"))?;
                let (answer, answered) = mpsc::channel();
                commands
                    .send(Command::Perturb(entry, answer))
                    .map_err(|_| "the run has ended".to_owned())?;
                let taken = answered
                    .recv_timeout(ANSWER_WAIT)
                    .map_err(|_| "the run did not answer".to_owned())??;
                Ok::<_, String>(format!(r#"{{"ok":true,"at_s":{}}}"#, taken.at_s).into_bytes())
            },
        )
    };
    vec![
        simple("pause", |_| Ok(Command::Pause)),
        simple("resume", |_| Ok(Command::Resume)),
        simple("step", |r| {
            #[derive(serde::Deserialize)]
            struct Step {
                #[serde(default = "one")]
                ticks: u32,
            }
            fn one() -> u32 {
                1
            }
            let payload = if r.payload().is_empty() {
                b"{}".as_slice()
            } else {
                r.payload()
            };
            let step: Step =
                serde_json::from_slice(payload).map_err(|e| format!("not a step: {e}"))?;
            Ok(Command::Step(step.ticks))
        }),
        perturb,
    ]
}
