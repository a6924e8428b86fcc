//! The lockstep: one control tick at a time, in virtual time.
//!
//! A [`Lockstep`] is one run's loop state: the twin, and for each of its
//! robots the body adapter, the firmware's link, the power state and the
//! edges seen so far; the schedule of perturbations. Each
//! [`Lockstep::tick`]: scheduled perturbations apply; the twin steps
//! `physics_hz / tick_hz` substeps, all robots together; a brownout cuts a
//! firmware's power and a recovery boots it (restoring its flash
//! snapshot); a rescue policy may help a dead robot; every powered
//! firmware is handed the sensor frame of the same instant that its own
//! drivers read from the virtual peripherals, and its action goes back
//! through its motor and LED drivers into the twin; dock contacts and
//! collisions are edge-detected from ground truth. The tick returns each
//! robot's [`TickRecord`] and [`Event`]s. What a board logged goes into
//! the events of the tick it arrived in (after the configure, a boot or
//! the tick's exchange).
//!
//! [`run`] and [`run_population`] are the driver: they tick a lockstep
//! over the scenario's length, feed every robot's tick to its observers
//! (telemetry, summary, report, expectations) and the population's, and
//! write the outputs. Beside this
//! file: `perturbations.rs` (the schedule and what each one does),
//! `power.rs` (powered, dark since when, what a boot keeps) and `run.rs`
//! (the driver and its observers).
//!
//! What it must not do: read a wall clock inside a tick (wall time is only
//! measured around the link, for `tick_ns`), or hand the firmware anything
//! but sensor frames.
//!
//! Invariants: the same scenario and seed give the same records, bit for
//! bit, whatever the speed of the machine (but for the tick a board's log
//! line lands in, which a serial line's timing may shift by one); a world
//! of one runs as it did before populations; a link that fails mid-run
//! still leaves all four outputs, complete up to the last tick done, and
//! the run then returns the link's error.

mod perturbations;
mod power;
mod run;

use std::time::Instant;

use emergent_firmware::schema::BodySchema;
use emergent_twin::world::dock_outline::docked_pose;
use emergent_twin::world::{ActuatorCommand, GroundTruth, World};

use crate::body_adapter::{ACTUATORS, BodyAdapter, SENSORS};
use crate::error::RigError;
use crate::life::StartingLife;
use crate::link::serial::SerialStats;
use crate::link::{Introspection, Link, LinkError};
use crate::scenario::perturbation::Schedule;
use crate::scenario::{AfterBrownout, Perturbation, RescuePolicy, Scenario, scenario_stream_seed};
use crate::signals::{Event, EventKind, MemoryFigures, StationState, TickRecord, Truth};
use perturbations::{apply, describe};
use power::{Power, Rebirth};
pub use run::{
    Outputs, PopulationOutcome, RunOptions, RunOutcome, Watch, check, run, run_population,
};

/// Force on the robot's front shell above which a touch is a collision,
/// newtons: the default bumper switch's closing force, so a collision is
/// what a stock bumper would feel whatever the body's own switch is set
/// to. Collisions are ground truth ([`GroundTruth::bumper_force_n`] of the
/// tick's last substep), edge-detected: one event per touch.
pub const COLLISION_FORCE_N: f32 = 2.0;

/// What one tick did, as the observers get it.
#[derive(Clone, Copy, Debug)]
pub struct Tick<'a> {
    /// The tick as observed, ground truth included.
    pub record: &'a TickRecord,
    /// What happened during it (the start's boot with the first tick).
    pub events: &'a [Event],
    /// Wall time of the link's exchange, nanoseconds (0 while unpowered).
    pub tick_ns: u64,
    /// The organism's memory health, asked once a simulated second while
    /// powered, where the link can tell.
    pub memory: Option<MemoryFigures>,
}

