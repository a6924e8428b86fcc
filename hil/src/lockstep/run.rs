//! A whole run: the driver that ticks a [`Lockstep`] over the scenario's
//! length, each robot's observers that see its every tick (telemetry,
//! summary, report, expectations), the population's, progress, and the
//! outputs.
//!
//! What it must not know: what happens inside a tick. Invariant: a link
//! that fails mid-run still leaves all four outputs, complete up to the
//! last tick done, and the run then returns the link's error.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Instant;

use emergent_firmware::schema::BodySchema;
use emergent_twin::world::{PlanarPose, World};

use super::{Lockstep, LockstepEnd, Tick};
use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::comparator::Controller;
use crate::error::RigError;
use crate::expectation::Checker;
use crate::life::StartingLife;
use crate::link::Link;
use crate::live::{Pace, Speed};
use crate::progress::{Progress, RunProgress};
use crate::record::scene::Scene;
use crate::record::telemetry::Mirror;
use crate::record::{
    self, ExpectationResult, PopulationBuilder, PopulationSummary, ReportBuilder, RunMeta, Summary,
    SummaryBuilder, TelemetryWriter,
};
use crate::scenario::Scenario;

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
    /// A life-state blob to start from and save back to; for a population,
    /// a folder holding one per robot, `<id>.bin`.
    pub life: Option<PathBuf>,
    /// How progress is shown.
    pub progress: Progress,
    /// Where the firmware runs, as the summary names it (`native`, `qemu` ...).
    pub backend: String,
    /// How the run can be watched while it goes.
    pub watch: Watch,
}

/// Watching a run as it goes: its pace, and the live view.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Watch {
    /// Simulated seconds per wall second; `None` as fast as it goes.
    pub speed: Option<Speed>,
    /// Serve the run over the Foxglove WebSocket protocol on this address.
    pub live: Option<SocketAddr>,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The summary as written to `summary.json`.
    pub summary: Summary,
    /// Whether every expectation passed.
    pub passed: bool,
}

/// The observers of a run: they see every tick and write the outputs.
struct Observers {
    telemetry: Option<TelemetryWriter>,
    report: ReportBuilder,
    summary: SummaryBuilder,
    checker: Checker,
}

impl Observers {
    /// The observers of the robot `robot`'s run.
    fn new(
        scenario: &Scenario,
        robot: &str,
        schema: &BodySchema<SENSORS, ACTUATORS>,
        options: &RunOptions,
        life: Option<&StartingLife>,
        mirror: Option<Box<dyn Mirror>>,
    ) -> Result<Self, RigError> {
        let run = &scenario.run;
        let telemetry = match options.outputs {
            Outputs::All => {
                let meta = RunMeta {
                    scenario_toml: scenario.source.clone(),
                    scenario_name: scenario.name.clone(),
                    seed: run.seed,
                    tick_hz: run.tick_hz,
                    physics_hz: run.physics_hz,
                    fingerprint: schema.fingerprint(),
                    sensor_names: schema.sensors.iter().map(|c| c.name.to_string()).collect(),
                    actuator_names: schema
                        .actuators
                        .iter()
                        .map(|c| c.name.to_string())
                        .collect(),
                    initial_life: life.map(|l| l.blob.clone()),
                };
                let others: Vec<String> = scenario
                    .world
                    .robot_ids()
                    .into_iter()
                    .filter(|id| id != robot)
                    .collect();
                Some(TelemetryWriter::create(
                    &options.out_dir.join("telemetry.mcap"),
                    &meta,
                    Scene::new(&scenario.world, &scenario.perturbations, run.tick_hz)
                        .with_others(&others),
                    mirror,
                )?)
            }
            Outputs::SummaryOnly => None,
        };
        let arena = &scenario.world.arena;
        Ok(Self {
            telemetry,
            report: ReportBuilder::new(),
            summary: SummaryBuilder::new(
                &scenario.name,
                run.seed,
                run.tick_hz,
                (f64::from(arena.size_x_m), f64::from(arena.size_y_m)),
            ),
            checker: Checker::new(
                &scenario
                    .expectations
                    .iter()
                    .filter(|e| e.checks(robot))
                    .cloned()
                    .collect::<Vec<_>>(),
                &scenario.signal_names(),
            ),
        })
    }

    /// Takes a perturbation added during the run into the recording.
    fn schedule(&mut self, p: &crate::scenario::Perturbation) {
        if let Some(telemetry) = &mut self.telemetry {
            telemetry.schedule(p.clone());
        }
    }

