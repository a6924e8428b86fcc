//! Watching a run as it goes (`rig run --live`): pacing to a chosen speed,
//! and a session a viewer steers (pause, step, resume, stimuli).
//!
//! - [`Speed`] and [`Pace`]: the run keeps to `--speed` times real time by
//!   sleeping between ticks; virtual time stays the only clock the run
//!   obeys, so pacing changes no output but the wall-clock figures;
//! - [`Session`]: the commands a viewer sends, applied at tick boundaries.
//!   A stimulus becomes a perturbation at the next tick, validated as a
//!   scenario's own would be, and is written out with the scenario
//!   (`scenario.toml` in the output folder), so running that file again
//!   gives the same `state_hash`;
//! - `server` (the `live` feature): the Foxglove WebSocket server that
//!   publishes the recording's channels and turns service calls into
//!   commands.
//!
//! What it must not know: what a tick does. Invariant: a session with no
//! commands changes nothing about the run.

#[cfg(feature = "live")]
mod server;

use std::net::SocketAddr;
use std::path::Path;
use std::sync::mpsc::{Receiver, Sender};
use std::time::{Duration, Instant};

#[cfg(feature = "live")]
pub use server::LiveServer;

use crate::error::RigError;
use crate::record::telemetry::Mirror;
use crate::scenario::{Perturbation, Scenario};

/// A live run: the session its viewers steer, what publishes the recording
/// to them (until the recording takes it), and the server, which stops
/// when this is dropped.
pub struct Served {
    /// The viewers' commands.
    pub session: Session,
    /// Publishes what the recording writes.
    pub mirror: Option<Box<dyn Mirror>>,
    #[cfg(feature = "live")]
    _server: LiveServer,
}

/// Serves `scenario`'s run on `addr`.
///
/// # Errors
/// [`RigError::Live`] if the server cannot start (or the rig was built
/// without the `live` feature).
pub fn serve(scenario: &Scenario, addr: SocketAddr) -> Result<Served, RigError> {
    #[cfg(feature = "live")]
    {
        let (server, commands) = LiveServer::start(addr)?;
        // What a person needs to connect; the run's own output is stdout.
        eprintln!(
            "live: ws://{}:{} (Foxglove: Open connection, Foxglove WebSocket)",
            addr.ip(),
            server.port()
        );
        Ok(Served {
            session: Session::new(scenario, commands)?,
            mirror: Some(server.mirror()),
            _server: server,
        })
    }
    #[cfg(not(feature = "live"))]
    {
        let _ = scenario;
        Err(RigError::Live {
            addr: addr.to_string(),
            what: "this rig was built without its `live` feature".into(),
        })
    }
}

/// How fast a run goes against the wall clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// This many simulated seconds per wall second.
    Times(f64),
    /// As fast as it can.
    Max,
}

impl std::str::FromStr for Speed {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "max" {
            return Ok(Speed::Max);
        }
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(Speed::Times(x)),
            _ => Err(format!(
                "`{s}` is not a speed: give a positive factor of real time (1, 10, 0.5) or `max`"
            )),
        }
    }
}

/// Keeps a run to its [`Speed`]: before tick `n`, waits until `n` ticks of
/// virtual time have passed at that speed since the last restart.
#[derive(Debug)]
pub struct Pace {
    per_tick: Option<Duration>,
    origin: Instant,
    origin_tick: u32,
}

impl Pace {
    /// Paces ticks of `tick_hz` at `speed`.
    pub fn new(speed: Speed, tick_hz: u32) -> Self {
        let per_tick = match speed {
            Speed::Times(x) => Some(Duration::from_secs_f64(1.0 / (f64::from(tick_hz) * x))),
            Speed::Max => None,
        };
        Self {
            per_tick,
            origin: Instant::now(),
            origin_tick: 0,
        }
    }

    /// Waits until tick `tick` is due.
    pub fn wait(&self, tick: u32) {
        let Some(per_tick) = self.per_tick else {
            return;
        };
        let due = self.origin + per_tick * (tick - self.origin_tick);
        if let Some(ahead) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(ahead);
        }
    }

    /// Counts from `tick` now (after a pause, so the run does not race to
    /// catch up).
    pub fn restart(&mut self, tick: u32) {
        self.origin = Instant::now();
        self.origin_tick = tick;
    }
}

