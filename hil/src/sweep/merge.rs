//! `rig merge`: rows of one or more sweep folders (whole sweeps or shards)
//! into one table per condition, with a mean and a 95 % confidence
//! interval per figure, as `table.csv`, `table.json`, `table.md` and
//! `report.html` (learning curves and survival curves).
//!
//! Invariants: the table depends on the set of rows alone, never on how
//! they were split across folders or in which order they were written;
//! wall-clock figures are left out, so the shards of a sweep merge to
//! exactly the unsharded table.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::SweepError;
use super::conditions;
use super::row::{HomingTrials, Outcome, Row};
use crate::record::PopulationSummary;
use crate::record::report::{STYLE, colour, escape, strip_xml_decl};
use crate::record::storyline::Storyline;
use crate::record::summary::{DAY_S, HOUR_S};

/// A mean with its 95 % confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Samples.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

/// Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom;
/// 1.96 beyond.
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// One-sided 80 % quantiles of Student's t for 1..=30 degrees of freedom;
/// 0.842 beyond: the power term of a sample-size estimate.
const T_80: [f64; 30] = [
    1.376, 1.061, 0.978, 0.941, 0.920, 0.906, 0.896, 0.889, 0.883, 0.879, 0.876, 0.873, 0.870,
    0.868, 0.866, 0.865, 0.863, 0.862, 0.861, 0.860, 0.859, 0.858, 0.858, 0.857, 0.856, 0.856,
    0.855, 0.855, 0.854, 0.854,
];

/// The mean of `values` (not empty).
fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The sample variance of `values` (two or more) about their `mean`.
fn sample_variance(values: &[f64], mean: f64) -> f64 {
    values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64
}

/// `t_{0.975} + t_{0.80}` at `df` degrees of freedom (at least 1).
fn power_quantiles(df: usize) -> f64 {
    let at = df.max(1) - 1;
    T_975.get(at).copied().unwrap_or(1.96) + T_80.get(at).copied().unwrap_or(0.842)
}

/// What a paired comparison can tell apart, so that the next sweep is
/// sized by the spread this one measured rather than by hope (paired t,
/// two-sided 5 %, power 80 %; the usual approximation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Power {
    /// The smallest true difference that these seeds would find (an
    /// interval excluding 0) four times in five.
    pub detectable: f64,
    /// Seeds that would find the observed difference four times in five;
    /// `None` when the observed difference is 0 or would need more than
    /// [`Power::MAX_SEEDS`].
    pub seeds_needed: Option<usize>,
}

impl Power {
    /// The largest sample size searched.
    pub const MAX_SEEDS: usize = 10_000;

    /// From the per-seed differences; `None` below two seeds.
    pub fn of(differences: &[f64]) -> Option<Power> {
        let n = differences.len();
        if n < 2 {
            return None;
        }
        let mean = mean(differences);
        let sd = sample_variance(differences, mean).sqrt();
        let smallest = |seeds: usize| power_quantiles(seeds - 1) * sd / (seeds as f64).sqrt();
        let seeds_needed = (mean != 0.0)
            .then(|| (2..=Self::MAX_SEEDS).find(|&m| smallest(m) <= mean.abs()))
            .flatten();
        Some(Power {
            detectable: smallest(n),
            seeds_needed,
        })
    }
}

impl Estimate {
    /// Mean and t-interval of `values`; a single sample has an interval of
    /// its value alone, none has `None`.
    pub fn of(values: &[f64]) -> Option<Estimate> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = mean(values);
        if n == 1 {
            return Some(Estimate {
                n,
                mean,
                low: mean,
                high: mean,
            });
        }
        let var = sample_variance(values, mean);
        let t = T_975.get(n - 2).copied().unwrap_or(1.96);
        let half = t * (var / n as f64).sqrt();
        Some(Estimate {
            n,
            mean,
            low: mean - half,
            high: mean + half,
        })
    }

    /// The same with its interval clipped at zero, for a figure that
    /// cannot be negative (a t-interval over few seeds can reach below).
    fn non_negative(self) -> Estimate {
        Estimate {
            low: self.low.max(0.0),
            ..self
        }
    }

    /// The same clipped to 0..1, for a fraction.
    fn fraction(self) -> Estimate {
        Estimate {
            high: self.high.min(1.0),
            ..self.non_negative()
        }
    }

    /// A proportion's Wilson interval, which stays inside 0..1 and is
    /// honest at 0 of n and n of n.
    pub fn proportion(successes: usize, n: usize) -> Option<Estimate> {
        if n == 0 {
            return None;
        }
        let (z, nf) = (1.96f64, n as f64);
        let p = successes as f64 / nf;
        let centre = (p + z * z / (2.0 * nf)) / (1.0 + z * z / nf);
        let half = z / (1.0 + z * z / nf) * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt();
        Some(Estimate {
            n,
            mean: p,
            low: (centre - half).max(0.0),
            high: (centre + half).min(1.0),
        })
    }
}

