//! The sweep's runs: the product conditions × axis values × seeds, in a
//! fixed order, each with a stable id and its own scenario text.
//!
//! Invariants: the plan depends on the sweep file and the base scenario
//! alone; a run's index, id and scenario never depend on the shard, the
//! job count or which runs are already done.

use super::SweepError;
use super::file::SweepFile;

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedRun {
    /// Position in the whole sweep's order.
    pub index: usize,
    /// `condition[,key=value...],seed=N`: unique, and a file name.
    pub id: String,
    /// The condition's name.
    pub condition: String,
    /// Each axis key with the value of this run, as TOML text.
    pub axes: Vec<(String, String)>,
    /// The scenario seed.
    pub seed: u64,
    /// The base scenario with every override applied, as TOML.
    pub scenario_toml: String,
}

/// A shard `i/n` (1-based): the runs whose index is `i - 1` modulo `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1..=count.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Reads `i/n`.
    ///
    /// # Errors
    ///
    /// A message naming the text that is not `i/n` with `1 <= i <= n`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text:?} is not a shard i/n with 1 <= i <= n");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether run `index` belongs to this shard. Round-robin, so every
    /// shard gets a share of every condition.
    pub fn takes(&self, index: usize) -> bool {
        index % self.count == self.index - 1
    }
}

/// Sets `value` at the dotted `key` of `table`, creating tables on the way;
/// a table value merges into an existing table key by key.
pub fn set_path(table: &mut toml::Table, key: &str, value: &toml::Value) -> Result<(), String> {
    let mut parts = key.split('.');
    let last = parts.next_back().unwrap_or(key);
    let mut here = table;
    for part in parts {
        let next = here
            .entry(part)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = next
            .as_table_mut()
            .ok_or_else(|| format!("`{key}`: `{part}` is a value, not a table"))?;
    }
    match (here.get_mut(last), value) {
        (Some(toml::Value::Table(existing)), toml::Value::Table(new)) => merge(existing, new),
        _ => {
            here.insert(last.to_owned(), value.clone());
            Ok(())
        }
    }
}

/// Applies every key of `overrides` to `table` (see [`set_path`]).
fn merge(table: &mut toml::Table, overrides: &toml::Table) -> Result<(), String> {
    overrides
        .iter()
        .try_for_each(|(k, v)| set_path(table, k, v))
}

