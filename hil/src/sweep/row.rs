//! A row: one run's result, as `rows/<id>.json` in a sweep's folder.
//!
//! Invariants: a row file is written whole or not at all (written beside,
//! then renamed), so a sweep killed mid-write resumes cleanly.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::SweepError;
use super::plan::PlannedRun;
use crate::record::{PopulationSummary, Summary};

/// One run's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "RowFile", try_from = "RowFile")]
pub struct Row {
    /// Position in the whole sweep's order.
    pub index: usize,
    /// The run's id (see [`PlannedRun::id`]).
    pub id: String,
    /// Its condition.
    pub condition: String,
    /// Its axis values, as TOML text.
    pub axes: Vec<(String, String)>,
    /// Its seed.
    pub seed: u64,
    /// The scenario it ran, as TOML: what makes the row repeatable, and
    /// what a resumed sweep compares to tell a finished run from a stale one.
    pub scenario: String,
    /// The build that ran it (`rig --version`), `None` in rows written
    /// before rows recorded it. A scenario alone does not pin a run: the
    /// same file on another build can be another organism.
    pub build: Option<String>,
    /// What happened.
    pub outcome: Outcome,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// It ran to the end (its expectations may still have failed).
    Finished {
        /// Its `summary.json`.
        summary: Box<Summary>,
        /// The history probe's actions: per second, each actuator's mean
        /// as a fraction of its range; absent without `[history]`.
        probe: Option<Vec<f32>>,
        /// The homing trials; absent without `[homing]`.
        homing: Option<HomingTrials>,
        /// What the robots did together, for a world that places its
        /// robots (then `summary` is the first robot's).
        population: Option<Box<PopulationSummary>>,
    },
    /// It could not run or did not finish: an invalid scenario, a link or
    /// twin error, a panic.
    Failed {
        /// The error and its causes, one line.
        error: String,
    },
}

/// One individual's homing trials, in start order: for each, the time it
/// took to dock itself (simulated seconds from the trial's start), or
/// `None` if it did not within the trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HomingTrials {
    /// With the life it lived.
    pub lived: Vec<Option<f64>>,
    /// As a newborn, on the same trial seeds.
    pub newborn: Vec<Option<f64>>,
    /// With the life, what it learned in the stores `[homing].forget`
    /// names forgotten ([`crate::life::StartingLife::forgetting`]), on the
    /// same trial seeds: what `lived` gains over this was learned there.
    /// Empty in rows written before this arm existed.
    #[serde(default)]
    pub forgotten: Vec<Option<f64>>,
}

impl HomingTrials {
    /// Share of `trials` that came home.
    pub fn homed_share(trials: &[Option<f64>]) -> Option<f64> {
        let homed = trials.iter().filter(|t| t.is_some()).count();
        (!trials.is_empty()).then(|| homed as f64 / trials.len() as f64)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Status {
    Finished,
    Failed,
}

/// A row as its file holds it: flat fields, so that no number sits inside
/// a flattened or internally tagged value (which serde reads back only
/// without serde_json's `arbitrary_precision`).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RowFile {
    index: usize,
    id: String,
    condition: String,
    axes: Vec<(String, String)>,
    seed: u64,
    #[serde(default)]
    scenario: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    build: Option<String>,
    status: Status,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    summary: Option<Box<Summary>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    probe: Option<Vec<f32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    homing: Option<HomingTrials>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    population: Option<Box<PopulationSummary>>,
}

impl From<Row> for RowFile {
    fn from(r: Row) -> RowFile {
        let (status, error, summary, probe, homing, population) = match r.outcome {
            Outcome::Finished {
                summary,
                probe,
                homing,
                population,
            } => (
                Status::Finished,
                None,
                Some(summary),
                probe,
                homing,
                population,
            ),
            Outcome::Failed { error } => (Status::Failed, Some(error), None, None, None, None),
        };
        RowFile {
            index: r.index,
            id: r.id,
            condition: r.condition,
            axes: r.axes,
            seed: r.seed,
            scenario: r.scenario,
            build: r.build,
            status,
            error,
            summary,
            probe,
            homing,
            population,
        }
    }
}

impl TryFrom<RowFile> for Row {
    type Error = &'static str;

    fn try_from(f: RowFile) -> Result<Row, Self::Error> {
        let outcome = match (f.status, f.summary, f.error) {
            (Status::Finished, Some(summary), None) => Outcome::Finished {
                summary,
                probe: f.probe,
                homing: f.homing,
                population: f.population,
            },
            (Status::Failed, None, Some(error)) => Outcome::Failed { error },
            (Status::Finished, ..) => return Err("a finished row needs a summary and no error"),
            (Status::Failed, ..) => return Err("a failed row needs an error and no summary"),
        };
        Ok(Row {
            index: f.index,
            id: f.id,
            condition: f.condition,
            axes: f.axes,
            seed: f.seed,
            scenario: f.scenario,
            build: f.build,
            outcome,
        })
    }
}

impl Row {
    /// A row for `run`, done by `build`.
    pub fn new(run: &PlannedRun, build: &str, outcome: Outcome) -> Row {
        Row {
            index: run.index,
            id: run.id.clone(),
            condition: run.condition.clone(),
            axes: run.axes.clone(),
            seed: run.seed,
            scenario: run.scenario_toml.clone(),
            build: Some(build.to_string()),
            outcome,
        }
    }

    /// The build that ran it, or `unrecorded`.
    pub fn build_name(&self) -> &str {
        self.build.as_deref().unwrap_or("unrecorded")
    }

    /// How many of `rows` each build ran ([`Row::build_name`]), in name
    /// order.
    pub fn count_by_build<'a>(rows: impl IntoIterator<Item = &'a Row>) -> Vec<(String, usize)> {
        let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
        for r in rows {
            *counts.entry(r.build_name()).or_default() += 1;
        }
        counts.into_iter().map(|(b, n)| (b.to_owned(), n)).collect()
    }

    /// The summary, if the run finished.
    pub fn summary(&self) -> Option<&Summary> {
        match &self.outcome {
            Outcome::Finished { summary, .. } => Some(summary),
            Outcome::Failed { .. } => None,
        }
    }

    /// Where the row of run `id` lives under the sweep folder `dir`.
    pub fn path(dir: &Path, id: &str) -> PathBuf {
        dir.join("rows").join(format!("{id}.json"))
    }

    /// Writes the row under `dir`, atomically.
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        let path = Row::path(dir, &self.id);
        let fail = |source| SweepError::Write {
            path: path.clone(),
            source,
        };
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder).map_err(fail)?;
        }
        let mut text =
            serde_json::to_string_pretty(self).map_err(|e| fail(std::io::Error::other(e)))?;
        text.push('\n');
        crate::atomic_file::write(&path, text.as_bytes()).map_err(fail)
    }

    /// Reads a row file.
    pub fn read(path: &Path) -> Result<Row, SweepError> {
        let bytes = crate::input_file::read(path, crate::input_file::BINARY_CAP_BYTES).map_err(
            |source| SweepError::Read {
                path: path.to_path_buf(),
                source,
            },
        )?;
        serde_json::from_slice(&bytes).map_err(|source| SweepError::BadRow {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Every row under the sweep folder `dir`, in file-name order.
    pub fn read_all(dir: &Path) -> Result<Vec<Row>, SweepError> {
        let folder = dir.join("rows");
        let entries = match std::fs::read_dir(&folder) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => {
                return Err(SweepError::Read {
                    path: folder,
                    source,
                });
            }
        };
        let mut paths: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        paths.sort();
        paths.iter().map(|p| Row::read(p)).collect()
    }
}