/// The figures of the table, in column order: key, heading, unit note.
pub const FIGURES: [(&str, &str); 28] = [
    ("survival", "survival (no brownout)"),
    ("alive_h", "time alive (h)"),
    ("rescues_per_day", "rescues / day"),
    ("self_docks_per_alive_h", "self-docks / alive-hour"),
    (
        "self_dock_rate_gain_per_h",
        "self-dock rate, 2nd − 1st half (/ h)",
    ),
    (
        "rescue_rate_drop_per_day",
        "rescues / day, 1st − last quarter",
    ),
    ("self_docks_hungry_share", "self-docks begun hungry (share)"),
    ("seated_s_median", "seated per contact, median (s)"),
    ("seated_s_median_hungry", "seated, begun hungry, median (s)"),
    ("full_to_leave_s_median", "full to leaving, median (s)"),
    ("hunger_onset_soc", "hunger onset SoC"),
    ("hungry_fraction", "hungry share of time alive"),
    ("stall_fraction", "stall fraction"),
    ("dock_episodes_per_day", "docking episodes (≥ 5 s) / day"),
    ("charging_fraction", "charging fraction"),
    ("physiology_variance", "physiology variance"),
    ("coverage", "coverage"),
    ("visit_entropy", "visit entropy"),
    ("history_divergence", "history divergence"),
    ("homed_lived", "homed from far after its life (share)"),
    ("homed_newborn", "homed from far as a newborn (share)"),
    ("homing_gain", "homed, life − newborn (share)"),
    (
        "homed_forgotten",
        "homed from far after its life, learning forgotten (share)",
    ),
    ("homing_learned", "homed, life − life forgotten (share)"),
    (
        "dock_taken_share",
        "dock taken by some robot (share of time)",
    ),
    ("robot_contacts_per_h", "contacts between robots / h"),
    ("pushed_off_per_h", "robots pushed off the pins / h"),
    (
        "self_docks_per_robot_alive_h",
        "self-docks / robot alive-hour, all robots",
    ),
];

/// One condition (with its axis values) over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// The condition.
    pub condition: String,
    /// What it is, for built-in conditions.
    pub about: Option<String>,
    /// Axis values.
    pub axes: Vec<(String, String)>,
    /// Seeds run.
    pub runs: usize,
    /// Runs that failed: id and error.
    pub failures: Vec<(String, String)>,
    /// Each figure of [`FIGURES`] that has samples.
    pub figures: BTreeMap<String, Estimate>,
    /// Width of the learning curve's bins, simulated hours.
    pub curve_bin_h: usize,
    /// The learning curve: rescues per simulated day in each bin, over the
    /// seeds (seeds whose life ends before a bin's end are left out of it).
    pub rescue_curve: Vec<Estimate>,
    /// Fraction of seeds without a brownout yet, each simulated hour.
    pub survival_by_hour: Vec<f64>,
}

/// The figures compared seed by seed: for each condition and figure, the
/// interval of the per-seed difference `full − condition`. An interval
/// that excludes 0 says the full organism differs from the condition, on
/// the same seeds, beyond chance: in the first two, that it learns more
/// over its life; in the last two, that it docks itself more often and
/// needs fewer rescues (the lures matter, a mechanism helps).
pub const PAIRED: [(&str, &str); 6] = [
    (
        "self_dock_rate_gain_per_h",
        "self-dock rate gain (2nd − 1st half), full − condition",
    ),
    (
        "rescue_rate_drop_per_day",
        "rescue rate drop (1st − last quarter), full − condition",
    ),
    (
        "self_docks_per_alive_h",
        "self-docks / alive-hour, full − condition",
    ),
    ("rescues_per_day", "rescues / day, full − condition"),
    (
        "homed_lived",
        "homed from far after its life (share), full − condition",
    ),
    (
        "homing_gain",
        "homed, life − newborn (share), full − condition",
    ),
];

/// One condition's paired comparison with `full` (same axis values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// The condition compared.
    pub condition: String,
    /// Axis values.
    pub axes: Vec<(String, String)>,
    /// Per [`PAIRED`] figure: the interval of the per-seed differences.
    pub differences: BTreeMap<String, Estimate>,
    /// Per [`PAIRED`] figure: what these seeds can detect.
    #[serde(default)]
    pub power: BTreeMap<String, Power>,
}

/// The merged table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Rows read.
    pub rows: usize,
    /// Rows found twice (the same run id in two folders); the first read
    /// is kept.
    pub duplicates: usize,
    /// One entry per condition and axis values, in sweep order.
    pub groups: Vec<Group>,
    /// Every other condition against `full`, seed by seed.
    #[serde(default)]
    pub paired: Vec<Paired>,
    /// The builds that ran the rows ([`Row::count_by_build`]): rows of more
    /// than one build are comparable only where those builds are the same
    /// organism.
    #[serde(default)]
    pub builds: Vec<(String, usize)>,
}

/// The per-seed learning figures of `rows`: seed → (figure → value, if
/// the row has it).
fn by_seed(rows: &[&Row]) -> BTreeMap<u64, [Option<f64>; PAIRED.len()]> {
    rows.iter()
        .filter_map(|r| r.summary().map(|s| (s, homing(r))))
        .map(|(s, homing)| {
            let l = &s.storyline;
            let days = (s.sim_s / DAY_S).max(f64::MIN_POSITIVE);
            (
                s.seed,
                [
                    Some(l.self_dock_rate_gain_per_h),
                    Some(l.rescue_rate_drop_per_day),
                    Some(l.self_docks_per_alive_h),
                    Some(f64::from(s.rescues) / days),
                    homing.and_then(|h| HomingTrials::homed_share(&h.lived)),
                    homing.and_then(|h| {
                        Some(
                            HomingTrials::homed_share(&h.lived)?
                                - HomingTrials::homed_share(&h.newborn)?,
                        )
                    }),
                ],
            )
        })
        .collect()
}

