//! The lockstep loop: one control tick at a time, in virtual time.
//!
//! Each tick: scheduled perturbations apply; the twin steps
//! `physics_hz / tick_hz` substeps; brownouts cut the firmware's power and
//! recoveries boot it (restoring its flash snapshot); a powered firmware is
//! handed the sensor frame its own drivers read from the virtual
//! peripherals, and its action goes back through its motor and LED drivers
//! into the twin; observers (telemetry, summary, report, expectations) get
//! the tick's record with ground truth. What the board logged goes into
//! the events of the tick it arrived in (after the configure, a boot or the
//! tick's exchange).
//!
//! What it must not do: read a wall clock inside the loop (wall time is only
//! measured around the link, for `tick_ns`), or hand the firmware anything
//! but sensor frames.
//!
//! Invariants: the same scenario and seed give the same records, bit for
//! bit, whatever the speed of the machine (but for the tick a board's log
//! line lands in, which a serial line's timing may shift by one); a link
//! that fails mid-run still leaves all four outputs, complete up to the
//! last tick done, and the run then returns the link's error.

use std::path::PathBuf;
use std::time::Instant;

use emergent_firmware::schema::BodySchema;
use emergent_twin::world::{ActuatorCommand, PlanarPose, StationPhase, World};

use crate::body_adapter::{ACTUATORS, BodyAdapter, SENSORS};
use crate::error::RigError;
use crate::expectation::Checker;
use crate::link::{Boot, Link, LinkError, TickAnswer};
use crate::record::{
    self, ExpectationResult, ReportBuilder, RunMeta, Summary, SummaryBuilder, TelemetryWriter,
};
use crate::scenario::{PerturbationAction, RescuePolicy, Scenario, derive_seed};
use crate::signals::{Event, EventKind, StationState, TickRecord, Truth};

/// Which files a run writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outputs {
    /// `summary.json`, `telemetry.mcap`, `report.html` and `junit.xml`.
    All,
    /// `summary.json` alone: what a sweep of many runs keeps (a two-hour
    /// recording is tens of megabytes).
    SummaryOnly,
}

/// How a run is carried out and where it goes.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Directory for the outputs.
    pub out_dir: PathBuf,
    /// Which outputs.
    pub outputs: Outputs,
    /// A life-state blob to start from and save back to.
    pub life: Option<PathBuf>,
    /// How progress is shown.
    pub progress: Progress,
    /// Where the firmware runs, as the summary names it (`native`, `qemu` ...).
    pub backend: String,
}

/// How a run shows its progress.
#[derive(Clone, Debug)]
pub enum Progress {
    /// Not at all.
    Hidden,
    /// Its own bar on the terminal, with the run's clock and charge.
    Terminal,
    /// Ticks added to a bar shared by many runs (a sweep's).
    Shared(indicatif::ProgressBar),
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The summary as written to `summary.json`.
    pub summary: Summary,
    /// Whether every expectation passed.
    pub passed: bool,
}

/// The pose a caretaker leaves the robot in: seated in the dock, facing in.
fn docked_pose(world: &World) -> PlanarPose {
    let d = world.config().dock.pose;
    PlanarPose::new(d.x_m, d.y_m, d.yaw_deg + 180.0)
}

fn station_state(phase: StationPhase) -> StationState {
    match phase {
        StationPhase::Idle | StationPhase::Unpowered => StationState::Idle,
        StationPhase::Charging => StationState::Charging,
        StationPhase::Full => StationState::Full,
        StationPhase::Fault => StationState::Fault,
    }
}