/// How one robot's side of a lockstep ended.
#[derive(Clone, Debug)]
pub struct LockstepEnd {
    /// The organism's life as a blob; `None` if a link failed (the
    /// board's life is out of reach).
    pub life: Option<Vec<u8>>,
    /// The twin's state and every organism's life, hashed: equal runs have
    /// equal hashes (the same for every robot of a run).
    pub state_hash: u64,
    /// Non-finite sensor values the body adapter clamped.
    pub clamped_inputs: u64,
    /// How the serial line fared, if there is one.
    pub serial: Option<SerialStats>,
    /// Events no tick delivered: the board's last words and, after a link
    /// failure, what the failed tick had done.
    pub events: Vec<Event>,
}

/// One run's loop: the twin, and each robot's body and firmware link.
pub struct Lockstep<'a> {
    scenario: &'a Scenario,
    schema: BodySchema<SENSORS, ACTUATORS>,
    world: World,
    perturbations: Schedule,
    /// In the world's robot order; never empty.
    robots: Vec<Member<'a>>,
    /// The robots' ids, in the same order.
    ids: Vec<String>,
    /// The next tick's number.
    next_tick: u32,
    /// The last tick begun, for the boards' last words.
    last_tick: u32,
    /// Whether the events went out with a tick (and are cleared before the next).
    delivered: bool,
    /// Whether a link failed: no more ticks, and the lives are out of reach.
    link_failed: bool,
}

/// One robot's side of the loop: its firmware's link, its body, and what
/// the loop remembers of it from tick to tick.
struct Member<'a> {
    link: &'a mut dyn Link,
    adapter: BodyAdapter,
    power: Power,
    edges: Edges,
    events: Vec<Event>,
    /// The last tick's record, memory figures and exchange time.
    record: Option<TickRecord>,
    memory: Option<MemoryFigures>,
    tick_ns: u64,
}

impl<'a> Lockstep<'a> {
    /// Builds the twin and the bodies of `scenario`, configures each
    /// robot's firmware over its link (in the world's robot order) and,
    /// with a life, restores it. The boot is the first tick's event.
    ///
    /// # Errors
    /// A [`RigError`] if the scenario's body or world cannot be built, the
    /// links are not one per robot, a link refuses the configuration, or a
    /// life does not restore ([`RigError::Life`]).
    pub fn new(
        scenario: &'a Scenario,
        robots: Vec<(&'a mut dyn Link, Option<&StartingLife>)>,
    ) -> Result<Self, RigError> {
        let wiring = scenario.wiring::<SENSORS, ACTUATORS>()?;
        let world = World::new(
            scenario.world.clone(),
            scenario_stream_seed(scenario.run.seed, "twin"),
        )?;
        if robots.len() != world.robot_count() {
            return Err(RigError::Body(format!(
                "{}: the world holds {} robots but {} firmware links were given",
                scenario.origin,
                world.robot_count(),
                robots.len()
            )));
        }
        let ids: Vec<String> = world.robot_ids().map(String::from).collect();
        let mut members = Vec::with_capacity(robots.len());
        let mut schema = None;
        for (k, ((link, life), id)) in robots.into_iter().zip(&ids).enumerate() {
            let config = scenario.robot_config::<SENSORS, ACTUATORS>(k, id)?;
            let adapter = BodyAdapter::new(world.channels(), &config.schema, &wiring)?;
            let boot = link.configure(&config)?;
            let rebirth = match scenario.organism.after_brownout {
                AfterBrownout::Remembers => Rebirth::Resumes,
                AfterBrownout::ForgetsAll => Rebirth::Newborn(link.life_state()?),
                AfterBrownout::ForgetsLearned => Rebirth::Forgetting(Box::new(config.clone())),
            };
            if let Some(life) = life {
                link.restore_life(&life.blob)
                    .map_err(|source| RigError::Life {
                        path: life.path.clone(),
                        source,
                    })?;
            }
            let mut member = Member {
                link,
                adapter,
                power: Power::new(rebirth),
                edges: Edges::default(),
                events: Vec::new(),
                record: None,
                memory: None,
                tick_ns: 0,
            };
            member.event(
                0,
                EventKind::Boot {
                    restored: boot.restored || life.is_some(),
                },
            );
            member.board_logs(0);
            schema.get_or_insert(config.schema);
            members.push(member);
        }
        let Some(schema) = schema else {
            return Err(RigError::Body(format!(
                "{}: a world without robots",
                scenario.origin
            )));
        };
        Ok(Self {
            scenario,
            schema,
            world,
            perturbations: Schedule::new(&scenario.perturbations),
            robots: members,
            ids,
            next_tick: 0,
            last_tick: 0,
            delivered: false,
            link_failed: false,
        })
    }

    /// The body every robot's firmware was configured with.
    pub fn schema(&self) -> &BodySchema<SENSORS, ACTUATORS> {
        &self.schema
    }

    /// Advances one control tick and says what happened to each robot, in
    /// the world's robot order: every firmware is handed its frame of the
    /// same instant, then the shared world steps on.
    ///
    /// # Errors
    /// [`RigError::Link`] if a link failed: the lockstep is stopped (a
    /// further tick fails with [`LinkError::NotRunning`]), but every tick
    /// before stands and [`Lockstep::finish`] still ends the run. Any other
    /// error (the twin refused a perturbation, a rescue or an action) is
    /// the run's end.
    pub fn tick(&mut self) -> Result<Vec<Tick<'_>>, RigError> {
        if self.link_failed {
            return Err(RigError::Link(LinkError::NotRunning));
        }
        if self.delivered {
            for m in &mut self.robots {
                m.events.clear();
            }
            self.delivered = false;
        }
        let tick = self.next_tick;
        self.last_tick = tick;
        let sim_s = f64::from(tick) / f64::from(self.scenario.run.tick_hz);

        self.perturb(sim_s)?;
        let step = self.world.step(self.scenario.run.substeps_per_tick());
        for k in 0..self.robots.len() {
            let rail_on = if k == 0 {
                step.rail_on
            } else {
                self.world.ground_truth_of(k)?.rail_on
            };
            self.follow_rail(k, rail_on, sim_s)?;
        }
        for k in 0..self.robots.len() {
            self.rescue(k, sim_s)?;
        }
        for k in 0..self.robots.len() {
            self.exchange(k, tick, sim_s)?;
        }
        self.next_tick = tick.saturating_add(1);
        self.delivered = true;
        Ok(self
            .robots
            .iter()
            .filter_map(|m| {
                Some(Tick {
                    record: m.record.as_ref()?,
                    events: &m.events,
                    tick_ns: m.tick_ns,
                    memory: m.memory,
                })
            })
            .collect())
    }