/// A row's homing trials, if it ran them.
fn homing(row: &Row) -> Option<&HomingTrials> {
    match &row.outcome {
        Outcome::Finished { homing, .. } => homing.as_ref(),
        Outcome::Failed { .. } => None,
    }
}

/// Every group but `full` against the `full` group of the same axes.
fn paired(order: &[GroupKey], members: &BTreeMap<GroupKey, Vec<&Row>>) -> Vec<Paired> {
    order
        .iter()
        .filter(|(condition, _)| condition != "full")
        .filter_map(|key| {
            let full = members.get(&("full".to_owned(), key.1.clone()))?;
            let full = by_seed(full);
            let other = by_seed(&members[key]);
            let mut differences = BTreeMap::new();
            let mut power = BTreeMap::new();
            for (i, (figure, _)) in PAIRED.iter().enumerate() {
                let d: Vec<f64> = other
                    .iter()
                    .filter_map(|(seed, o)| Some(full.get(seed)?[i]? - o[i]?))
                    .collect();
                if let Some(e) = Estimate::of(&d) {
                    differences.insert((*figure).to_owned(), e);
                }
                if let Some(p) = Power::of(&d) {
                    power.insert((*figure).to_owned(), p);
                }
            }
            Some(Paired {
                condition: key.0.clone(),
                axes: key.1.clone(),
                differences,
                power,
            })
        })
        .collect()
}