/// FNV-1a over bytes, to fold the organism's life into the run's hash.
fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(seed ^ 0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Runs `scenario` over `link` and writes the outputs.
pub fn run(
    scenario: &Scenario,
    link: &mut dyn Link,
    options: &RunOptions,
) -> Result<RunOutcome, RigError> {
    let run = &scenario.run;
    let config = scenario.config::<SENSORS, ACTUATORS>()?;
    let names = scenario.signal_names();
    let wiring = scenario.wiring::<SENSORS, ACTUATORS>()?;
    let mut world = World::new(scenario.world.clone(), derive_seed(run.seed, "twin"))?;
    let mut adapter = BodyAdapter::new(world.channels(), &config.schema, &wiring)?;
    let bumper = world.channels().iter().position(|c| c.name == "bumper");

    std::fs::create_dir_all(&options.out_dir).map_err(|e| RigError::Output {
        path: options.out_dir.clone(),
        source: e,
    })?;
    let initial_life = match options.life.as_deref().filter(|p| p.exists()) {
        Some(path) => Some(std::fs::read(path).map_err(|e| RigError::Input {
            path: path.to_path_buf(),
            source: e,
        })?),
        None => None,
    };
    let meta = RunMeta {
        scenario_toml: scenario.source.clone(),
        scenario_name: scenario.name.clone(),
        seed: run.seed,
        tick_hz: run.tick_hz,
        physics_hz: run.physics_hz,
        fingerprint: config.schema.fingerprint(),
        sensor_names: config
            .schema
            .sensors
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        actuator_names: config
            .schema
            .actuators
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        initial_life: initial_life.clone(),
    };
    let full = options.outputs == Outputs::All;
    let mut telemetry = if full {
        Some(TelemetryWriter::create(
            &options.out_dir.join("telemetry.mcap"),
            &meta,
        )?)
    } else {
        None
    };
    let arena = &scenario.world.arena;
    let mut summary = SummaryBuilder::new(
        &scenario.name,
        run.seed,
        run.tick_hz,
        (f64::from(arena.size_x_m), f64::from(arena.size_y_m)),
    );
    let mut report = ReportBuilder::new();
    let mut checker = Checker::new(&scenario.expectations, &names);

    let boot = link.configure(&config)?;
    // What a forgetful organism is reborn as after each brownout.
    let newborn = if scenario.organism.forget_at_brownout {
        Some(link.life_state()?)
    } else {
        None
    };
    if let (Some(blob), Some(path)) = (&initial_life, &options.life) {
        link.restore_life(blob).map_err(|e| RigError::Life {
            path: path.clone(),
            source: e,
        })?;
    }
    let mut events = vec![Event {
        tick: 0,
        kind: EventKind::Boot {
            restored: boot.restored || initial_life.is_some(),
        },
    }];
    board_logs(link, 0, &mut events);

    let substeps = run.physics_hz / run.tick_hz;
    let total_ticks = (run.duration_s * f64::from(run.tick_hz)).round() as u64;
    let (progress, own_bar) = match &options.progress {
        Progress::Hidden => (crate::cli::progress::bar(false, total_ticks), true),
        Progress::Terminal => (crate::cli::progress::bar(true, total_ticks), true),
        Progress::Shared(bar) => (bar.clone(), false),
    };
    let mut ticks_shown = 0;
    let mut powered = true;
    let mut dark_since: Option<f64> = None;
    let mut next_perturbation = 0;
    let mut was_contact = false;
    let mut was_bumped = false;
    let mut contacts = 0u32;
    let wall = Instant::now();
    // A link that fails mid-run ends the loop; the ticks done are still
    // recorded in full before the error is returned.
    let mut link_failure: Option<LinkError> = None;
    let mut last_tick = 0;

    for tick in 0..total_ticks {
        let tick32 = tick as u32;
        last_tick = tick32;
        let sim_s = tick as f64 / f64::from(run.tick_hz);

        while let Some(p) = scenario
            .perturbations
            .get(next_perturbation)
            .filter(|p| p.at_s <= sim_s)
        {
            apply(&mut world, &mut adapter, &config.schema, &p.action)?;
            events.push(Event {
                tick: tick32,
                kind: EventKind::Perturbation {
                    what: describe(&p.action),
                },
            });
            next_perturbation += 1;
        }

        let step = world.step(substeps);
        if powered && !step.rail_on {
            link.power_off();
            powered = false;
            dark_since = Some(sim_s);
            events.push(Event {
                tick: tick32,
                kind: EventKind::Brownout,
            });
        } else if !powered && step.rail_on {
            let booted = link.power_on().and_then(|boot| match &newborn {
                Some(blob) => link.restore_life(blob).map(|()| Boot {
                    restored: false,
                    ..boot
                }),
                None => Ok(boot),
            });
            board_logs(link, tick32, &mut events);
            let boot = match booted {
                Ok(boot) => boot,
                Err(e) => {
                    link_failure = Some(e);
                    break;
                }
            };
            powered = true;
            dark_since = None;
            events.push(Event {
                tick: tick32,
                kind: EventKind::Boot {
                    restored: boot.restored,
                },
            });
        }
        if let (Some(since), false) = (dark_since, powered) {
            let rescue = match scenario.rescue {
                RescuePolicy::Caretaker { after_s } if sim_s - since >= after_s => {
                    world.teleport_robot(docked_pose(&world))?;
                    Some("caretaker put the robot on the dock")
                }
                RescuePolicy::BatterySwap { after_s } if sim_s - since >= after_s => {
                    world.set_soc(1.0)?;
                    Some("battery swapped for a full one")
                }
                _ => None,
            };
            if let Some(how) = rescue {
                dark_since = None;
                events.push(Event {
                    tick: tick32,
                    kind: EventKind::Rescue { how: how.into() },
                });
            }
        }

        let physical = world.sense().clone();
        let mut sensors = Vec::new();
        let mut actions = Vec::new();
        let mut answer: Option<TickAnswer> = None;
        let mut tick_ns = 0;
        if powered {
            adapter.present(&physical);
            let frame = adapter.sample(tick32);
            let started = Instant::now();
            let answered = link.tick(&frame);
            tick_ns = started.elapsed().as_nanos() as u64;
            board_logs(link, tick32, &mut events);
            let a = match answered {
                Ok(a) => a,
                Err(e) => {
                    link_failure = Some(e);
                    break;
                }
            };
            world.set_actuators(adapter.actuate(&a.action))?;
            sensors = frame.counts[..config.schema.sensors.len()].to_vec();
            actions = a.action.counts[..config.schema.actuators.len()].to_vec();
            answer = Some(a);
        } else {
            world.set_actuators(ActuatorCommand::default())?;
        }

        let truth = world.ground_truth();
        if truth.circuit_closed && !was_contact {
            contacts += 1;
            events.push(Event {
                tick: tick32,
                kind: EventKind::DockContact,
            });
        } else if !truth.circuit_closed && was_contact {
            events.push(Event {
                tick: tick32,
                kind: EventKind::DockRelease,
            });
        }
        was_contact = truth.circuit_closed;
        let bumped = bumper
            .and_then(|i| physical.values.get(i))
            .is_some_and(|v| *v > 0.5);
        if bumped && !was_bumped {
            events.push(Event {
                tick: tick32,
                kind: EventKind::Collision,
            });
        }
        was_bumped = bumped;

        let inside = answer.and_then(|a| a.introspection).unwrap_or_default();
        let record = TickRecord {
            tick: tick32,
            sim_s,
            sensors,
            actions,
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
                station_state: station_state(truth.station),
                powered,
                dock_distance_m: truth.dock_frame_position_m[0].hypot(truth.dock_frame_position_m[1]),
            },
        };
        if powered && tick % u64::from(run.tick_hz) == 0 {
            if let Some(health) = link.memory_health() {
                let figures = crate::signals::MemoryFigures::from(health);
                summary.observe_memory(figures);
                if let Some(telemetry) = &mut telemetry {
                    telemetry.memory(tick32, sim_s, &figures)?;
                }
            }
        }
        if let Some(telemetry) = &mut telemetry {
            telemetry.tick(&record)?;
            telemetry.events(&events)?;
            report.observe(&record, &events);
        }
        summary.observe(&record, &events, tick_ns);
        checker.observe(&record, &events);
        events.clear();

        if tick % 20 == 0 {
            if own_bar {
                progress.set_position(tick);
                progress.set_message(format!(
                    "sim {} soc {:.2} contacts {contacts}",
                    crate::cli::progress::clock(sim_s),
                    truth.soc
                ));
            } else {
                progress.inc(tick - ticks_shown);
                ticks_shown = tick;
            }
        }
    }
    if own_bar {
        progress.finish_and_clear();
    } else {
        progress.inc(total_ticks - ticks_shown);
    }

    let blob = match &link_failure {
        None => link.life_state()?,
        // The board's life is out of reach; the hash covers the twin alone.
        Some(_) => Vec::new(),
    };
    // The board's last words: after the final exchange, or the failed one.
    board_logs(link, last_tick, &mut events);
    if let Some(telemetry) = &mut telemetry {
        telemetry.events(&events)?;
    }
    if let (Some(path), None) = (&options.life, &link_failure) {
        std::fs::write(path, &blob).map_err(|e| RigError::Output {
            path: path.clone(),
            source: e,
        })?;
    }
    let state_hash = fnv1a(world.state_hash(), &blob);
    let wall_s = wall.elapsed().as_secs_f64();
    let mut summary = summary.finish(wall_s, state_hash, adapter.clamped_inputs(), Vec::new());
    summary.controller = run.controller.name().into();
    summary.backend = options.backend.clone();
    summary.serial = link.serial_stats();
    let verdicts = checker.finish(&|field| summary.field(field));
    let passed = verdicts.iter().all(|v| v.passed);
    summary.expectations = verdicts
        .into_iter()
        .map(|v| ExpectationResult {
            name: v.name,
            passed: v.passed,
            detail: v.detail,
        })
        .collect();

    summary.write(&options.out_dir.join("summary.json"))?;
    if let Some(telemetry) = telemetry {
        telemetry.finish()?;
        report.finish(
            &summary,
            &scenario.world,
            &options.out_dir.join("report.html"),
        )?;
        record::write_junit(&summary, &options.out_dir.join("junit.xml"))?;
    }
    if let Some(e) = link_failure {
        return Err(RigError::Link(e));
    }
    Ok(RunOutcome { summary, passed })
}