    /// Ends the run: each organism's life (out of reach after a link
    /// failure), the run's state hash, and the events no tick delivered.
    ///
    /// # Errors
    /// [`RigError::Link`] if a working link does not give its life up.
    pub fn finish(mut self) -> Result<Vec<LockstepEnd>, RigError> {
        let lives = if self.link_failed {
            vec![None; self.robots.len()]
        } else {
            let mut lives = Vec::with_capacity(self.robots.len());
            for m in &mut self.robots {
                lives.push(Some(m.link.life_state()?));
            }
            lives
        };
        // A board's life is out of reach after a failure; the hash then
        // covers the twin alone.
        let state_hash = lives.iter().fold(self.world.state_hash(), |h, life| {
            fnv1a(h, life.as_deref().unwrap_or(&[]))
        });
        let tick = self.last_tick;
        let delivered = self.delivered;
        Ok(self
            .robots
            .into_iter()
            .zip(lives)
            .map(|(mut m, life)| {
                if delivered {
                    m.events.clear();
                }
                // The board's last words: after the final exchange, or the failed one.
                m.board_logs(tick);
                LockstepEnd {
                    life,
                    state_hash,
                    clamped_inputs: m.adapter.clamped_inputs(),
                    serial: m.link.serial_stats(),
                    events: m.events,
                }
            })
            .collect())
    }

    /// Marks the links failed and says so.
    fn link_failure(&mut self, e: LinkError) -> RigError {
        self.link_failed = true;
        RigError::Link(e)
    }

