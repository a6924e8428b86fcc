//! Running a sweep: the shard's runs that have no row yet, in parallel on
//! local cores, one row file each.
//!
//! Each worker takes the next run from a shared counter; a run sees only
//! its own scenario (its seed included), so which worker, in which order,
//! with how many others, never shows in its row.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use emergent_firmware::organism::Learned;
use indicatif::ProgressBar;

use super::SweepError;
use super::file::{History, Homing, SweepFile};
use super::plan::{self, PlannedRun, Shard};
use super::row::{HomingTrials, Outcome, Row};
use crate::backend::native_link;
use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::comparator::Controller;
use crate::error::RigError;
use crate::life::StartingLife;
use crate::link::Link;
use crate::lockstep::{self, Outputs, RunOptions, Watch};
use crate::progress::Progress;
use crate::record::{Summary, read_recording};
use crate::scenario::Scenario;
use crate::scenario::seed::scenario_stream_seed;

/// How a sweep runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The sweep's folder: `rows/` and the runs' working folders.
    pub out_dir: PathBuf,
    /// Runs at once.
    pub jobs: usize,
    /// Which part of the sweep.
    pub shard: Shard,
    /// Show a progress bar on the terminal.
    pub progress: bool,
    /// The build doing the runs, recorded in each row it writes.
    pub build: String,
}

/// What a sweep did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SweepOutcome {
    /// Runs in the shard.
    pub planned: usize,
    /// Runs skipped because their row was already there.
    pub skipped: usize,
    /// Of those, the rows another build wrote ([`Row::count_by_build`]).
    pub other_builds: Vec<(String, usize)>,
    /// Runs done again because their row was of another scenario.
    pub stale: usize,
    /// Runs done now that finished.
    pub finished: usize,
    /// Runs done now that failed, with their ids.
    pub failed: Vec<String>,
}

/// The rows another build wrote, as a clause after "N already done": a
/// reused row is the same scenario, but its build may not have been the
/// same organism, so the sweep says whose rows it trusts.
pub fn other_builds_note(builds: &[(String, usize)]) -> String {
    let list: Vec<String> = builds.iter().map(|(b, n)| format!("{n} by {b}")).collect();
    if list.is_empty() {
        String::new()
    } else {
        format!(" ({})", list.join(", "))
    }
}

/// A run to do, its scenario checked or the reason it cannot run.
struct Job<'a> {
    run: &'a PlannedRun,
    scenario: Result<Scenario, String>,
}