/// What `rig merge` wrote.
#[derive(Clone, Debug)]
pub struct MergeOutcome {
    /// The table.
    pub table: Table,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// Mean distance of each individual's probe to every other's in the
/// group: how far apart their pasts put them in the same place.
fn divergences(probes: &[&[f32]]) -> Vec<f64> {
    let distance = |a: &[f32], b: &[f32]| {
        let n = a.len().min(b.len());
        if n == 0 {
            return 0.0;
        }
        a.iter()
            .zip(b)
            .map(|(x, y)| f64::from((x - y).abs()))
            .sum::<f64>()
            / n as f64
    };
    (0..probes.len())
        .filter(|_| probes.len() > 1)
        .map(|i| {
            let others = (0..probes.len()).filter(|j| *j != i);
            others.map(|j| distance(probes[i], probes[j])).sum::<f64>() / (probes.len() - 1) as f64
        })
        .collect()
}

fn group(rows: &[&Row]) -> Group {
    let first = rows[0];
    let finished: Vec<_> = rows.iter().filter_map(|r| r.summary()).collect();
    let mut figures = BTreeMap::new();
    let mut put = |key: &str, e: Option<Estimate>| {
        if let Some(e) = e {
            figures.insert(key.to_owned(), e);
        }
    };
    let each = |f: &dyn Fn(&crate::record::Summary) -> Option<f64>| {
        Estimate::of(&finished.iter().filter_map(|s| f(s)).collect::<Vec<_>>())
            .map(Estimate::non_negative)
    };
    let days = |s: &crate::record::Summary| (s.sim_s / DAY_S).max(f64::MIN_POSITIVE);
    let survivors = finished
        .iter()
        .filter(|s| s.first_brownout_s.is_none())
        .count();
    put("survival", Estimate::proportion(survivors, finished.len()));
    put("alive_h", each(&|s| Some(s.alive_s / HOUR_S)));
    put(
        "rescues_per_day",
        each(&|s| Some(f64::from(s.rescues) / days(s))),
    );
    put(
        "dock_episodes_per_day",
        each(&|s| Some(f64::from(s.storyline.docking_episodes) / days(s))),
    );
    let story = |f: fn(&Storyline) -> Option<f64>| {
        Estimate::of(
            &finished
                .iter()
                .filter_map(|s| f(&s.storyline))
                .collect::<Vec<_>>(),
        )
    };
    put(
        "self_docks_per_alive_h",
        story(|s| Some(s.self_docks_per_alive_h)).map(Estimate::non_negative),
    );
    put(
        "self_dock_rate_gain_per_h",
        story(|s| Some(s.self_dock_rate_gain_per_h)),
    );
    put(
        "rescue_rate_drop_per_day",
        story(|s| Some(s.rescue_rate_drop_per_day)),
    );
    put(
        "self_docks_hungry_share",
        story(|s| {
            (s.self_docks > 0).then(|| f64::from(s.self_docks_hungry) / f64::from(s.self_docks))
        })
        .map(Estimate::fraction),
    );
    put(
        "seated_s_median",
        story(|s| Some(s.seated_s_median)).map(Estimate::non_negative),
    );
    put(
        "seated_s_median_hungry",
        story(|s| Some(s.seated_s_median_hungry)).map(Estimate::non_negative),
    );
    put(
        "full_to_leave_s_median",
        story(|s| s.full_to_leave_s_median).map(Estimate::non_negative),
    );
    put(
        "hunger_onset_soc",
        story(|s| s.hunger_onset_soc).map(Estimate::fraction),
    );
    put(
        "hungry_fraction",
        story(|s| Some(s.hungry_fraction)).map(Estimate::fraction),
    );
    put(
        "stall_fraction",
        story(|s| Some(s.stall_fraction)).map(Estimate::fraction),
    );
    let fraction =
        |f: &dyn Fn(&crate::record::Summary) -> Option<f64>| each(f).map(Estimate::fraction);
    put(
        "charging_fraction",
        fraction(&|s| (s.sim_s > 0.0).then(|| s.charging_s / s.sim_s)),
    );
    put("physiology_variance", each(&|s| s.physiology_variance));
    put("coverage", fraction(&|s| Some(s.coverage)));
    put("visit_entropy", fraction(&|s| Some(s.visit_entropy)));
    let probes: Vec<&[f32]> = rows
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Finished { probe: Some(p), .. } => Some(p.as_slice()),
            _ => None,
        })
        .collect();
    put(
        "history_divergence",
        Estimate::of(&divergences(&probes)).map(Estimate::non_negative),
    );
    let trials: Vec<&HomingTrials> = rows.iter().filter_map(|r| homing(r)).collect();
    let shares = |f: fn(&HomingTrials) -> Option<f64>| {
        Estimate::of(&trials.iter().filter_map(|t| f(t)).collect::<Vec<_>>())
    };
    put(
        "homed_lived",
        shares(|t| HomingTrials::homed_share(&t.lived)).map(Estimate::fraction),
    );
    put(
        "homed_newborn",
        shares(|t| HomingTrials::homed_share(&t.newborn)).map(Estimate::fraction),
    );
    put(
        "homing_gain",
        shares(|t| {
            Some(HomingTrials::homed_share(&t.lived)? - HomingTrials::homed_share(&t.newborn)?)
        }),
    );
    put(
        "homed_forgotten",
        shares(|t| HomingTrials::homed_share(&t.forgotten)).map(Estimate::fraction),
    );
    put(
        "homing_learned",
        shares(|t| {
            Some(HomingTrials::homed_share(&t.lived)? - HomingTrials::homed_share(&t.forgotten)?)
        }),
    );
    let populations: Vec<&PopulationSummary> = rows
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Finished {
                population: Some(p),
                ..
            } => Some(&**p),
            _ => None,
        })
        .collect();
    let together = |f: fn(&PopulationSummary) -> Option<f64>| {
        Estimate::of(&populations.iter().filter_map(|p| f(p)).collect::<Vec<_>>())
    };
    fn per_hour(n: u32, p: &PopulationSummary) -> Option<f64> {
        (p.sim_s > 0.0).then(|| f64::from(n) * HOUR_S / p.sim_s)
    }
    put(
        "dock_taken_share",
        together(|p| (p.sim_s > 0.0).then(|| p.dock_occupied_s / p.sim_s)).map(Estimate::fraction),
    );
    put(
        "robot_contacts_per_h",
        together(|p| per_hour(p.robot_contacts, p)).map(Estimate::non_negative),
    );
    put(
        "pushed_off_per_h",
        together(|p| per_hour(p.displacements, p)).map(Estimate::non_negative),
    );
    put(
        "self_docks_per_robot_alive_h",
        together(|p| {
            let alive_h: f64 = p.robots.iter().map(|r| r.alive_s).sum::<f64>() / HOUR_S;
            let docks: u32 = p.robots.iter().map(|r| r.self_docks).sum();
            (alive_h > 0.0).then(|| f64::from(docks) / alive_h)
        })
        .map(Estimate::non_negative),
    );

    let hours = finished.iter().map(|s| s.sim_s).fold(0.0, f64::max) / HOUR_S;
    let curve_bin_h = curve_bin_h(hours);
    let bins = (hours / curve_bin_h as f64).ceil() as usize;
    let rescue_curve = (0..bins)
        .filter_map(|b| {
            let hours = b * curve_bin_h..(b + 1) * curve_bin_h;
            let per_seed: Vec<f64> = finished
                .iter()
                .filter(|s| s.rescues_by_hour.len() >= hours.end)
                .map(|s| {
                    let n: u32 = s.rescues_by_hour[hours.clone()].iter().sum();
                    f64::from(n) * 24.0 / curve_bin_h as f64
                })
                .collect();
            Estimate::of(&per_seed).map(Estimate::non_negative)
        })
        .collect();
    let survival_by_hour = (0..=hours.ceil() as usize)
        .map(|h| {
            let t_s = h as f64 * HOUR_S;
            let alive = finished
                .iter()
                .filter(|s| s.first_brownout_s.is_none_or(|b| b > t_s))
                .count();
            alive as f64 / finished.len().max(1) as f64
        })
        .collect();
    Group {
        condition: first.condition.clone(),
        about: conditions::describe(&first.condition).map(str::to_owned),
        axes: first.axes.clone(),
        runs: rows.len(),
        failures: rows
            .iter()
            .filter_map(|r| match &r.outcome {
                Outcome::Failed { error } => Some((r.id.clone(), error.clone())),
                Outcome::Finished { .. } => None,
            })
            .collect(),
        figures,
        curve_bin_h,
        rescue_curve,
        survival_by_hour,
    }
}

