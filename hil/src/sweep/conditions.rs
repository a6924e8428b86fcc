//! Conditions: named sets of scenario overrides. The built-in ones are the
//! ablation table's rows: each switches off one mechanism the earlier
//! study found to matter, plus two observer-side comparators that are not
//! the organism at all (an upper and a lower bound).

/// A named set of scenario overrides (dotted keys, see [`super::file`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// Its name in tables and file names.
    pub name: String,
    /// What it changes.
    pub set: toml::Table,
}

impl Condition {
    /// The organism as built: no overrides.
    pub fn full() -> Condition {
        Condition {
            name: "full".into(),
            set: toml::Table::new(),
        }
    }
}

/// The built-in conditions: name, what they change, and why the row is
/// in the table.
const TABLE: [(&str, &str, &str); 18] = [
    ("full", "", "the organism as built"),
    (
        "no-noise",
        "organism.ablations.no_noise = true",
        "no exploration noise at all",
    ),
    (
        "no-persistence",
        "organism.params.persistence = 0.0",
        "no AR(1) momentum toward the drift vector",
    ),
    (
        "one-step-credit",
        "organism.params.trace_lambda = 0.0",
        "eligibility traces cut to the last tick",
    ),
    (
        "frozen-contingencies",
        "organism.ablations.frozen_contingencies = true",
        "the contingency memory never learns",
    ),
    (
        "no-spatial-memory",
        "organism.ablations.cleared_spatial = true",
        "place values cleared every tick",
    ),
    (
        "flat-drives",
        "organism.ablations.flat_drives = true",
        "every drive reads zero",
    ),
    (
        "energy-decoupled",
        "organism.ablations.energy_decoupled = true",
        "the battery does not reach the energy variable",
    ),
    (
        "no-biases",
        "organism.params.contingency_bias = 0.0\norganism.params.spatial_bias = 0.0",
        "learning may go on but never steers: contingency and spatial biases off",
    ),
    (
        "no-trend-stay",
        "organism.ablations.no_trend_stay = true",
        "noise ignores the drives' trends: no staying while it gets better",
    ),
    (
        "no-critic",
        "organism.ablations.no_critic = true",
        "contingencies credited by the raw drive change, no place-value critic",
    ),
    (
        "no-taxis",
        "organism.ablations.no_taxis = true",
        "no learned taxis: the mirrored-pair actor neither steers nor learns",
    ),
    (
        "taxis-learns-fed",
        "organism.params.taxis_keep = 0.0",
        "the taxis actor learns on the charger too: no pause while fed",
    ),
    (
        "lures-masked",
        "organism.ablations.masked_channels = [\"ir_l\", \"ir_r\", \"rf_rssi\", \"light_l\", \"light_r\"]",
        "the dock's lures (IR, RF, light) read mid-range: no gradient to follow",
    ),
    (
        "forget-at-brownout",
        "organism.ablations.forget_at_brownout = true",
        "no persistence across brownouts: the snapshot is lost with RAM",
    ),
    (
        "forget-learned-at-brownout",
        "organism.ablations.forget_learned_at_brownout = true",
        "what it learned is lost at each brownout; the body (age, gauge) is kept",
    ),
    (
        "axis-docker",
        "run.controller = \"axis-docker\"",
        "NOT the organism: a scripted beam-following docker (upper bound)",
    ),
    (
        "random-walk",
        "run.controller = \"random-walk\"",
        "NOT the organism: a seeded random walk (lower bound)",
    ),
];

/// Names of the built-in conditions, for messages.
pub const BUILT_IN: [&str; TABLE.len()] = {
    let mut names = [""; TABLE.len()];
    let mut i = 0;
    while i < TABLE.len() {
        names[i] = TABLE[i].0;
        i += 1;
    }
    names
};

/// The built-in condition `name`, if there is one.
pub fn built_in(name: &str) -> Option<Condition> {
    let (_, set, _) = TABLE.iter().find(|(n, _, _)| *n == name)?;
    let table: toml::Table = toml::from_str(set).ok()?;
    Some(Condition {
        name: name.into(),
        set: table,
    })
}

/// What a built-in condition is for, or `None` for a user's own.
pub fn describe(name: &str) -> Option<&'static str> {
    TABLE
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, _, d)| *d)
}

/// Whether the condition's runs are driven by an observer-side comparator
/// rather than the organism.
pub fn is_comparator(name: &str) -> bool {
    describe(name).is_some_and(|d| d.starts_with("NOT the organism"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_parses_and_only_full_is_empty() {
        for name in BUILT_IN {
            let c = built_in(name).unwrap_or_else(|| panic!("{name} does not parse"));
            assert_eq!(c.set.is_empty(), name == "full", "{name}");
        }
        assert!(built_in("no-such").is_none());
        assert!(is_comparator("random-walk") && !is_comparator("no-noise"));
    }
}
