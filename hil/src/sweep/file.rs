//! `SWEEP.toml`: a base scenario, the seeds, the conditions and the axes
//! whose product is the sweep's runs.
//!
//! ```toml
//! [sweep]
//! name = "emergence"                    # default: the file stem
//! scenario = "../scenarios/first-life.toml"   # relative to this file
//! seeds = { first = 1, count = 4 }      # or a list: seeds = [1, 2, 3]
//! duration_s = 86400
//! rescue = { kind = "caretaker", after_s = 600 }
//! conditions = ["full", "no-noise", { name = "dim-lure", set = { "world.dock.lures.led_intensity_cd" = 2.0 } }]
//!
//! [sweep.set]                           # applied to every run
//! "run.physics_hz" = 120
//!
//! [[axes]]                              # any scenario key, over a list ...
//! key = "world.dock.mouth_width_m"
//! values = [0.36, 0.46]
//! [[axes]]                              # ... or a grid
//! key = "run.physics_hz"
//! grid = { from = 120, to = 240, steps = 2 }
//!
//! [history]                             # the matched-environment probe
//! probe_s = 120
//!
//! [homing]                              # after each life: hungry and far
//! trial_s = 900                         # from the dock, does it come back?
//! initial_soc = 0.35
//! starts = [{ x_m = 1.1, y_m = -1.1, yaw_deg = 90.0 }]
//! forget = ["contingencies", "places"]  # the forgotten arm's stores (default all three)
//! ```
//!
//! Keys in `set` tables are dotted paths into the scenario (`"a.b.c" = v`,
//! or nested tables); a condition's `set` applies after `[sweep.set]`, an
//! axis value after both. Whether the result is a valid scenario is
//! checked per run, so one bad combination becomes one failed row.

use std::path::{Path, PathBuf};

use emergent_firmware::organism::Learned;
use serde::Deserialize;

use super::SweepError;
use super::conditions::{self, Condition};

/// Runs per sweep above which a file is refused as a likely typo.
const MAX_RUNS: usize = 1_000_000;

/// A checked sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepFile {
    /// `[sweep].name`, default the file stem.
    pub name: String,
    /// The base scenario, resolved against the sweep file's folder.
    pub scenario: PathBuf,
    /// Seeds, in order.
    pub seeds: Vec<u64>,
    /// Overrides of the scenario's length, simulated seconds.
    pub duration_s: Option<f64>,
    /// Overrides applied to every run (`[sweep.set]` and `[sweep.rescue]`).
    pub set: toml::Table,
    /// Conditions, in order.
    pub conditions: Vec<Condition>,
    /// Axes, in order; each a key and its values.
    pub axes: Vec<Axis>,
    /// The history probe, if asked for.
    pub history: Option<History>,
    /// The homing trials, if asked for.
    pub homing: Option<Homing>,
}

/// The homing trials, which measure whether a life learned its way back:
/// after its life, each individual is put at each start pose, hungry, with
/// no caretaker, on the same trial seed three times: with its life, with
/// its life but its learning forgotten, and as a newborn. A trial comes home when the robot docks itself (reaches the
/// pins from more than 1 m and holds them 60 s) before `trial_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct Homing {
    /// Length of each trial, simulated seconds.
    pub trial_s: f64,
    /// Charge at the start of each trial (below the hunger onset).
    pub initial_soc: f64,
    /// The start poses, one trial each.
    pub starts: Vec<Start>,
    /// What the forgotten arm forgets: every store by default, or some,
    /// to tell which store the homing lives in.
    pub forget: Learned,
}

/// A store a life learns in, as `[homing].forget` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Store {
    Contingencies,
    Places,
    Taxis,
}

/// A trial's start pose, as `[world.robot.start]` spells it.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Metres east of the room's centre.
    pub x_m: f64,
    /// Metres north of the room's centre.
    pub y_m: f64,
    /// Heading, degrees counter-clockwise from east.
    pub yaw_deg: f64,
}

/// Start poses per homing test at most.
const MAX_STARTS: usize = 64;

/// One swept scenario key.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Dotted path into the scenario.
    pub key: String,
    /// The values it takes.
    pub values: Vec<toml::Value>,
}

