//! Scenarios: one TOML file describing a run: its clocks and seed, the
//! world, the body the firmware gets, the organism's numbers, the rescue
//! policy, timed perturbations and the expectations to check.
//!
//! ```toml
//! [run]
//! name = "short"            # default: the file stem
//! seed = 7                  # every random stream derives from it (scenario_stream_seed)
//! duration_s = 60
//! tick_hz = 20              # 15..=30
//! physics_hz = 240          # a multiple of tick_hz
//! snapshot_every_s = 60
//!
//! [world.power]             # the twin's WorldConfig, defaults for the rest
//! initial_soc = 0.35
//!
//! [body]                    # default: every reference channel, reference order
//! sensors = ["battery_mv", "battery_ma", "range_f", "light_l", "light_r"]
//!
//! [organism.params]         # overrides of OrganismParams::DEFAULT
//! persistence = 0.97
//! [organism.ablations]
//! masked_channels = ["light_r"]
//!
//! [rescue]                  # none | caretaker | battery_swap
//! kind = "caretaker"
//! after_s = 600
//!
//! [[perturbations]]
//! at_s = 30
//! action = "set_soc"
//! soc = 0.1
//!
//! [[expectations]]
//! name = "charge stays physical"
//! rule = "always truth.soc >= 0"
//! ```
//!
//! What it must not know: how a run is driven or recorded; it produces
//! plain data and the organism configuration, nothing else.
//!
//! Invariants: [`Scenario::parse`] never panics, whatever the text; every
//! error names the file, line, column and key at fault; an accepted
//! scenario is fully checked (names resolve, ranges hold, rules parse and
//! read only signals of its body); `Scenario::parse(&s.source, ..) == s`.

pub mod body;
pub(crate) mod document;
pub mod error;
mod faults;
pub mod organism;
pub mod perturbation;
pub mod rescue;
pub mod run;
pub mod seed;
mod world;

#[cfg(test)]
mod tests;

use std::path::Path;

use emergent_firmware::board::wiring::BoardWiring;
use emergent_firmware::organism::OrganismConfig;
use emergent_twin::world::WorldConfig;
use serde::Deserialize;

use crate::expectation::Expectation;
use crate::link::faults::FaultPlan;
use crate::signals::SignalNames;
use body::RawBody;
use document::{Document, Seg};
use error::list;
use organism::RawOrganism;
use run::RawRun;

pub use body::BodySpec;
pub use error::{InvalidValue, Location, ScenarioError};
pub use organism::{AfterBrownout, OrganismSpec};
pub use perturbation::{Perturbation, PerturbationAction};
pub use rescue::RescuePolicy;
pub use run::RunSpec;
pub use seed::{
    STREAM_FAULT, STREAM_ORGANISM, STREAM_PERTURBATION, STREAM_TWIN, scenario_stream_seed,
};

/// One named expectation of a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct ExpectationSpec {
    /// Its name in reports (unique within the scenario).
    pub name: String,
    /// The parsed rule.
    pub rule: Expectation,
    /// The robot whose run it checks, where its rule names one
    /// (`robot.<id>.truth.soc`, `summary.robots.<id>.rescues`); `None`
    /// checks every robot.
    pub robot: Option<String>,
}

impl ExpectationSpec {
    /// Whether it checks the run of the robot `id`.
    pub fn checks(&self, id: &str) -> bool {
        self.robot.as_deref().is_none_or(|r| r == id)
    }
}