/// A value as a short text for ids and tables (`0.36`, `"caretaker"`).
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Characters kept in ids; the rest become `_`, so an id is a file name.
fn file_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.=,".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Every run of `sweep` over the base scenario text `base`, in order:
/// conditions outermost, then axes (the first slowest), seeds innermost.
///
/// # Errors
///
/// [`SweepError::Invalid`] if the base is not TOML or an override cannot
/// be placed (a key through a value). That a run's scenario is valid is
/// checked when it runs.
pub fn plan(sweep: &SweepFile, base: &str) -> Result<Vec<PlannedRun>, SweepError> {
    let invalid = |key: &str, message: String| SweepError::Invalid {
        path: sweep.scenario.clone(),
        key: key.to_owned(),
        message,
        hint: "the sweep's keys are dotted paths into the scenario's tables".into(),
    };
    let mut common: toml::Table = toml::from_str(base).map_err(|e| invalid("", e.to_string()))?;
    merge(&mut common, &sweep.set).map_err(|m| invalid("sweep.set", m))?;
    if let Some(d) = sweep.duration_s {
        set_path(&mut common, "run.duration_s", &toml::Value::Float(d))
            .map_err(|m| invalid("sweep.duration_s", m))?;
    }
    // Every combination of axis values, first axis slowest.
    let mut combos: Vec<Vec<usize>> = vec![Vec::new()];
    for axis in &sweep.axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                (0..axis.values.len()).map(move |i| {
                    let mut c = c.clone();
                    c.push(i);
                    c
                })
            })
            .collect();
    }
    let mut runs = Vec::new();
    for condition in &sweep.conditions {
        let mut with_condition = common.clone();
        merge(&mut with_condition, &condition.set)
            .map_err(|m| invalid(&format!("condition {}", condition.name), m))?;
        for combo in &combos {
            let mut table = with_condition.clone();
            let mut axes = Vec::new();
            for (axis, &i) in sweep.axes.iter().zip(combo) {
                let value = &axis.values[i];
                set_path(&mut table, &axis.key, value).map_err(|m| invalid(&axis.key, m))?;
                axes.push((axis.key.clone(), value_text(value)));
            }
            for &seed in &sweep.seeds {
                let mut table = table.clone();
                let seed_value = i64::try_from(seed)
                    .map_err(|_| invalid("sweep.seeds", format!("{seed} is above 2^63")))?;
                set_path(&mut table, "run.seed", &toml::Value::Integer(seed_value))
                    .map_err(|m| invalid("run.seed", m))?;
                let mut id = condition.name.clone();
                for (k, v) in &axes {
                    id.push_str(&format!(",{k}={v}"));
                }
                id.push_str(&format!(",seed={seed}"));
                runs.push(PlannedRun {
                    index: runs.len(),
                    id: file_safe(&id),
                    condition: condition.name.clone(),
                    axes: axes.clone(),
                    seed,
                    scenario_toml: toml::to_string(&table)
                        .map_err(|e| invalid("", e.to_string()))?,
                });
            }
        }
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn sweep(text: &str) -> SweepFile {
        SweepFile::parse(text, Path::new("s.toml")).expect("valid sweep")
    }

    #[test]
    fn runs_are_the_product_in_order_with_overrides_applied() {
        let s = sweep(
            "[sweep]\nscenario = \"a.toml\"\nseeds = [1, 2]\nduration_s = 30\n\
             conditions = [\"full\", \"no-noise\"]\n\
             [sweep.set]\n\"run.physics_hz\" = 120\n\
             [[axes]]\nkey = \"world.dock.mouth_width_m\"\nvalues = [0.3, 0.4]\n",
        );
        let runs = plan(&s, "[run]\ntick_hz = 20\n").expect("plans");
        assert_eq!(runs.len(), 8);
        assert_eq!(
            runs[0].id, "full,world.dock.mouth_width_m=0.3,seed=1",
            "{runs:#?}"
        );
        assert_eq!(runs[7].id, "no-noise,world.dock.mouth_width_m=0.4,seed=2");
        let t: toml::Table = toml::from_str(&runs[7].scenario_toml).expect("TOML");
        assert_eq!(t["run"]["physics_hz"].as_integer(), Some(120));
        assert_eq!(t["run"]["tick_hz"].as_integer(), Some(20));
        assert_eq!(t["run"]["seed"].as_integer(), Some(2));
        assert_eq!(t["run"]["duration_s"].as_float(), Some(30.0));
        assert_eq!(t["world"]["dock"]["mouth_width_m"].as_float(), Some(0.4));
        assert_eq!(t["organism"]["ablations"]["no_noise"].as_bool(), Some(true));
        let ids: std::collections::BTreeSet<_> = runs.iter().map(|r| &r.id).collect();
        assert_eq!(ids.len(), runs.len());
    }

    #[test]
    fn shards_partition_the_runs() {
        for count in 1..6 {
            let mut taken = vec![0; 20];
            for index in 1..=count {
                let shard = Shard::parse(&format!("{index}/{count}")).expect("valid");
                for (i, t) in taken.iter_mut().enumerate() {
                    *t += usize::from(shard.takes(i));
                }
            }
            assert!(taken.iter().all(|t| *t == 1), "{count}: {taken:?}");
        }
        for bad in ["0/3", "4/3", "1", "a/b", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn an_override_through_a_value_is_an_error_naming_the_key() {
        let s = sweep(
            "[sweep]\nscenario = \"a.toml\"\nseeds = [1]\n[sweep.set]\n\"run.tick_hz.x\" = 1\n",
        );
        match plan(&s, "[run]\ntick_hz = 20\n") {
            Err(SweepError::Invalid { key, message, .. }) => {
                assert_eq!(key, "sweep.set");
                assert!(message.contains("run.tick_hz.x"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }
}