/// The matched-environment probe that measures history dependence: after
/// its life, each individual is put at the base scenario's start pose in
/// the base world, with the same probe seed and its noise switched off,
/// and its actions are recorded for `probe_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct History {
    /// Length of the probe, simulated seconds.
    pub probe_s: f64,
    /// The probe world's seed, the same for every individual.
    pub seed: u64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    sweep: RawHeader,
    #[serde(default)]
    axes: Vec<RawAxis>,
    history: Option<RawHistory>,
    homing: Option<RawHoming>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHoming {
    trial_s: f64,
    initial_soc: f64,
    starts: Vec<Start>,
    forget: Option<Vec<Store>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeader {
    name: Option<String>,
    scenario: PathBuf,
    seeds: RawSeeds,
    duration_s: Option<f64>,
    rescue: Option<toml::Table>,
    #[serde(default)]
    conditions: Vec<RawCondition>,
    #[serde(default)]
    set: toml::Table,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawSeeds {
    List(Vec<u64>),
    Range { first: u64, count: u32 },
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawCondition {
    BuiltIn(String),
    Custom {
        name: String,
        #[serde(default)]
        set: toml::Table,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    key: String,
    values: Option<Vec<toml::Value>>,
    grid: Option<Grid>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Grid {
    from: f64,
    to: f64,
    steps: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHistory {
    #[serde(default = "default_probe_s")]
    probe_s: f64,
    #[serde(default = "default_probe_seed")]
    seed: u64,
}

fn default_probe_s() -> f64 {
    120.0
}

fn default_probe_seed() -> u64 {
    1_000_003
}

impl SweepFile {
    /// Reads and checks the sweep at `path`.
    ///
    /// # Errors
    ///
    /// [`SweepError::Read`] or [`SweepError::Invalid`] naming the key.
    pub fn load(path: &Path) -> Result<SweepFile, SweepError> {
        let text = crate::input_file::read_text(path).map_err(|source| SweepError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        SweepFile::parse(&text, path)
    }

    /// Checks a sweep given as text; `path` names it and anchors the
    /// scenario's relative path.
    ///
    /// # Errors
    ///
    /// [`SweepError::Invalid`] naming the key at fault.
    pub fn parse(text: &str, path: &Path) -> Result<SweepFile, SweepError> {
        let invalid = |key: &str, message: String, hint: &str| SweepError::Invalid {
            path: path.to_path_buf(),
            key: key.to_owned(),
            message,
            hint: hint.to_owned(),
        };
        let raw: RawFile = toml::from_str(text).map_err(|e| {
            invalid(
                "",
                e.to_string().trim_end().to_owned(),
                "the format is in the README (Experiments at scale) and sweeps/emergence.toml",
            )
        })?;
        let h = raw.sweep;
        let name = h
            .name
            .or_else(|| path.file_stem().and_then(|s| s.to_str()).map(str::to_owned))
            .unwrap_or_else(|| "sweep".into());
        let seeds = match h.seeds {
            RawSeeds::List(list) => list,
            RawSeeds::Range { first, count } => (0..u64::from(count))
                .map(|i| first.saturating_add(i))
                .collect(),
        };
        if seeds.is_empty() {
            return Err(invalid(
                "sweep.seeds",
                "no seeds".into(),
                "give at least one, e.g. seeds = { first = 1, count = 3 }",
            ));
        }
        if let Some(d) = h.duration_s.filter(|d| !d.is_finite() || *d <= 0.0) {
            return Err(invalid(
                "sweep.duration_s",
                format!("{d} is not a positive length"),
                "simulated seconds, e.g. duration_s = 86400 for a day",
            ));
        }
        let mut set = h.set;
        if let Some(rescue) = h.rescue {
            set.insert("rescue".into(), toml::Value::Table(rescue));
        }
        let mut conds = Vec::new();
        for (i, c) in h.conditions.into_iter().enumerate() {
            let condition = match c {
                RawCondition::BuiltIn(name) => conditions::built_in(&name).ok_or_else(|| {
                    invalid(
                        &format!("sweep.conditions[{i}]"),
                        format!("`{name}` is no built-in condition"),
                        &format!(
                            "built in: {}; or write {{ name = \"...\", set = {{ ... }} }}",
                            conditions::BUILT_IN.join(", ")
                        ),
                    )
                })?,
                RawCondition::Custom { name, set } => Condition { name, set },
            };
            if !usable_name(&condition.name) {
                return Err(invalid(
                    &format!("sweep.conditions[{i}].name"),
                    format!("{:?} is not a usable name", condition.name),
                    "names appear in file names: letters, digits, `-`, `_`",
                ));
            }
            if conds.iter().any(|c: &Condition| c.name == condition.name) {
                return Err(invalid(
                    &format!("sweep.conditions[{i}].name"),
                    format!("`{}` is named twice", condition.name),
                    "give each condition its own name",
                ));
            }
            conds.push(condition);
        }
        if conds.is_empty() {
            conds.push(Condition::full());
        }
        let mut axes = Vec::new();
        for (i, a) in raw.axes.into_iter().enumerate() {
            let at = format!("axes[{i}]");
            let values = match (a.values, a.grid) {
                (Some(v), None) if !v.is_empty() => v,
                (None, Some(g)) => grid(&g).ok_or_else(|| {
                    invalid(
                        &format!("{at}.grid"),
                        format!("from {} to {} in {} steps is no grid", g.from, g.to, g.steps),
                        "finite ends and 1..=1000 steps, e.g. grid = { from = 0.3, to = 0.6, steps = 4 }",
                    )
                })?,
                _ => {
                    return Err(invalid(
                        &at,
                        format!("axis `{}` needs `values` or `grid`, not both or none", a.key),
                        "values = [0.36, 0.46] or grid = { from = 0.3, to = 0.6, steps = 4 }",
                    ));
                }
            };
            if a.key.is_empty() || a.key.split('.').any(str::is_empty) {
                return Err(invalid(
                    &format!("{at}.key"),
                    format!("{:?} is not a dotted scenario key", a.key),
                    "e.g. key = \"world.dock.mouth_width_m\"",
                ));
            }
            axes.push(Axis { key: a.key, values });
        }
        let runs = axes
            .iter()
            .map(|a| a.values.len())
            .try_fold(seeds.len() * conds.len(), usize::checked_mul)
            .filter(|n| *n <= MAX_RUNS);
        if runs.is_none() {
            return Err(invalid(
                "axes",
                format!("the sweep would have more than {MAX_RUNS} runs"),
                "split it into several sweeps",
            ));
        }
        let history = match raw.history {
            Some(RawHistory { probe_s, seed }) if probe_s.is_finite() && probe_s > 0.0 => {
                Some(History { probe_s, seed })
            }
            Some(RawHistory { probe_s, .. }) => {
                return Err(invalid(
                    "history.probe_s",
                    format!("{probe_s} is not a positive length"),
                    "simulated seconds, e.g. probe_s = 120",
                ));
            }
            None => None,
        };
        let homing = raw.homing.map(|h| homing(h, invalid)).transpose()?;
        let folder = path.parent().unwrap_or(Path::new("."));
        Ok(SweepFile {
            name,
            scenario: folder.join(h.scenario),
            seeds,
            duration_s: h.duration_s,
            set,
            conditions: conds,
            axes,
            history,
            homing,
        })
    }
}

/// Checks `[homing]`.
fn homing(
    h: RawHoming,
    invalid: impl Fn(&str, String, &str) -> SweepError,
) -> Result<Homing, SweepError> {
    if !(h.trial_s.is_finite() && h.trial_s > 0.0) {
        return Err(invalid(
            "homing.trial_s",
            format!("{} is not a positive length", h.trial_s),
            "simulated seconds, e.g. trial_s = 900",
        ));
    }
    if !(h.initial_soc > 0.0 && h.initial_soc <= 1.0) {
        return Err(invalid(
            "homing.initial_soc",
            format!("{} is not a charge in (0, 1]", h.initial_soc),
            "below the organism's hunger onset, e.g. initial_soc = 0.35",
        ));
    }
    if h.starts.is_empty() || h.starts.len() > MAX_STARTS {
        return Err(invalid(
            "homing.starts",
            format!("{} start poses", h.starts.len()),
            "1 to 64 poses, e.g. starts = [{ x_m = 1.1, y_m = -1.1, yaw_deg = 90.0 }]",
        ));
    }
    if let Some(i) = h
        .starts
        .iter()
        .position(|s| ![s.x_m, s.y_m, s.yaw_deg].iter().all(|v| v.is_finite()))
    {
        return Err(invalid(
            &format!("homing.starts[{i}]"),
            "a coordinate is not a finite number".into(),
            "metres and degrees",
        ));
    }
    let forget = match h.forget.as_deref() {
        None => Learned::ALL,
        Some([]) => {
            return Err(invalid(
                "homing.forget",
                "forgets nothing, which is the lived arm again".into(),
                "some of \"contingencies\", \"places\", \"taxis\", or leave it out for all three",
            ));
        }
        Some(stores) => Learned {
            contingencies: stores.contains(&Store::Contingencies),
            places: stores.contains(&Store::Places),
            taxis: stores.contains(&Store::Taxis),
        },
    };
    Ok(Homing {
        trial_s: h.trial_s,
        initial_soc: h.initial_soc,
        starts: h.starts,
        forget,
    })
}

fn usable_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// `steps` values from `from` to `to`, ends included; integers stay
/// integers when both ends and the step are whole.
fn grid(g: &Grid) -> Option<Vec<toml::Value>> {
    if !g.from.is_finite() || !g.to.is_finite() || !(1..=1000).contains(&g.steps) {
        return None;
    }
    let n = g.steps;
    let step = if n > 1 {
        (g.to - g.from) / f64::from(n - 1)
    } else {
        0.0
    };
    let whole = |v: f64| v.fract() == 0.0 && v.abs() < 9e15;
    let integral = whole(g.from) && whole(step);
    Some(
        (0..n)
            .map(|i| {
                let v = g.from + step * f64::from(i);
                if integral {
                    toml::Value::Integer(v as i64)
                } else {
                    toml::Value::Float(v)
                }
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SweepFile, SweepError> {
        SweepFile::parse(text, Path::new("sweeps/test.toml"))
    }

    #[test]
    fn a_minimal_sweep_has_the_full_condition_and_resolves_the_scenario_path() {
        let s =
            parse("[sweep]\nscenario = \"../scenarios/a.toml\"\nseeds = [3, 4]\n").expect("valid");
        assert_eq!(s.name, "test");
        assert_eq!(s.scenario, Path::new("sweeps/../scenarios/a.toml"));
        assert_eq!(s.seeds, [3, 4]);
        assert_eq!(s.conditions, [Condition::full()]);
    }

    #[test]
    fn seed_ranges_grids_and_built_ins_expand() {
        let s = parse(
            "[sweep]\nscenario = \"a.toml\"\nseeds = { first = 5, count = 3 }\n\
             conditions = [\"full\", \"no-noise\", { name = \"x\", set = { \"a.b\" = 1 } }]\n\
             [[axes]]\nkey = \"run.physics_hz\"\ngrid = { from = 120, to = 240, steps = 3 }\n",
        )
        .expect("valid");
        assert_eq!(s.seeds, [5, 6, 7]);
        let names: Vec<_> = s.conditions.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["full", "no-noise", "x"]);
        assert_eq!(s.axes[0].values, [120, 180, 240].map(toml::Value::Integer));
    }

    #[test]
    fn bad_files_name_the_key_at_fault() {
        let cases = [
            ("[sweep]\nscenario = \"a\"\nseeds = []\n", "sweep.seeds"),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\nconditions = [\"no-nose\"]\n",
                "sweep.conditions[0]",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[[axes]]\nkey = \"x\"\n",
                "axes[0]",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\nduration_s = -1\n",
                "sweep.duration_s",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[history]\nprobe_s = 0\n",
                "history.probe_s",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[homing]\ntrial_s = 60\ninitial_soc = 0.3\nstarts = []\n",
                "homing.starts",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[homing]\ntrial_s = 60\ninitial_soc = 1.5\nstarts = [{ x_m = 0, y_m = 0, yaw_deg = 0 }]\n",
                "homing.initial_soc",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[homing]\ntrial_s = 0\ninitial_soc = 0.3\nstarts = [{ x_m = 0, y_m = 0, yaw_deg = 0 }]\n",
                "homing.trial_s",
            ),
            (
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[homing]\ntrial_s = 60\ninitial_soc = 0.3\nstarts = [{ x_m = 0, y_m = 0, yaw_deg = 0 }]\nforget = []\n",
                "homing.forget",
            ),
            ("[sweep]\nscenario = \"a\"\nseeds = [1]\nsede = 2\n", ""),
        ];
        for (text, key) in cases {
            match parse(text) {
                Err(SweepError::Invalid { key: k, .. }) => assert_eq!(k, key, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_forgotten_arm_forgets_every_store_unless_told_which() {
        let homing = |forget: &str| {
            parse(&format!(
                "[sweep]\nscenario = \"a\"\nseeds = [1]\n[homing]\ntrial_s = 60\ninitial_soc = 0.3\n\
                 starts = [{{ x_m = 0, y_m = 0, yaw_deg = 0 }}]\n{forget}"
            ))
            .map(|s| s.homing.expect("homing").forget)
        };
        assert_eq!(homing("").expect("valid"), Learned::ALL);
        assert_eq!(
            homing("forget = [\"contingencies\", \"places\"]\n").expect("valid"),
            Learned {
                taxis: false,
                ..Learned::ALL
            }
        );
        let err = homing("forget = [\"habits\"]\n").expect_err("no such store");
        assert!(err.to_string().contains("habits"), "{err}");
    }
}