/// `rule` with its robot prefixes taken out (`robot.<id>.` before a
/// signal, `robots.<id>.` after `summary.`), and the one robot they name;
/// `Err` with the ids if they name more than one.
fn robot_named(rule: &str) -> Result<(String, Option<String>), Vec<String>> {
    let id_char = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_';
    let mut ids: Vec<String> = Vec::new();
    let mut out = String::with_capacity(rule.len());
    let mut rest = rule;
    while !rest.is_empty() {
        let starts_word = out
            .chars()
            .next_back()
            .is_none_or(|c| !(id_char(c) || c == '.'));
        let prefix = if out.ends_with("summary.") && rest.starts_with("robots.") {
            Some("robots.")
        } else if starts_word && rest.starts_with("robot.") {
            Some("robot.")
        } else {
            None
        };
        if let Some(prefix) = prefix {
            let after = &rest[prefix.len()..];
            let len = after.find(|c: char| !id_char(c)).unwrap_or(after.len());
            if len > 0 && after[len..].starts_with('.') {
                let id = &after[..len];
                if !ids.iter().any(|i| i == id) {
                    ids.push(id.to_owned());
                }
                rest = &after[len + 1..];
                continue;
            }
        }
        let mut chars = rest.chars();
        if let Some(c) = chars.next() {
            out.push(c);
        }
        rest = chars.as_str();
    }
    match ids.len() {
        0 => Ok((out, None)),
        1 => Ok((out, ids.pop())),
        _ => Err(ids),
    }
}

/// A checked scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// `[run].name`, default the file stem.
    pub name: String,
    /// Seed, length and clocks.
    pub run: RunSpec,
    /// The twin's world; `physics.physics_hz` equals `run.physics_hz`.
    pub world: WorldConfig,
    /// The channels the firmware gets.
    pub body: BodySpec,
    /// Parameters and ablations.
    pub organism: OrganismSpec,
    /// What a caretaker does after a brownout.
    pub rescue: RescuePolicy,
    /// Timed changes, sorted by `at_s`.
    pub perturbations: Vec<Perturbation>,
    /// What the run must show.
    pub expectations: Vec<ExpectationSpec>,
    /// What the serial line does to the bytes (`[faults]`), if anything.
    pub faults: Option<FaultPlan>,
    /// The resolved scenario as TOML text (overrides applied, name and seed
    /// explicit): what a recording stores so the run can be repeated.
    pub source: String,
    /// Where it came from, for messages; not part of equality (a scenario
    /// re-read from a recording is the same scenario).
    pub origin: String,
}

impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.run == other.run
            && self.world == other.world
            && self.body == other.body
            && self.organism == other.organism
            && self.rescue == other.rescue
            && self.perturbations == other.perturbations
            && self.expectations == other.expectations
            && self.faults == other.faults
            && self.source == other.source
    }
}

/// The whole file as written; `perturbations` and `organism.params` are
/// read from the document itself so their errors can name each key.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    #[serde(default)]
    run: RawRun,
    #[serde(default)]
    world: WorldConfig,
    #[serde(default)]
    body: RawBody,
    #[serde(default)]
    organism: RawOrganism,
    #[serde(default)]
    rescue: RescuePolicy,
    #[serde(default)]
    #[allow(dead_code)]
    perturbations: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    expectations: Vec<RawExpectation>,
    faults: Option<faults::RawFaults>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExpectation {
    name: String,
    rule: String,
}

const RULE_HINT: &str = "rules read `always <cond>`, `eventually <cond> within [t0, t1]`, \
     `<cond> held for <dur>`, `<signal> rose for <dur> after <event>` or \
     `summary.<field> <op> <number>`; a <cond> is `<signal> <op> <number>` joined by and/or";

fn default_name(origin: &str) -> String {
    Path::new(origin)
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("scenario")
        .to_owned()
}

fn check_name(doc: &Document<'_>, name: &str) -> Result<(), ScenarioError> {
    let bad = name.is_empty()
        || name.trim() != name
        || name
            .chars()
            .any(|c| c.is_control() || c == '/' || c == '\\');
    if bad {
        return Err(doc
            .error(
                &[Seg::Key("run"), Seg::Key("name")],
                format!("{name:?} is not a usable name"),
            )
            .with_hint("names appear in file names and reports: use letters, digits, `-`, `_`"));
    }
    Ok(())
}