    /// One tick of this robot, with where the others are (in the world's
    /// order, this robot left out).
    fn observe(
        &mut self,
        tick: &Tick<'_>,
        others: impl Iterator<Item = PlanarPose>,
    ) -> Result<(), RigError> {
        if let Some(telemetry) = &mut self.telemetry {
            telemetry.place_others(others);
            telemetry.tick(tick.record)?;
            telemetry.events(tick.events)?;
            self.report.observe(tick.record, tick.events);
        }
        self.summary.observe(tick.record, tick.events, tick.tick_ns);
        if let Some(memory) = tick.memory {
            if let Some(telemetry) = &mut self.telemetry {
                telemetry.memory(tick.record.tick, tick.record.sim_s, &memory)?;
            }
            self.summary.observe_memory(memory);
        }
        self.checker.observe(tick.record, tick.events);
        Ok(())
    }

    /// The summary with its verdicts, and the outputs written.
    fn finish(
        self,
        scenario: &Scenario,
        options: &RunOptions,
        end: &LockstepEnd,
        wall_s: f64,
    ) -> Result<RunOutcome, RigError> {
        let Self {
            mut telemetry,
            report,
            summary,
            checker,
        } = self;
        if let Some(telemetry) = &mut telemetry {
            telemetry.events(&end.events)?;
        }
        let mut summary = summary.finish(wall_s, end.state_hash, end.clamped_inputs, Vec::new());
        summary.controller = scenario.run.controller.name().into();
        summary.backend = options.backend.clone();
        summary.serial = end.serial;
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
        Ok(RunOutcome { summary, passed })
    }
}

/// Everything a run of `scenario` would refuse before its first tick: its
/// body and wiring, the summary fields its expectations name, its world.
/// Returns the body.
///
/// # Errors
/// The first [`RigError`] a run would meet.
pub fn check(scenario: &Scenario) -> Result<BodySchema<SENSORS, ACTUATORS>, RigError> {
    let config = scenario.config::<SENSORS, ACTUATORS>()?;
    scenario.wiring::<SENSORS, ACTUATORS>()?;
    check_summary_fields(scenario)?;
    World::new(scenario.world.clone(), 0)?;
    Ok(config.schema)
}

/// Refuses `summary.<field>` expectations naming no summary field before a
/// long run, rather than failing them at its end.
fn check_summary_fields(scenario: &Scenario) -> Result<(), RigError> {
    for field in scenario.summary_fields() {
        if !Summary::FIELDS.contains(&field) {
            return Err(RigError::Body(format!(
                "{}: an expectation compares `summary.{field}`, which summary.json does not have; fields: {}",
                scenario.origin,
                Summary::FIELDS.join(", ")
            )));
        }
    }
    Ok(())
}

/// What a run of a world's robots produced.
#[derive(Clone, Debug)]
pub struct PopulationOutcome {
    /// Each robot's id and outcome, in the world's order.
    pub robots: Vec<(String, RunOutcome)>,
    /// What they did together, for a world that places its robots
    /// (`[[world.robots]]`); `None` for the world of one.
    pub population: Option<PopulationSummary>,
}

impl PopulationOutcome {
    /// Whether every robot passed every expectation.
    pub fn passed(&self) -> bool {
        self.robots.iter().all(|(_, o)| o.passed)
    }
}

/// Runs `scenario`, a world of one robot, over `link` and writes the
/// outputs into `options.out_dir`.
///
/// # Errors
/// A [`RigError`] if the scenario places robots (see [`run_population`]),
/// the run cannot start, an output cannot be written, or the link fails
/// (then after writing every output up to the last tick).
pub fn run(
    scenario: &Scenario,
    link: &mut dyn Link,
    options: &RunOptions,
) -> Result<RunOutcome, RigError> {
    if scenario.world.places_robots() {
        return Err(RigError::Body(format!(
            "{}: the scenario places robots ([[world.robots]] or world.population); run it as a population",
            scenario.origin
        )));
    }
    let mut outcome = run_population(scenario, vec![link], options)?;
    Ok(outcome.robots.remove(0).1)
}