    /// The next tick's time, simulated seconds: where a perturbation added
    /// now takes effect.
    pub fn next_tick_s(&self) -> f64 {
        f64::from(self.next_tick) / f64::from(self.scenario.run.tick_hz)
    }

    /// Schedules `p` as if the scenario had it (last among those due at
    /// the same time); one at [`Lockstep::next_tick_s`] applies at the next
    /// tick's start, as a replay of the scenario written with it would.
    pub fn schedule(&mut self, p: Perturbation) {
        self.perturbations.add(p);
    }

    /// Applies the perturbations due by `sim_s`: to the world, logged for
    /// every robot, or to the robot one names (the first by default),
    /// logged for it.
    fn perturb(&mut self, sim_s: f64) -> Result<(), RigError> {
        while let Some(p) = self.perturbations.due(sim_s) {
            let k = match &p.robot {
                Some(id) => self.ids.iter().position(|i| i == id).ok_or_else(|| {
                    RigError::Body(format!(
                        "a perturbation names robot `{id}`, which is not in the world"
                    ))
                })?,
                None => 0,
            };
            apply(
                &mut self.world,
                k,
                &mut self.robots[k].adapter,
                &self.schema,
                &p.action,
            )?;
            let what = describe(&p.action);
            let tick = self.next_tick;
            let on_one = p.action.acts_on_a_robot();
            for (j, m) in self.robots.iter_mut().enumerate() {
                if !on_one || j == k {
                    m.event(tick, EventKind::Perturbation { what: what.clone() });
                }
            }
        }
        Ok(())
    }

    /// Follows robot `k`'s supply rail: a brownout cuts its firmware's
    /// power, a recovery boots it (a forgetful organism as a newborn).
    fn follow_rail(&mut self, k: usize, rail_on: bool, sim_s: f64) -> Result<(), RigError> {
        let tick = self.next_tick;
        let m = &mut self.robots[k];
        if m.power.powered && !rail_on {
            m.link.power_off();
            m.power.brownout(sim_s);
            m.event(tick, EventKind::Brownout);
        } else if !m.power.powered && rail_on {
            let booted = m.power.power_on(&mut *m.link);
            m.board_logs(tick);
            let boot = booted.map_err(|e| self.link_failure(e))?;
            let m = &mut self.robots[k];
            m.power.boot();
            m.event(
                tick,
                EventKind::Boot {
                    restored: boot.restored,
                },
            );
        }
        Ok(())
    }

    /// Lets the scenario's rescue policy help robot `k` once it has been
    /// dark long enough. A caretaker waits while another robot is on the
    /// pins.
    fn rescue(&mut self, k: usize, sim_s: f64) -> Result<(), RigError> {
        let Some(dark_s) = self.robots[k].power.dark_for_s(sim_s) else {
            return Ok(());
        };
        let how = match self.scenario.rescue {
            RescuePolicy::Caretaker { after_s } if dark_s >= after_s => {
                if self.dock_taken_by_another(k)? {
                    return Ok(());
                }
                let docked = docked_pose(&self.world.config().dock.pose);
                self.world.teleport_robot_of(k, docked)?;
                "caretaker put the robot on the dock"
            }
            RescuePolicy::BatterySwap { after_s } if dark_s >= after_s => {
                self.world.set_soc_of(k, 1.0)?;
                "battery swapped for a full one"
            }
            _ => return Ok(()),
        };
        let tick = self.next_tick;
        let m = &mut self.robots[k];
        m.power.rescued();
        m.event(tick, EventKind::Rescue { how: how.into() });
        Ok(())
    }