fn resolve_expectations(
    doc: &Document<'_>,
    raw: &[RawExpectation],
    names: &SignalNames,
    robots: &[String],
) -> Result<Vec<ExpectationSpec>, ScenarioError> {
    let mut out: Vec<ExpectationSpec> = Vec::with_capacity(raw.len());
    for (i, e) in raw.iter().enumerate() {
        let name_path = [Seg::Key("expectations"), Seg::Index(i), Seg::Key("name")];
        let rule_path = [Seg::Key("expectations"), Seg::Index(i), Seg::Key("rule")];
        if e.name.trim().is_empty() {
            return Err(doc
                .error(&name_path, "an expectation needs a name")
                .with_hint("name it for the report, e.g. name = \"charge stays physical\""));
        }
        if out.iter().any(|o| o.name == e.name) {
            return Err(doc
                .error(&name_path, format!("the name {:?} is used twice", e.name))
                .with_hint("give each expectation its own name"));
        }
        let (text, robot) = robot_named(&e.rule).map_err(|ids| {
            doc.error(
                &rule_path,
                format!(
                    "expectation {:?} names robots {}; a rule checks one robot's run",
                    e.name,
                    list(&ids)
                ),
            )
            .with_hint("write one expectation per robot")
        })?;
        if let Some(id) = &robot
            && !robots.contains(id)
        {
            return Err(doc
                .error(
                    &rule_path,
                    format!(
                        "expectation {:?} names robot `{id}`, which the world does not hold; robots: {}",
                        e.name,
                        list(robots)
                    ),
                )
                .with_hint("robots are named by [[world.robots]] ids (r1, r2… for world.population)"));
        }
        let rule = Expectation::parse(&text).map_err(|pe| {
            // Point at the character inside the string when it is written
            // plainly (no escapes), else at the string.
            let span = doc.span(&rule_path);
            let offset = span.map(|s| {
                let inner = s.start + 1;
                // A rule that names a robot was parsed without the name.
                let plain = robot.is_none()
                    && doc.text.get(inner..inner + e.rule.len()) == Some(e.rule.as_str());
                if plain { inner + pe.position } else { s.start }
            });
            ScenarioError::from(InvalidValue {
                at: doc.at_offset(offset),
                key: document::path_text(&rule_path),
                message: format!(
                    "expectation {:?}: at byte {} of the rule: {}",
                    e.name, pe.position, pe.message
                ),
                hint: Some(RULE_HINT.into()),
                source: Some(Box::new(pe.clone())),
            })
        })?;
        if let Some(unknown) = rule.signals().into_iter().find(|s| !names.knows(s)) {
            return Err(doc
                .error(
                    &rule_path,
                    format!(
                        "expectation {:?}: unknown signal `{unknown}`; valid: {}",
                        e.name,
                        names.all().join(", ")
                    ),
                )
                .with_hint(
                    "sensor and action names follow [body]; see hil::signals for the rest",
                ));
        }
        out.push(ExpectationSpec {
            name: e.name.clone(),
            rule,
            robot,
        });
    }
    Ok(out)
}

/// `text` re-written with `[run]` name, seed and duration explicit.
fn canonical_source(
    text: &str,
    origin: &str,
    name: &str,
    seed: u64,
    duration_s: f64,
) -> Result<String, ScenarioError> {
    let fail = |message: String| {
        ScenarioError::from(InvalidValue {
            at: Location {
                origin: origin.to_owned(),
                line_col: None,
            },
            key: "run".into(),
            message,
            hint: Some("the scenario could not be written back as TOML".into()),
            source: None,
        })
    };
    let mut table: toml::Table = toml::from_str(text).map_err(|e| fail(e.message().to_owned()))?;
    let seed = i64::try_from(seed).map_err(|_| fail(format!("seed {seed} does not fit TOML")))?;
    let run = table
        .entry("run")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(run) = run.as_table_mut() else {
        return Err(fail("[run] is not a table".into()));
    };
    run.insert("name".into(), toml::Value::String(name.to_owned()));
    run.insert("seed".into(), toml::Value::Integer(seed));
    run.insert("duration_s".into(), toml::Value::Float(duration_s));
    toml::to_string(&table).map_err(|e| fail(e.to_string()))
}