/// Bins of the learning curve, hours: a day for lives of three days or
/// more, else a quarter of the life, so a short sweep still has a curve.
fn curve_bin_h(hours: f64) -> usize {
    if hours >= 72.0 {
        24
    } else {
        ((hours / 4.0).ceil() as usize).max(1)
    }
}

/// A condition and its axis values: what makes rows one group.
type GroupKey = (String, Vec<(String, String)>);

/// The table of `rows`.
pub fn table(mut rows: Vec<Row>) -> Table {
    let read = rows.len();
    rows.sort_by(|a, b| a.index.cmp(&b.index).then_with(|| a.id.cmp(&b.id)));
    let before = rows.len();
    rows.dedup_by(|b, a| a.id == b.id);
    let duplicates = before - rows.len();
    let builds = Row::count_by_build(&rows);
    let mut order: Vec<GroupKey> = Vec::new();
    let mut members: BTreeMap<GroupKey, Vec<&Row>> = BTreeMap::new();
    for r in &rows {
        let key = (r.condition.clone(), r.axes.clone());
        if !members.contains_key(&key) {
            order.push(key.clone());
        }
        members.entry(key).or_default().push(r);
    }
    Table {
        rows: read,
        duplicates,
        groups: order.iter().map(|k| group(&members[k])).collect(),
        paired: paired(&order, &members),
        builds,
    }
}