    /// Whether a robot other than `k` is on the pins.
    fn dock_taken_by_another(&self, k: usize) -> Result<bool, RigError> {
        for j in (0..self.robots.len()).filter(|&j| j != k) {
            if self.world.ground_truth_of(j)?.circuit_closed {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Reads robot `k`'s sensors and, if its firmware is powered, hands it
    /// the frame and its action to the twin; then records its tick.
    fn exchange(&mut self, k: usize, tick: u32, sim_s: f64) -> Result<(), RigError> {
        // Every tick, powered or not: reading advances the sensors' noise.
        let physical = self.world.sense_of(k)?;
        let m = &mut self.robots[k];
        let exchanged = if m.power.powered {
            m.adapter.present(physical);
            let frame = m.adapter.sample(self.next_tick);
            let started = Instant::now();
            let answered = m.link.tick(&frame);
            let tick_ns = started.elapsed().as_nanos() as u64;
            m.board_logs(self.next_tick);
            let answer = answered.map_err(|e| self.link_failure(e))?;
            let m = &mut self.robots[k];
            self.world
                .set_actuators_of(k, m.adapter.actuate(&answer.action))?;
            Exchange {
                sensors: frame.counts[..self.schema.sensors.len()].to_vec(),
                actions: answer.action.counts[..self.schema.actuators.len()].to_vec(),
                introspection: answer.introspection,
                tick_ns,
            }
        } else {
            self.world.set_actuators_of(k, ActuatorCommand::default())?;
            Exchange::default()
        };
        let truth = self.world.ground_truth_of(k)?;
        let m = &mut self.robots[k];
        m.edges.observe(&truth, tick, &mut m.events);
        let inside = exchanged.introspection.unwrap_or_default();
        m.record = Some(TickRecord {
            tick,
            sim_s,
            sensors: exchanged.sensors,
            actions: exchanged.actions,
            physiology: inside.physiology,
            drives: inside.drives,
            fuzz: inside.fuzz,
            truth: Truth {
                x_m: truth.pose.x_m,
                y_m: truth.pose.y_m,
                yaw_deg: truth.pose.yaw_deg,
                soc: truth.soc,
                contact: truth.circuit_closed,
                pin_compression_m: truth.pins.map(|p| p.compression_m),
                pin_force_n: truth.pins.map(|p| p.force_n),
                charge_current_a: truth.charge_current_a,
                battery_v: truth.battery_v,
                station_state: truth.station.unwrap_or(StationState::Idle),
                powered: m.power.powered,
                dock_distance_m: truth.dock_frame_position_m[0]
                    .hypot(truth.dock_frame_position_m[1]),
            },
        });
        m.tick_ns = exchanged.tick_ns;
        m.memory = if m.power.powered && tick.is_multiple_of(self.scenario.run.tick_hz) {
            m.link.memory_health().map(MemoryFigures::from)
        } else {
            None
        };
        Ok(())
    }
}

impl Member<'_> {
    /// An event of this robot at `tick`.
    fn event(&mut self, tick: u32, kind: EventKind) {
        self.events.push(Event { tick, kind });
    }

    /// Moves the lines the board logged since the last call into the
    /// events, at `tick`.
    fn board_logs(&mut self, tick: u32) {
        let logs = self.link.take_board_logs();
        self.events.extend(logs.into_iter().map(|log| Event {
            tick,
            kind: EventKind::BoardLog(log),
        }));
    }
}

/// What a tick's exchange with the firmware gave (nothing while unpowered).
#[derive(Default)]
struct Exchange {
    sensors: Vec<i16>,
    actions: Vec<i16>,
    introspection: Option<Introspection>,
    /// Wall time of the link's answer, nanoseconds.
    tick_ns: u64,
}

/// Dock contact and collision, remembered from the last tick so that each
/// change becomes one event.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Edges {
    contact: bool,
    colliding: bool,
}

impl Edges {
    /// Pushes the events of the changes from the last tick to `truth`.
    fn observe(&mut self, truth: &GroundTruth, tick: u32, events: &mut Vec<Event>) {
        let mut push = |kind| events.push(Event { tick, kind });
        match (self.contact, truth.circuit_closed) {
            (false, true) => push(EventKind::DockContact),
            (true, false) => push(EventKind::DockRelease),
            _ => {}
        }
        let colliding = truth.bumper_force_n > COLLISION_FORCE_N;
        if colliding && !self.colliding {
            push(EventKind::Collision);
        }
        self.contact = truth.circuit_closed;
        self.colliding = colliding;
    }
}

/// FNV-1a over bytes, to fold the organism's life into the run's hash.
fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(seed ^ 0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}