/// Moves the lines the board logged since the last call into `events`.
fn board_logs(link: &mut dyn Link, tick: u32, events: &mut Vec<Event>) {
    events.extend(link.take_board_logs().into_iter().map(|log| Event {
        tick,
        kind: EventKind::BoardLog(log),
    }));
}

/// Applies one perturbation to the world or the body adapter.
fn apply(
    world: &mut World,
    adapter: &mut BodyAdapter,
    schema: &BodySchema<SENSORS, ACTUATORS>,
    action: &PerturbationAction,
) -> Result<(), RigError> {
    match action {
        PerturbationAction::MoveRobot { x_m, y_m, yaw_deg } => {
            world.teleport_robot(PlanarPose::new(*x_m, *y_m, *yaw_deg))?
        }
        PerturbationAction::SetSoc { soc } => world.set_soc(*soc)?,
        PerturbationAction::BlockDock { blocked } => world.block_dock(*blocked),
        PerturbationAction::SwitchLight { id, on } => world.set_light(id, *on)?,
        PerturbationAction::MaskChannel { channel, masked } => {
            let index = schema
                .sensors
                .iter()
                .position(|c| c.name == channel.as_str());
            let index = index
                .ok_or_else(|| RigError::Body(format!("no sensor channel `{channel}` to mask")))?;
            adapter.set_masked(index, *masked);
        }
        PerturbationAction::AddObstacle(o) => world.add_obstacle(o.clone())?,
        PerturbationAction::MoveObstacle {
            id,
            x_m,
            y_m,
            yaw_deg,
        } => world.move_obstacle(id, PlanarPose::new(*x_m, *y_m, *yaw_deg))?,
        PerturbationAction::RemoveObstacle { id } => world.remove_obstacle(id)?,
        PerturbationAction::StationPower { on } => world.set_station_power(*on),
    }
    Ok(())
}

/// A perturbation in words, for the event log.
fn describe(action: &PerturbationAction) -> String {
    match action {
        PerturbationAction::MoveRobot { x_m, y_m, yaw_deg } => {
            format!("robot moved to ({x_m}, {y_m}) at {yaw_deg}°")
        }
        PerturbationAction::SetSoc { soc } => format!("state of charge set to {soc}"),
        PerturbationAction::BlockDock { blocked } => {
            format!("dock {}", if *blocked { "blocked" } else { "cleared" })
        }
        PerturbationAction::SwitchLight { id, on } => {
            format!("light `{id}` {}", if *on { "on" } else { "off" })
        }
        PerturbationAction::MaskChannel { channel, masked } => format!(
            "channel `{channel}` {}",
            if *masked { "masked" } else { "restored" }
        ),
        PerturbationAction::AddObstacle(o) => format!("obstacle `{}` added", o.id),
        PerturbationAction::MoveObstacle { id, .. } => format!("obstacle `{id}` moved"),
        PerturbationAction::RemoveObstacle { id } => format!("obstacle `{id}` removed"),
        PerturbationAction::StationPower { on } => {
            format!("station power {}", if *on { "on" } else { "off" })
        }
    }
}