/// Runs `scenario` with one firmware link per robot, in the world's robot
/// order, and writes the outputs: the world of one into `options.out_dir`;
/// a world that places its robots into one folder per robot id there, with
/// `population.json` beside them. For a population, `options.life` names
/// a folder of lives, `<id>.bin` each (a missing one starts newborn).
///
/// # Errors
/// As [`run`].
pub fn run_population<'a>(
    scenario: &'a Scenario,
    links: Vec<&'a mut dyn Link>,
    options: &RunOptions,
) -> Result<PopulationOutcome, RigError> {
    check_summary_fields(scenario)?;
    let placed = scenario.world.places_robots();
    let ids = scenario.world.robot_ids();
    // A population's `life` is a folder of one life per robot, `<id>.bin`.
    let life_paths: Vec<Option<PathBuf>> = match &options.life {
        Some(dir) if placed => ids
            .iter()
            .map(|id| Some(dir.join(format!("{id}.bin"))))
            .collect(),
        life => vec![life.clone(); ids.len()],
    };
    // A comparator keeps no organism life: its file is its own.
    let organism = scenario.run.controller == Controller::Organism;
    let mut lives = Vec::with_capacity(life_paths.len());
    for path in &life_paths {
        lives.push(match path {
            Some(path) => StartingLife::read(path)?
                .map(|l| {
                    if organism {
                        l.on_new_battery(&scenario.config::<SENSORS, ACTUATORS>()?)
                    } else {
                        Ok(l)
                    }
                })
                .transpose()?,
            None => None,
        });
    }
    let robots = links
        .into_iter()
        .zip(lives.iter().map(Option::as_ref))
        .collect();
    let mut lockstep = Lockstep::new(scenario, robots)?;
    // Each robot's options: its own folder of outputs.
    let per_robot: Vec<RunOptions> = if placed {
        ids.iter()
            .map(|id| RunOptions {
                out_dir: options.out_dir.join(id),
                ..options.clone()
            })
            .collect()
    } else {
        vec![options.clone()]
    };
    for o in &per_robot {
        std::fs::create_dir_all(&o.out_dir).map_err(|e| RigError::Output {
            path: o.out_dir.clone(),
            source: e,
        })?;
    }
    let mut served = (options.watch.live)
        .map(|addr| crate::live::serve(scenario, addr))
        .transpose()?;
    let mut mirror = served.as_mut().and_then(|s| s.mirror.take());
    let mut observers = Vec::with_capacity(per_robot.len());
    for ((options, id), life) in per_robot.iter().zip(&ids).zip(&lives) {
        observers.push(Observers::new(
            scenario,
            id,
            lockstep.schema(),
            options,
            life.as_ref(),
            mirror.take(),
        )?);
    }
    let mut population = placed.then(|| {
        PopulationBuilder::new(
            ids.len(),
            f64::from(scenario.world.robot.chassis_radius_m),
            scenario.run.tick_hz,
        )
    });

    let total_ticks = (scenario.run.duration_s * f64::from(scenario.run.tick_hz)).round() as u64;
    let mut progress = RunProgress::start(&options.progress, total_ticks);
    let wall = Instant::now();
    let speed = match (options.watch.speed, &served) {
        (Some(speed), _) => speed,
        // Someone is watching: real time, unless asked otherwise.
        (None, Some(_)) => Speed::Times(1.0),
        (None, None) => Speed::Max,
    };
    let mut pace = Pace::new(speed, scenario.run.tick_hz);
    // A link that fails mid-run ends the loop; the ticks done are still
    // recorded in full before the error is returned.
    let mut link_failure = None;
    for tick in 0..total_ticks {
        let tick = u32::try_from(tick).unwrap_or(u32::MAX);
        if let Some(session) = served.as_mut().map(|s| &mut s.session) {
            let held = session.before_tick(lockstep.next_tick_s());
            for p in held.taken {
                for observer in &mut observers {
                    observer.schedule(&p);
                }
                lockstep.schedule(p);
            }
            if held.was_paused {
                pace.restart(tick);
            }
        }
        pace.wait(tick);
        match lockstep.tick() {
            Ok(ticks) => {
                for (k, (observer, tick)) in observers.iter_mut().zip(&ticks).enumerate() {
                    let others = ticks
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != k)
                        .map(|(_, t)| {
                            let truth = &t.record.truth;
                            PlanarPose::new(truth.x_m, truth.y_m, truth.yaw_deg)
                        });
                    observer.observe(tick, others)?;
                }
                if let Some(population) = &mut population {
                    population.observe(ticks.iter().map(|t| (t.record, t.events)));
                }
                if let Some(first) = ticks.first() {
                    progress.observe(first.record, first.events);
                }
            }
            Err(RigError::Link(e)) => {
                link_failure = Some(e);
                break;
            }
            Err(e) => return Err(e),
        }
    }
    progress.finish();

    let ends = lockstep.finish()?;
    for (path, end) in life_paths.iter().zip(&ends) {
        let (Some(path), Some(blob)) = (path, &end.life) else {
            continue;
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| RigError::Output {
                path: dir.to_path_buf(),
                source: e,
            })?;
        }
        crate::atomic_file::write(path, blob).map_err(|e| RigError::Output {
            path: path.clone(),
            source: e,
        })?;
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let mut outcomes = Vec::with_capacity(ids.len());
    for (((observer, end), options), id) in
        observers.into_iter().zip(&ends).zip(&per_robot).zip(ids)
    {
        outcomes.push((id, observer.finish(scenario, options, end, wall_s)?));
    }
    let population = match population {
        Some(population) => {
            let lines: Vec<(&str, &Summary)> = outcomes
                .iter()
                .map(|(id, o)| (id.as_str(), &o.summary))
                .collect();
            let summary = population.finish(&lines);
            summary.write(&options.out_dir.join("population.json"))?;
            Some(summary)
        }
        None => None,
    };
    if let Some(served) = &served {
        served.session.write(&options.out_dir)?;
    }
    match link_failure {
        Some(e) => Err(RigError::Link(e)),
        None => Ok(PopulationOutcome {
            robots: outcomes,
            population,
        }),
    }
}