/// What a viewer asks of a live run.
#[derive(Debug)]
pub enum Command {
    /// Stop before the next tick.
    Pause,
    /// Run on.
    Resume,
    /// Run this many ticks, then pause.
    Step(u32),
    /// Apply this `[[perturbations]]` entry (without `at_s`) at the next
    /// tick; the answer is the perturbation taken, or why it was not.
    Perturb(toml::Table, Sender<Result<Perturbation, String>>),
}

/// A live run's side of the session: the commands, whether it is paused,
/// and the stimuli taken so far.
pub struct Session {
    commands: Receiver<Command>,
    /// The scenario as TOML, with every stimulus taken appended.
    table: toml::Table,
    origin: String,
    paused: bool,
    /// Ticks left to run before pausing, while stepping.
    stepping: Option<u32>,
}

/// What [`Session::before_tick`] found.
#[derive(Debug, Default)]
pub struct BeforeTick {
    /// Stimuli taken, each due at the next tick, for the loop to schedule.
    pub taken: Vec<Perturbation>,
    /// Whether the run was held (its pace restarts).
    pub was_paused: bool,
}

impl Session {
    /// A session of `scenario` that `commands` steer.
    ///
    /// # Errors
    /// [`RigError::Body`] if the scenario's own text does not read back
    /// (a bug: it was written by the rig).
    pub fn new(scenario: &Scenario, commands: Receiver<Command>) -> Result<Self, RigError> {
        let table = toml::from_str(&scenario.source)
            .map_err(|e| RigError::Body(format!("the run's scenario is not TOML: {e}")))?;
        Ok(Self {
            commands,
            table,
            origin: scenario.origin.clone(),
            paused: false,
            stepping: None,
        })
    }

    /// Handles every command that came in since the last tick, and blocks
    /// while paused; `next_s` is the next tick's time.
    pub fn before_tick(&mut self, next_s: f64) -> BeforeTick {
        let mut out = BeforeTick::default();
        match self.stepping {
            Some(0) => {
                self.stepping = None;
                self.paused = true;
            }
            Some(n) => self.stepping = Some(n - 1),
            None => {}
        }
        loop {
            let command = if self.paused {
                out.was_paused = true;
                match self.commands.recv() {
                    Ok(c) => c,
                    // No viewer can ever resume it: run on.
                    Err(_) => {
                        self.paused = false;
                        break;
                    }
                }
            } else {
                match self.commands.try_recv() {
                    Ok(c) => c,
                    Err(_) => break,
                }
            };
            match command {
                Command::Pause => self.paused = true,
                Command::Resume => {
                    self.paused = false;
                    self.stepping = None;
                }
                Command::Step(0) => {}
                Command::Step(n) => {
                    self.paused = false;
                    self.stepping = Some(n - 1);
                }
                Command::Perturb(entry, answer) => {
                    let result = self.take(entry, next_s);
                    if let Ok(p) = &result {
                        out.taken.push(p.clone());
                    }
                    // A caller that stopped waiting has nothing to be told.
                    let _ = answer.send(result);
                }
            }
        }
        out
    }

    /// Takes `entry` as a perturbation at `at_s` if the scenario with it
    /// appended is still valid, and returns it as the scenario resolves it.
    fn take(&mut self, mut entry: toml::Table, at_s: f64) -> Result<Perturbation, String> {
        entry.insert("at_s".into(), toml::Value::Float(at_s));
        let mut table = self.table.clone();
        let list = table
            .entry("perturbations")
            .or_insert_with(|| toml::Value::Array(Vec::new()));
        let toml::Value::Array(list) = list else {
            return Err("the scenario's `perturbations` is not a list".into());
        };
        list.push(toml::Value::Table(entry));
        let text = toml::to_string(&table).map_err(|e| e.to_string())?;
        let resolved = Scenario::parse(&text, &self.origin).map_err(|e| e.to_string())?;
        // Sorted by time with file order among equals: the entry just
        // appended is the last one due by `at_s`.
        let at = resolved.perturbations.partition_point(|q| q.at_s <= at_s);
        let taken = at
            .checked_sub(1)
            .and_then(|i| resolved.perturbations.get(i))
            .ok_or("the perturbation did not resolve")?
            .clone();
        self.table = table;
        Ok(taken)
    }

    /// Writes the scenario with every stimulus taken to `dir/scenario.toml`.
    ///
    /// # Errors
    /// [`RigError::Output`] if the file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), RigError> {
        let path = dir.join("scenario.toml");
        let text = toml::to_string(&self.table)
            .map_err(|e| RigError::Body(format!("the live scenario does not write: {e}")))?;
        crate::atomic_file::write(&path, text.as_bytes())
            .map_err(|source| RigError::Output { path, source })
    }
}