/// Reads the rows under every folder in `dirs` and writes the table and
/// report into `out_dir`.
///
/// # Errors
///
/// [`SweepError::NoRows`] when there are none, a damaged row, or a file
/// that cannot be written.
pub fn merge(dirs: &[PathBuf], out_dir: &Path) -> Result<MergeOutcome, SweepError> {
    let mut rows = Vec::new();
    for dir in dirs {
        rows.extend(Row::read_all(dir)?);
    }
    if rows.is_empty() {
        return Err(SweepError::NoRows {
            dirs: dirs.to_vec(),
        });
    }
    let table = table(rows);
    std::fs::create_dir_all(out_dir).map_err(|source| SweepError::Write {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let json = serde_json::to_string_pretty(&table).unwrap_or_default() + "\n";
    let charts = charts(&table);
    let mut outputs = vec![
        ("table.csv", csv(&table)),
        ("table.json", json),
        ("table.md", markdown(&table)),
        ("report.html", html(&table, &charts)),
    ];
    // A chart that failed to draw is reported in the HTML, not as a file.
    outputs.extend(
        charts
            .iter()
            .filter_map(|(name, svg)| svg.as_ref().ok().map(|svg| (*name, svg.clone()))),
    );
    let mut files = Vec::new();
    for (name, text) in outputs {
        let path = out_dir.join(name);
        std::fs::write(&path, text).map_err(|source| SweepError::Write {
            path: path.clone(),
            source,
        })?;
        files.push(path);
    }
    Ok(MergeOutcome { table, files })
}

/// The group's name: its condition and axis values.
fn label(g: &Group) -> String {
    let mut s = g.condition.clone();
    for (k, v) in &g.axes {
        let short = k.rsplit('.').next().unwrap_or(k);
        let _ = write!(s, " {short}={v}");
    }
    s
}

fn csv(table: &Table) -> String {
    let axis_keys: Vec<String> = table
        .groups
        .first()
        .map(|g| g.axes.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let quote = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_owned()
        }
    };
    let mut header = vec!["condition".to_owned()];
    header.extend(axis_keys.iter().cloned());
    header.extend(["runs".into(), "failed".into()]);
    for (key, _) in FIGURES {
        header.extend([
            format!("{key}_mean"),
            format!("{key}_low"),
            format!("{key}_high"),
        ]);
    }
    let mut out = header
        .iter()
        .map(|h| quote(h))
        .collect::<Vec<_>>()
        .join(",")
        + "\n";
    for g in &table.groups {
        let mut cells = vec![g.condition.clone()];
        cells.extend(g.axes.iter().map(|(_, v)| v.clone()));
        cells.extend([g.runs.to_string(), g.failures.len().to_string()]);
        for (key, _) in FIGURES {
            match g.figures.get(key) {
                Some(e) => cells.extend([e.mean, e.low, e.high].map(|v| format!("{v}"))),
                None => cells.extend([String::new(), String::new(), String::new()]),
            }
        }
        out.push_str(&cells.iter().map(|c| quote(c)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// A figure as `mean [low, high]`, to three significant places.
fn cell(e: Option<&Estimate>) -> String {
    match e {
        None => "n/a".into(),
        Some(e) if e.n == 1 => format!("{:.3}", e.mean),
        Some(e) => format!("{:.3} [{:.3}, {:.3}]", e.mean, e.low, e.high),
    }
}

/// A markdown table's heading and separator lines: the `lead` columns,
/// then one per figure of `figures`.
fn table_head(out: &mut String, lead: &[&str], figures: &[(&str, &str)]) {
    out.push('|');
    for heading in lead
        .iter()
        .chain(figures.iter().map(|(_, heading)| heading))
    {
        let _ = write!(out, " {heading} |");
    }
    out.push_str("\n|");
    out.push_str(&"---|".repeat(lead.len() + figures.len()));
    out.push('\n');
}

fn markdown(table: &Table) -> String {
    let mut out = String::new();
    table_head(&mut out, &["condition", "runs (failed)"], &FIGURES);
    for g in &table.groups {
        let _ = write!(out, "| {} | {} ({}) |", label(g), g.runs, g.failures.len());
        for (key, _) in FIGURES {
            let _ = write!(out, " {} |", cell(g.figures.get(key)));
        }
        out.push('\n');
    }
    if !table.paired.is_empty() {
        paired_table(
            &mut out,
            "Paired by seed, full − condition (95 % interval; excluding 0 means the difference is beyond chance):",
            table,
            |p, key| cell(p.differences.get(key)),
        );
        paired_table(
            &mut out,
            "What these seeds can tell apart (paired t, 5 % two-sided, 80 % power): the smallest difference they would detect four times in five, and (in brackets) the seeds that the observed difference, of either sign, would need:",
            table,
            |p, key| power_cell(p.power.get(key)),
        );
    }
    let _ = writeln!(out, "\nRows by build: {}.", builds_list(table));
    out
}

/// "74dce87 (80), unrecorded (40)": the table's rows by build.
fn builds_list(table: &Table) -> String {
    let list: Vec<String> = table
        .builds
        .iter()
        .map(|(b, n)| format!("{b} ({n})"))
        .collect();
    list.join(", ")
}

/// One markdown table of the paired comparisons under `intro`, a cell per
/// [`PAIRED`] figure.
fn paired_table(
    out: &mut String,
    intro: &str,
    table: &Table,
    cell_of: impl Fn(&Paired, &str) -> String,
) {
    let _ = write!(out, "\n{intro}\n\n");
    table_head(out, &["condition"], &PAIRED);
    for p in &table.paired {
        let _ = write!(out, "| {} |", paired_label(p));
        for (key, _) in PAIRED {
            let _ = write!(out, " {} |", cell_of(p, key));
        }
        out.push('\n');
    }
}

/// A paired row's condition with its axis values.
fn paired_label(p: &Paired) -> String {
    let mut name = p.condition.clone();
    for (k, v) in &p.axes {
        let _ = write!(name, " {}={v}", k.rsplit('.').next().unwrap_or(k));
    }
    name
}

/// A power figure as `detectable (seeds needed)`.
fn power_cell(p: Option<&Power>) -> String {
    match p {
        None => "n/a".into(),
        Some(p) => match p.seeds_needed {
            Some(m) => format!("{:.3} ({m})", p.detectable),
            None => format!("{:.3} (> {})", p.detectable, Power::MAX_SEEDS),
        },
    }
}

/// The learning and survival curves, as SVG file names and their text.
fn charts(table: &Table) -> [(&'static str, Result<String, String>); 2] {
    let learning: Vec<_> = table
        .groups
        .iter()
        .map(|g| {
            let bin_d = g.curve_bin_h as f64 / 24.0;
            let centre = |b: usize| (b as f64 + 0.5) * bin_d;
            let points = g.rescue_curve.iter().enumerate();
            (label(g), points.map(|(b, e)| (centre(b), e.mean)).collect())
        })
        .collect();
    let survival: Vec<_> = table
        .groups
        .iter()
        .map(|g| {
            let points = g.survival_by_hour.iter().enumerate();
            (label(g), points.map(|(h, f)| (h as f64, *f)).collect())
        })
        .collect();
    [
        (
            "learning-curves.svg",
            curves_svg(
                "Learning curves: rescues per simulated day, over the life",
                "simulated days (bin centres)",
                "rescues per day (mean over seeds)",
                &learning,
            ),
        ),
        (
            "survival-curves.svg",
            curves_svg(
                "Survival: fraction of seeds without a brownout yet",
                "simulated hours",
                "fraction",
                &survival,
            ),
        ),
    ]
}

/// One line per group over an x axis, as an inline SVG.
fn curves_svg(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[(String, Vec<(f64, f64)>)],
) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let points = lines.iter().flat_map(|(_, p)| p);
    let x_max = points.clone().map(|p| p.0).fold(0.0, f64::max) * 1.05;
    let x_max = if x_max > 0.0 { x_max } else { 1.0 };
    let y_max = points.map(|p| p.1).fold(1.0, f64::max) * 1.05;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 320)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..x_max, 0.0..y_max)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .max_light_lines(0)
            .draw()
            .map_err(|x| e(&x))?;
        for (i, (name, points)) in lines.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font(("sans-serif", 11))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(strip_xml_decl(svg))
}

fn html(table: &Table, charts: &[(&str, Result<String, String>)]) -> String {
    let mut out = String::from(
        "<!DOCTYPE html>\n<html>\n<head>\n<meta charset=\"utf-8\">\n<title>sweep table</title>\n",
    );
    out.push_str(STYLE);
    out.push_str("</head>\n<body>\n<h1>Sweep table</h1>\n");
    let _ = writeln!(
        out,
        "<p class=\"note\">{} rows, {} duplicates ignored; by build: {}. Each cell: mean [95 % confidence interval] over seeds; survival uses the Wilson interval. Conditions marked NOT the organism are observer-side comparators.</p>",
        table.rows,
        table.duplicates,
        escape(&builds_list(table))
    );
    out.push_str("<table>\n<tr><th>condition</th><th>runs (failed)</th>");
    for (_, heading) in FIGURES {
        let _ = write!(out, "<th>{}</th>", escape(heading));
    }
    out.push_str("</tr>\n");
    for g in &table.groups {
        let about = g
            .about
            .as_deref()
            .map(|a| format!("<br><span class=\"note\">{}</span>", escape(a)));
        let _ = write!(
            out,
            "<tr><td>{}{}</td><td>{} ({})</td>",
            escape(&label(g)),
            about.unwrap_or_default(),
            g.runs,
            g.failures.len()
        );
        for (key, _) in FIGURES {
            let _ = write!(out, "<td>{}</td>", escape(&cell(g.figures.get(key))));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    for (_, chart) in charts {
        match chart {
            Ok(svg) => out.push_str(svg),
            Err(e) => {
                let _ = writeln!(out, "<p class=\"fail\">chart failed: {}</p>", escape(e));
            }
        }
    }
    let failures: Vec<_> = table.groups.iter().flat_map(|g| &g.failures).collect();
    if !failures.is_empty() {
        out.push_str("<h2>Failed runs</h2>\n<table>\n");
        for (id, error) in failures {
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td>{}</td></tr>",
                escape(id),
                escape(error)
            );
        }
        out.push_str("</table>\n");
    }
    out.push_str("</body>\n</html>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_widen_with_spread_and_narrow_with_samples() {
        let e = Estimate::of(&[1.0, 2.0, 3.0]).expect("samples");
        assert!((e.mean - 2.0).abs() < 1e-12);
        // s = 1, t(2) = 4.303: half-width 4.303 / sqrt(3).
        assert!((e.high - e.mean - 4.303 / 3f64.sqrt()).abs() < 1e-9);
        let wider = Estimate::of(&[0.0, 2.0, 4.0]).expect("samples");
        assert!(
            Estimate::of(&[0.0, 0.0, 9.0])
                .expect("samples")
                .non_negative()
                .low
                == 0.0
        );
        assert!(wider.high - wider.low > e.high - e.low);
        assert!(Estimate::of(&[]).is_none());
        let p = Estimate::proportion(0, 5).expect("n > 0");
        assert_eq!((p.mean, p.low), (0.0, 0.0));
        assert!(p.high > 0.3 && p.high < 0.6, "{p:?}");
    }

    /// A finished row of `condition` and `seed` with the given figures.
    fn row(condition: &str, seed: u64, self_docks_per_h: f64, rescues: u32) -> Row {
        let mut summary = crate::record::SummaryBuilder::new("s", seed, 20, (3.0, 3.0)).finish(
            1.0,
            0,
            0,
            Vec::new(),
        );
        summary.sim_s = DAY_S / 2.0;
        summary.rescues = rescues;
        summary.storyline.self_docks_per_alive_h = self_docks_per_h;
        summary.storyline.self_dock_rate_gain_per_h = 0.1 * seed as f64;
        Row {
            index: 0,
            id: format!("{condition},seed={seed}"),
            condition: condition.to_owned(),
            axes: Vec::new(),
            seed,
            scenario: String::new(),
            build: Some("test".to_owned()),
            outcome: Outcome::Finished {
                summary: Box::new(summary),
                probe: None,
                homing: None,
                population: None,
            },
        }
    }

    /// `row` with homing trials: `lived`, `newborn` and `forgotten` homed
    /// of four each.
    fn homed(condition: &str, seed: u64, lived: usize, newborn: usize) -> Row {
        homed_or_forgotten(condition, seed, [lived, newborn, 0])
    }

    fn homed_or_forgotten(
        condition: &str,
        seed: u64,
        [lived, newborn, forgotten]: [usize; 3],
    ) -> Row {
        let mut r = row(condition, seed, 0.0, 0);
        let trials = |n: usize| {
            (0..4)
                .map(|i| (i < n).then_some(100.0 * i as f64))
                .collect()
        };
        if let Outcome::Finished { homing, .. } = &mut r.outcome {
            *homing = Some(HomingTrials {
                lived: trials(lived),
                newborn: trials(newborn),
                forgotten: trials(forgotten),
            });
        }
        r
    }

    #[test]
    fn homing_figures_are_shares_per_seed_and_their_paired_differences() {
        let rows = [
            homed("full", 1, 4, 1),
            homed("full", 2, 3, 1),
            homed("full", 3, 2, 0),
            homed("masked", 1, 1, 1),
            homed("masked", 2, 0, 1),
            homed("masked", 3, 1, 0),
        ];
        let merged = table(rows.to_vec());
        let full = &merged.groups[0].figures;
        let close = |e: &Estimate, mean: f64| (e.mean - mean).abs() < 1e-9;
        assert!(close(&full["homed_lived"], 0.75), "{full:?}");
        assert!(close(&full["homed_newborn"], 1.0 / 6.0), "{full:?}");
        // Per seed: 3/4, 2/4 and 2/4 more homed with a life than without.
        assert!(close(&full["homing_gain"], 7.0 / 12.0), "{full:?}");
        assert!(full["homing_gain"].low > 0.0, "{full:?}");
        let d = &merged.paired[0].differences;
        // Per seed: 3/4, 3/4, 1/4 more homed with the lures than masked.
        assert!(close(&d["homed_lived"], 7.0 / 12.0), "{d:?}");
        // Gains per seed, full 3/4, 2/4, 2/4 against masked 0, −1/4, 1/4:
        // a life gains full 3/4, 3/4 and 1/4 more than it gains masked.
        assert!(close(&d["homing_gain"], 7.0 / 12.0), "{d:?}");
        // What a life gains over itself forgotten, seed by seed.
        let rows = [
            homed_or_forgotten("full", 1, [3, 1, 1]),
            homed_or_forgotten("full", 2, [2, 1, 2]),
        ];
        let full = &table(rows.to_vec()).groups[0].figures;
        assert!(close(&full["homed_forgotten"], 3.0 / 8.0), "{full:?}");
        assert!(close(&full["homing_learned"], 1.0 / 4.0), "{full:?}");
        // Rows without trials have no homing figures at all.
        let plain = table(vec![row("full", 1, 0.1, 1), row("x", 1, 0.0, 2)]);
        assert!(!plain.groups[0].figures.contains_key("homed_lived"));
        assert!(!plain.paired[0].differences.contains_key("homed_lived"));
    }

    #[test]
    fn paired_figures_are_intervals_of_per_seed_differences() {
        let rows = [
            row("full", 1, 0.5, 2),
            row("full", 2, 0.3, 4),
            row("full", 3, 0.4, 3),
            row("masked", 1, 0.1, 5),
            row("masked", 2, 0.2, 6),
            row("masked", 3, 0.0, 8),
            // A seed the full organism lacks is left out of the pairs.
            row("masked", 4, 9.0, 90),
        ];
        let key = |c: &str| (c.to_owned(), Vec::new());
        let mut members: BTreeMap<GroupKey, Vec<&Row>> = BTreeMap::new();
        for r in &rows {
            members.entry(key(&r.condition)).or_default().push(r);
        }
        let paired = paired(&[key("full"), key("masked")], &members);
        assert_eq!(paired.len(), 1);
        let d = &paired[0].differences;
        let close = |e: &Estimate, mean: f64| (e.mean - mean).abs() < 1e-9;
        // Per seed: 0.4, 0.1, 0.4 self-docks an hour; −6, −4, −10 rescues a day.
        assert!(close(&d["self_docks_per_alive_h"], 0.3), "{d:?}");
        assert!(close(&d["rescues_per_day"], -20.0 / 3.0), "{d:?}");
        assert!(close(&d["self_dock_rate_gain_per_h"], 0.0), "{d:?}");
        let e = &d["self_docks_per_alive_h"];
        assert!(e.low < 0.3 && e.high > 0.3, "{e:?}");
        // No difference at all in the gain: no number of seeds finds it.
        assert_eq!(
            paired[0].power["self_dock_rate_gain_per_h"].seeds_needed,
            None
        );
    }

    #[test]
    fn power_sizes_the_next_sweep_by_the_measured_spread() {
        // Mean 1, sd 1 over 5 seeds: (2.776 + 0.941) · 1 / √5.
        let d = [0.0, 0.0, 1.0, 2.0, 2.0];
        let sd = 1.0;
        let p = Power::of(&d).expect("five seeds");
        assert!(
            (p.detectable - 3.717 * sd / 5f64.sqrt()).abs() < 1e-9,
            "{p:?}"
        );
        // The observed difference of 1 is below what five seeds detect, so
        // it needs more; the found size is the first that is enough.
        let m = p.seeds_needed.expect("a nonzero difference");
        let smallest = |m: usize| power_quantiles(m - 1) * sd / (m as f64).sqrt();
        assert!(m > 5 && smallest(m) <= 1.0 && smallest(m - 1) > 1.0, "{m}");
        // A larger effect on the same spread needs fewer seeds; a tiny one, more than searched.
        let big: Vec<f64> = d.iter().map(|x| x + 3.0).collect();
        assert!(Power::of(&big).and_then(|p| p.seeds_needed).expect("big") < m);
        let tiny: Vec<f64> = d.iter().map(|x| x - 1.0 + 1e-4).collect();
        assert_eq!(Power::of(&tiny).expect("five").seeds_needed, None);
        assert_eq!(Power::of(&[1.0]), None);
    }

    #[test]
    fn learning_curves_have_day_bins_for_long_lives_and_four_bins_for_short_ones() {
        assert_eq!(curve_bin_h(72.0), 24);
        assert_eq!(curve_bin_h(240.0), 24);
        assert_eq!(curve_bin_h(24.0), 6);
        assert_eq!(curve_bin_h(12.0), 3);
        assert_eq!(curve_bin_h(0.01), 1);
    }

    #[test]
    fn divergence_is_zero_for_identical_probes_and_grows_with_difference() {
        let a = [0.5f32, 0.5, 0.5];
        let b = [0.5f32, 0.7, 0.9];
        assert_eq!(divergences(&[&a, &a]), [0.0, 0.0]);
        let d = divergences(&[&a, &b]);
        assert!((d[0] - 0.2).abs() < 1e-6, "{d:?}");
        assert!(divergences(&[&a]).is_empty());
    }
}
