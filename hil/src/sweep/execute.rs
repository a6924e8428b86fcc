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

use indicatif::ProgressBar;

use super::SweepError;
use super::file::{History, SweepFile};
use super::plan::{self, PlannedRun, Shard};
use super::row::{Outcome, Row};
use crate::backend::native_link;
use crate::error::RigError;
use crate::lockstep::{self, Outputs, RunOptions};
use crate::progress::Progress;
use crate::record::read_recording;
use crate::scenario::Scenario;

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
}

/// What a sweep did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SweepOutcome {
    /// Runs in the shard.
    pub planned: usize,
    /// Runs skipped because their row was already there.
    pub skipped: usize,
    /// Runs done again because their row was of another scenario.
    pub stale: usize,
    /// Runs done now that finished.
    pub finished: usize,
    /// Runs done now that failed, with their ids.
    pub failed: Vec<String>,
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
    let mut jobs = Vec::new();
    for run in &mine {
        // A damaged row counts as missing, and a row of another scenario
        // (the sweep file changed) as stale: the run is done again.
        match Row::read(&Row::path(&options.out_dir, &run.id)) {
            Ok(row) if row.scenario == run.scenario_toml => {
                skipped += 1;
                continue;
            }
            Ok(_) => stale += 1,
            Err(_) => {}
        }
        let origin = format!("{} [{}]", sweep.scenario.display(), run.id);
        let scenario = Scenario::parse(&run.scenario_toml, &origin).map_err(|e| chain(&e));
        jobs.push(Job { run, scenario });
    }
    let total_ticks: u64 = jobs
        .iter()
        .filter_map(|j| j.scenario.as_ref().ok())
        .map(|s| run_ticks(s, sweep.history.as_ref()))
        .sum();
    let bar = crate::progress::bar(options.progress, total_ticks);
    say(
        &bar,
        format!(
            "sweep {}: {} runs in shard {}/{}, {skipped} already done, {} to do ({stale} stale: their scenario changed) on {} jobs",
            sweep.name,
            mine.len(),
            options.shard.index,
            options.shard.count,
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
                            run_guarded(scenario, sweep.history.as_ref(), &dir, &bar)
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
                    if let Err(e) = Row::new(job.run, outcome).write(&options.out_dir)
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

/// Ticks a run takes, its probe included.
fn run_ticks(scenario: &Scenario, history: Option<&History>) -> u64 {
    let hz = f64::from(scenario.run.tick_hz);
    let probe_s = history.map_or(0.0, |h| h.probe_s);
    ((scenario.run.duration_s + probe_s) * hz).round() as u64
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

/// One run and its probe; an error or a panic becomes a failed outcome.
fn run_guarded(
    scenario: &Scenario,
    history: Option<&History>,
    dir: &Path,
    bar: &ProgressBar,
) -> Outcome {
    let result = std::panic::catch_unwind(AssertUnwindSafe(|| {
        run_with_probe(scenario, history, dir, bar)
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

fn run_with_probe(
    scenario: &Scenario,
    history: Option<&History>,
    dir: &Path,
    bar: &ProgressBar,
) -> Result<Outcome, RigError> {
    // A leftover of an interrupted attempt must not become this run's past.
    let _ = std::fs::remove_dir_all(dir);
    let life = dir.join("life.bin");
    let mut link = native_link(scenario)?;
    let outcome = lockstep::run(
        scenario,
        &mut *link,
        &RunOptions {
            out_dir: dir.to_path_buf(),
            outputs: Outputs::SummaryOnly,
            life: history.is_some().then(|| life.clone()),
            progress: Progress::Shared(bar.clone()),
            backend: "native".into(),
        },
    )?;
    let probe = match history {
        Some(h) => Some(probe(scenario, h, &life, &dir.join("probe"), bar)?),
        None => None,
    };
    // The summary is in the row; the folder only held the run's files.
    let _ = std::fs::remove_dir_all(dir);
    Ok(Outcome::Finished {
        summary: Box::new(outcome.summary),
        probe,
    })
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
    let mut table: toml::Table = toml::from_str(&scenario.source)
        .map_err(|e| RigError::Body(format!("the run's scenario is not TOML: {e}")))?;
    let seed = i64::try_from(history.seed)
        .map_err(|_| RigError::Body("the probe seed is above 2^63".into()))?;
    // No rescues, perturbations or expectations: their defaults.
    for key in ["rescue", "perturbations", "expectations"] {
        table.remove(key);
    }
    let overrides = [
        ("run.seed", toml::Value::Integer(seed)),
        ("run.duration_s", toml::Value::Float(history.probe_s)),
        (
            "run.name",
            toml::Value::String(format!("{}-probe", scenario.name)),
        ),
        ("organism.ablations.no_noise", toml::Value::Boolean(true)),
    ];
    for (key, value) in &overrides {
        plan::set_path(&mut table, key, value).map_err(RigError::Body)?;
    }
    let text = toml::to_string(&table)
        .map_err(|e| RigError::Body(format!("the probe scenario does not write: {e}")))?;
    let probe = Scenario::parse(&text, &format!("{} (probe)", scenario.origin))?;
    std::fs::create_dir_all(dir).map_err(|e| RigError::Output {
        path: dir.to_path_buf(),
        source: e,
    })?;
    // The probe must not write its own end back into the individual's life.
    let probe_life = dir.join("life.bin");
    std::fs::copy(life, &probe_life).map_err(|e| RigError::Output {
        path: probe_life.clone(),
        source: e,
    })?;
    let mut link = native_link(&probe)?;
    lockstep::run(
        &probe,
        &mut *link,
        &RunOptions {
            out_dir: dir.to_path_buf(),
            outputs: Outputs::All,
            life: Some(probe_life),
            progress: Progress::Shared(bar.clone()),
            backend: "native".into(),
        },
    )?;
    let recording = read_recording(&dir.join("telemetry.mcap")).map_err(RigError::BadRecording)?;
    let config =
        probe.config::<{ crate::body_adapter::SENSORS }, { crate::body_adapter::ACTUATORS }>()?;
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