impl Scenario {
    /// Reads and checks the scenario at `path`.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Io`] if the file cannot be read, else as
    /// [`Scenario::parse`].
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let origin = path.display().to_string();
        let text = crate::input_file::read_text(path).map_err(|source| ScenarioError::Io {
            path: origin.clone(),
            source,
        })?;
        Scenario::parse(&text, &origin)
    }

    /// Checks a scenario given as text; `origin` names it in messages (a
    /// file name; its stem is the default name).
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] naming the first value at fault.
    pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let doc = Document::parse(text, origin)?;
        let raw = RawScenario::deserialize(toml::de::Deserializer::from(doc.root.clone()))
            .map_err(|e| {
                let m = e.message();
                let hint = if m.contains("unknown field") || m.contains("unknown variant") {
                    Some("check the spelling against the valid names listed")
                } else if m.contains("invalid type") {
                    Some("write the value as the type named (numbers unquoted, names in quotes)")
                } else if m.contains("missing field") {
                    Some("add the missing key to that table")
                } else {
                    None
                };
                let err = doc.serde_error(&[], e);
                match hint {
                    Some(h) => err.with_hint(h),
                    None => err,
                }
            })?;
        let name = raw.run.name.clone().unwrap_or_else(|| default_name(origin));
        check_name(&doc, &name)?;
        let run = raw.run.resolve(&doc)?;
        let world = world::resolve(&doc, raw.world, &run)?;
        let body = raw.body.resolve(&doc)?;
        let sensors = body.sensor_names();
        let organism = raw.organism.resolve(&doc, &sensors)?;
        if let Some(after_s) = raw.rescue.after_s()
            && (!after_s.is_finite() || after_s < 0.0)
        {
            return Err(doc
                .error(
                    &[Seg::Key("rescue"), Seg::Key("after_s")],
                    format!("{after_s} must be zero or more seconds"),
                )
                .with_hint("the caretaker's delay after a brownout, e.g. after_s = 600"));
        }
        let perturbations = perturbation::resolve(&doc, &world, &sensors)?;
        let names = SignalNames::new(sensors, body.actuator_names());
        let expectations =
            resolve_expectations(&doc, &raw.expectations, &names, &world.robot_ids())?;
        let faults = raw.faults.map(|f| f.resolve(&doc)).transpose()?;
        let source = canonical_source(text, origin, &name, run.seed, run.duration_s)?;
        Ok(Scenario {
            name,
            run,
            world,
            body,
            organism,
            rescue: raw.rescue,
            perturbations,
            expectations,
            faults,
            source,
            origin: origin.to_owned(),
        })
    }

    /// The same scenario with a different seed or length (the CLI's
    /// `--seed` and `--duration`); `source` follows.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError::Invalid`] on `run.seed` or `run.duration_s` if the
    /// value is out of range.
    pub fn with_overrides(
        self,
        seed: Option<u64>,
        duration_s: Option<f64>,
    ) -> Result<Scenario, ScenarioError> {
        let flag = |key: &str, message: String, hint: &str| {
            ScenarioError::from(InvalidValue {
                at: Location {
                    origin: self.origin.clone(),
                    line_col: None,
                },
                key: format!("run.{key}"),
                message,
                hint: Some(hint.into()),
                source: None,
            })
        };
        let seed = seed.unwrap_or(self.run.seed);
        run::check_seed(seed).map_err(|m| {
            flag(
                "seed",
                m,
                "pass --seed below 2^63 (TOML integers are signed)",
            )
        })?;
        let duration_s = duration_s.unwrap_or(self.run.duration_s);
        run::check_duration(duration_s, self.run.tick_hz).map_err(|m| {
            flag(
                "duration_s",
                m,
                "pass --duration in seconds, e.g. --duration 600",
            )
        })?;
        let text = canonical_source(&self.source, &self.origin, &self.name, seed, duration_s)?;
        Scenario::parse(&text, &self.origin)
    }

    /// The organism configuration for a build with maxima `S` and `A`: the
    /// reference body restricted and reordered per [`BodySpec`], the
    /// reference couplings re-indexed to it (rows on absent channels
    /// dropped), the parameters, the ablations, and the seed of the
    /// [`STREAM_ORGANISM`] stream.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError::Invalid`] on `body.sensors` or `body.actuators`
    /// if the body does not fit the build.
    pub fn config<const S: usize, const A: usize>(
        &self,
    ) -> Result<OrganismConfig<S, A>, ScenarioError> {
        let (chosen, full) = body::choose::<S, A>(&self.body, &self.origin)?;
        let mut config = OrganismConfig::<S, A>::empty();
        for row in body::couplings(&chosen, &full) {
            config.couplings.push(row).map_err(|_| {
                ScenarioError::from(InvalidValue {
                    at: Location {
                        origin: self.origin.clone(),
                        line_col: None,
                    },
                    key: "body".into(),
                    message: "more couplings than the coupling table holds".into(),
                    hint: None,
                    source: None,
                })
            })?;
        }
        // The board is built for the cell it carries: its gauge is
        // programmed with the cell's rated capacity and the tick rate, as
        // a designer sets them (a rating, not the cell's state).
        emergent_firmware::board::reference_couplings::fit_cell(
            &mut config.couplings,
            (f64::from(self.world.power.capacity_ah) * 1000.0).round() as u32,
            self.run.tick_hz,
        );
        config.schema = chosen.schema;
        config.params = self.organism.params.clone();
        config.ablations = self.organism.ablations;
        config.seed = scenario_stream_seed(self.run.seed, STREAM_ORGANISM);
        Ok(config)
    }

    /// [`Scenario::config`] for the robot numbered `k` of the world,
    /// named `id`: the first robot's organism draws the
    /// [`STREAM_ORGANISM`] stream, as the only robot does; every other's
    /// its own stream, named by its id.
    ///
    /// # Errors
    ///
    /// As [`Scenario::config`].
    pub fn robot_config<const S: usize, const A: usize>(
        &self,
        k: usize,
        id: &str,
    ) -> Result<OrganismConfig<S, A>, ScenarioError> {
        let mut config = self.config()?;
        if k > 0 {
            config.seed = scenario_stream_seed(self.run.seed, &format!("{STREAM_ORGANISM}/{id}"));
        }
        Ok(config)
    }

    /// The board wiring of the chosen body (reading and output per
    /// channel), index for index with [`Scenario::config`]'s schema.
    ///
    /// # Errors
    ///
    /// As [`Scenario::config`].
    pub fn wiring<const S: usize, const A: usize>(
        &self,
    ) -> Result<BoardWiring<S, A>, ScenarioError> {
        body::choose::<S, A>(&self.body, &self.origin).map(|(chosen, _)| chosen.wiring)
    }

    /// Every `summary.json` field the expectations read, each once: the CLI
    /// can check them against the summary's field list before a long run
    /// rather than fail at its end (this module does not know that list).
    pub fn summary_fields(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for f in self
            .expectations
            .iter()
            .flat_map(|e| e.rule.summary_fields())
        {
            if !out.contains(&f) {
                out.push(f);
            }
        }
        out
    }

    /// Sensor and actuator names of the resolved body, for expectations
    /// and recordings.
    pub fn signal_names(&self) -> SignalNames {
        SignalNames::new(self.body.sensor_names(), self.body.actuator_names())
    }
}