/// Runs the shard of `sweep` that has no row under `options.out_dir` yet.
///
/// # Errors
///
/// A [`SweepError`] if the base scenario cannot be read or the overrides
/// cannot be placed, or a row cannot be written. A run that fails is a
/// failed row, not an error.
pub fn sweep(sweep: &SweepFile, options: &SweepOptions) -> Result<SweepOutcome, SweepError> {
    let base =
        crate::input_file::read_text(&sweep.scenario).map_err(|source| SweepError::Read {
            path: sweep.scenario.clone(),
            source,
        })?;
    let runs = plan::plan(sweep, &base)?;
    let mine: Vec<&PlannedRun> = runs
        .iter()
        .filter(|r| options.shard.takes(r.index))
        .collect();
    let (mut skipped, mut stale) = (0, 0);
    let mut of_other_builds = Vec::new();
    let mut jobs = Vec::new();
    for run in &mine {
        // A damaged row counts as missing, and a row of another scenario
        // (the sweep file changed) as stale: the run is done again.
        match Row::read(&Row::path(&options.out_dir, &run.id)) {
            Ok(mut row) if row.scenario == run.scenario_toml => {
                // A row brought over from another sweep file takes this
                // plan's place, so the table keeps this sweep's order.
                if row.index != run.index {
                    row.index = run.index;
                    row.write(&options.out_dir)?;
                }
                skipped += 1;
                if row.build.as_deref() != Some(options.build.as_str()) {
                    of_other_builds.push(row);
                }
                continue;
            }
            Ok(_) => stale += 1,
            Err(_) => {}
        }
        let origin = format!("{} [{}]", sweep.scenario.display(), run.id);
        let scenario = Scenario::parse(&run.scenario_toml, &origin).map_err(|e| chain(&e));
        jobs.push(Job { run, scenario });
    }
    let other_builds = Row::count_by_build(&of_other_builds);
    let total_ticks: u64 = jobs
        .iter()
        .filter_map(|j| j.scenario.as_ref().ok())
        .map(|s| run_ticks(s, sweep))
        .sum();
    let bar = crate::progress::bar(options.progress, total_ticks);
    say(
        &bar,
        format!(
            "sweep {}: {} runs in shard {}/{}, {skipped} already done{}, {} to do ({stale} stale: their scenario changed) on {} jobs",
            sweep.name,
            mine.len(),
            options.shard.index,
            options.shard.count,
            other_builds_note(&other_builds),
            jobs.len(),
            options.jobs.max(1)
        ),
    );

    let next = AtomicUsize::new(0);
    let failed = Mutex::new(Vec::new());
    let finished = AtomicUsize::new(0);
    let write_error = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..options.jobs.max(1).min(jobs.len().max(1)) {
            scope.spawn(|| {
                while let Some(job) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let outcome = match &job.scenario {
                        Ok(scenario) => {
                            let dir = options.out_dir.join("runs").join(&job.run.id);
                            run_guarded(scenario, sweep, &dir, &bar)
                        }
                        Err(e) => Outcome::Failed {
                            error: format!("invalid scenario: {e}"),
                        },
                    };
                    if let Outcome::Failed { error } = &outcome {
                        say(&bar, format!("failed {}: {error}", job.run.id));
                        if let Ok(mut f) = failed.lock() {
                            f.push(job.run.id.clone());
                        }
                    } else {
                        finished.fetch_add(1, Ordering::Relaxed);
                    }
                    if let Err(e) =
                        Row::new(job.run, &options.build, outcome).write(&options.out_dir)
                        && let Ok(mut slot) = write_error.lock()
                    {
                        slot.get_or_insert(e);
                    }
                    let failures = failed.lock().map_or(0, |f| f.len());
                    bar.set_message(format!(
                        "{}/{} runs, {failures} failed",
                        finished.load(Ordering::Relaxed) + failures,
                        jobs.len()
                    ));
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut failed = failed.into_inner().unwrap_or_default();
    failed.sort();
    Ok(SweepOutcome {
        planned: mine.len(),
        skipped,
        other_builds,
        stale,
        finished: finished.into_inner(),
        failed,
    })
}

/// A line above the bar, or on stderr when the bar is hidden (which would
/// swallow it).
fn say(bar: &ProgressBar, text: String) {
    if bar.is_hidden() {
        eprintln!("{text}");
    } else {
        bar.println(text);
    }
}

/// Ticks a run takes, its probe and homing trials included.
fn run_ticks(scenario: &Scenario, sweep: &SweepFile) -> u64 {
    let hz = f64::from(scenario.run.tick_hz);
    let probe_s = sweep.history.as_ref().map_or(0.0, |h| h.probe_s);
    let homing_s = sweep
        .homing
        .as_ref()
        .map_or(0.0, |h| 2.0 * h.trial_s * h.starts.len() as f64);
    ((scenario.run.duration_s + probe_s + homing_s) * hz).round() as u64
}

/// An error and its causes on one line.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

/// One run, its probe and its homing trials; an error or a panic becomes
/// a failed outcome.
fn run_guarded(scenario: &Scenario, sweep: &SweepFile, dir: &Path, bar: &ProgressBar) -> Outcome {
    let result = std::panic::catch_unwind(AssertUnwindSafe(|| {
        run_with_after_life(scenario, sweep, dir, bar)
    }));
    match result {
        Ok(Ok(outcome)) => outcome,
        Ok(Err(e)) => Outcome::Failed { error: chain(&e) },
        Err(panic) => Outcome::Failed {
            error: format!(
                "the run panicked: {}",
                panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("(no message)")
            ),
        },
    }
}

fn run_with_after_life(
    scenario: &Scenario,
    sweep: &SweepFile,
    dir: &Path,
    bar: &ProgressBar,
) -> Result<Outcome, RigError> {
    // A leftover of an interrupted attempt must not become this run's past.
    let _ = std::fs::remove_dir_all(dir);
    let life = dir.join("life.bin");
    let keep_life = sweep.history.is_some() || sweep.homing.is_some();
    if keep_life && scenario.world.places_robots() {
        return Err(RigError::Body(format!(
            "{}: the history probe and the homing trials follow one robot's life, and this world places several",
            scenario.origin
        )));
    }
    let robots = scenario.world.robot_ids().len();
    let mut links = (0..robots)
        .map(|_| native_link(scenario))
        .collect::<Result<Vec<_>, _>>()?;
    let mut outcome = lockstep::run_population(
        scenario,
        links
            .iter_mut()
            .map(|l| &mut **l as &mut dyn Link)
            .collect(),
        &RunOptions {
            out_dir: dir.to_path_buf(),
            outputs: Outputs::SummaryOnly,
            life: keep_life.then(|| life.clone()),
            progress: Progress::Shared(bar.clone()),
            backend: "native".into(),
            watch: Watch::default(),
        },
    )?;
    let (_, first) = outcome.robots.swap_remove(0);
    let probe = match &sweep.history {
        Some(h) => Some(probe(scenario, h, &life, &dir.join("probe"), bar)?),
        None => None,
    };
    let homing = match &sweep.homing {
        Some(h) => Some(homing(scenario, h, &life, &dir.join("homing"), bar)?),
        None => None,
    };
    // The summary is in the row; the folder only held the run's files.
    let _ = std::fs::remove_dir_all(dir);
    Ok(Outcome::Finished {
        summary: Box::new(first.summary),
        probe,
        homing,
        population: outcome.population.map(Box::new),
    })
}

/// The scenario of a run after the life: the run's world with `overrides`
/// and no rescues, perturbations or expectations.
fn after_life_scenario(
    scenario: &Scenario,
    overrides: &[(&str, toml::Value)],
) -> Result<Scenario, RigError> {
    let mut table: toml::Table = toml::from_str(&scenario.source)
        .map_err(|e| RigError::Body(format!("the run's scenario is not TOML: {e}")))?;
    for key in ["rescue", "perturbations", "expectations"] {
        table.remove(key);
    }
    for (key, value) in overrides {
        plan::set_path(&mut table, key, value).map_err(RigError::Body)?;
    }
    let text = toml::to_string(&table)
        .map_err(|e| RigError::Body(format!("the after-life scenario does not write: {e}")))?;
    Ok(Scenario::parse(
        &text,
        &format!("{} (after its life)", scenario.origin),
    )?)
}

/// Runs `after` from a copy of `life` (a newborn without one), so the
/// individual's own life file is never written.
fn run_after_life(
    after: &Scenario,
    life: Option<&Path>,
    dir: &Path,
    outputs: Outputs,
    bar: &ProgressBar,
) -> Result<Summary, RigError> {
    std::fs::create_dir_all(dir).map_err(|e| RigError::Output {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let copy = match life {
        Some(life) => {
            let copy = dir.join("life.bin");
            std::fs::copy(life, &copy).map_err(|e| RigError::Output {
                path: copy.clone(),
                source: e,
            })?;
            Some(copy)
        }
        None => None,
    };
    let mut link = native_link(after)?;
    let outcome = lockstep::run(
        after,
        &mut *link,
        &RunOptions {
            out_dir: dir.to_path_buf(),
            outputs,
            life: copy,
            progress: Progress::Shared(bar.clone()),
            backend: "native".into(),
            watch: Watch::default(),
        },
    )?;
    Ok(outcome.summary)
}

/// The homing trials: at each start pose, hungry and with no caretaker,
/// with the life and as a newborn on the same trial seed; each trial's
/// time to its first self-dock.
fn homing(
    scenario: &Scenario,
    homing: &Homing,
    life: &Path,
    dir: &Path,
    bar: &ProgressBar,
) -> Result<HomingTrials, RigError> {
    let mut trials = HomingTrials {
        lived: Vec::new(),
        newborn: Vec::new(),
        forgotten: Vec::new(),
    };
    // A comparator keeps no organism life, so it has nothing to forget:
    // its trials have no forgotten arm.
    let forgotten = match scenario.run.controller {
        Controller::Organism => Some(forgotten_life(scenario, homing.forget, life, dir)?),
        _ => None,
    };
    for (k, start) in homing.starts.iter().enumerate() {
        let seed = scenario_stream_seed(scenario.run.seed, &format!("homing-{k}")) >> 1;
        let overrides = [
            ("run.seed", toml::Value::Integer(seed as i64)),
            ("run.duration_s", toml::Value::Float(homing.trial_s)),
            (
                "run.name",
                toml::Value::String(format!("{}-homing-{k}", scenario.name)),
            ),
            (
                "world.power.initial_soc",
                toml::Value::Float(homing.initial_soc),
            ),
            ("world.robot.start.x_m", toml::Value::Float(start.x_m)),
            ("world.robot.start.y_m", toml::Value::Float(start.y_m)),
            (
                "world.robot.start.yaw_deg",
                toml::Value::Float(start.yaw_deg),
            ),
        ];
        let trial = after_life_scenario(scenario, &overrides)?;
        let mut arms = vec![
            (Some(life), "", &mut trials.lived),
            (None, "", &mut trials.newborn),
        ];
        if let Some(forgotten) = &forgotten {
            arms.push((
                Some(forgotten.as_path()),
                "-forgotten",
                &mut trials.forgotten,
            ));
        }
        for (with_life, arm, times) in arms {
            let summary = run_after_life(
                &trial,
                with_life,
                &dir.join(format!("{k}{arm}")),
                Outputs::SummaryOnly,
                bar,
            )?;
            times.push(summary.storyline.self_dock_spans_s.first().map(|s| s[0]));
        }
    }
    Ok(trials)
}

/// Writes `life` with what it learned in the stores `forget` names
/// forgotten into `dir`, for the homing trials' forgotten arm; returns the
/// file.
fn forgotten_life(
    scenario: &Scenario,
    forget: Learned,
    life: &Path,
    dir: &Path,
) -> Result<PathBuf, RigError> {
    let Some(lived) = StartingLife::read(life)? else {
        return Err(RigError::Body(format!(
            "the life {} to run homing trials from is missing",
            life.display()
        )));
    };
    let without = lived.forgetting(forget, &scenario.config::<SENSORS, ACTUATORS>()?)?;
    std::fs::create_dir_all(dir).map_err(|e| RigError::Output {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let path = dir.join("life-forgotten.bin");
    crate::atomic_file::write(&path, &without.blob).map_err(|e| RigError::Output {
        path: path.clone(),
        source: e,
    })?;
    Ok(path)
}

/// The history probe: the individual's life, in the run's world with the
/// probe's seed, noise off, no rescues or perturbations, for `probe_s`.
/// Returns each second's mean of each actuator, as a fraction of its range.
fn probe(
    scenario: &Scenario,
    history: &History,
    life: &Path,
    dir: &Path,
    bar: &ProgressBar,
) -> Result<Vec<f32>, RigError> {
    let seed = i64::try_from(history.seed)
        .map_err(|_| RigError::Body("the probe seed is above 2^63".into()))?;
    let overrides = [
        ("run.seed", toml::Value::Integer(seed)),
        ("run.duration_s", toml::Value::Float(history.probe_s)),
        (
            "run.name",
            toml::Value::String(format!("{}-probe", scenario.name)),
        ),
        ("organism.ablations.no_noise", toml::Value::Boolean(true)),
    ];
    let probe = after_life_scenario(scenario, &overrides)?;
    run_after_life(&probe, Some(life), dir, Outputs::All, bar)?;
    let recording = read_recording(&dir.join("telemetry.mcap")).map_err(RigError::BadRecording)?;
    let config = probe.config::<SENSORS, ACTUATORS>()?;
    let spans: Vec<(f32, f32)> = config
        .schema
        .actuators
        .iter()
        .map(|a| {
            (
                f32::from(a.min),
                (f32::from(a.max) - f32::from(a.min)).max(1.0),
            )
        })
        .collect();
    let per_second = probe.run.tick_hz as usize;
    let mut signature = Vec::new();
    for second in recording.frames.chunks(per_second.max(1)) {
        for (k, (min, span)) in spans.iter().enumerate() {
            let values: Vec<f32> = second
                .iter()
                .map(|f| {
                    f.actions
                        .get(k)
                        .map_or(0.0, |v| (f32::from(*v) - min) / span)
                })
                .collect();
            signature.push(values.iter().sum::<f32>() / values.len().max(1) as f32);
        }
    }
    Ok(signature)
}
