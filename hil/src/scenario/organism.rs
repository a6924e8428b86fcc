//! The `[organism]` table: parameter overrides and ablation switches.
//!
//! What it does: starts from [`OrganismParams::DEFAULT`] and applies each
//! `[organism.params]` key (`persistence = 0.97`; bands as
//! `[organism.params.bands] energy = [0.5, 1.0]`; per-variable time
//! constants as `[organism.params.level_tau_ticks] energy = 40`), checking
//! each against its range; turns `[organism.ablations]` channel lists into
//! bitmasks over the resolved body order.
//!
//! What it must not know: what a parameter does to behaviour. Ranges here
//! only keep numbers meaningful (a fraction stays in 0..=1, a time
//! constant stays positive), they are not tuning advice.
//!
//! Invariants: every override is representable in Q16.16; an unknown key
//! is an error that lists the valid keys; masks only set bits of channels
//! the body has.

use emergent_firmware::fixed_point::Fx;
use emergent_firmware::organism::params::{Ablations, Band, FRACTION, OrganismParams, PARAMS, TAU};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeValue, ValueDeserializer};

use super::document::{Document, Seg};
use super::error::{ScenarioError, list};
use crate::signals::VARIABLES;

/// The organism's numbers and switches for a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OrganismSpec {
    /// Parameters: the defaults with the scenario's overrides.
    pub params: OrganismParams,
    /// Mechanisms switched off; channel masks index the resolved body.
    pub ablations: Ablations,
    /// What a boot after a power cut keeps of the life before it. A
    /// rig-side switch: the firmware's flash is what it drops.
    pub after_brownout: AfterBrownout,
}

/// What a boot after a brownout keeps of the life before it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AfterBrownout {
    /// Everything: the board resumes from its flash snapshot.
    #[default]
    Remembers,
    /// Nothing: a newborn life, as if the snapshot were lost with RAM
    /// (`forget_at_brownout`).
    ForgetsAll,
    /// The body (age, physiology, the fuel gauge's reading) but not what
    /// it learned (`forget_learned_at_brownout`): the control that tells a
    /// memory's worth from a body that must settle again.
    ForgetsLearned,
}

impl Default for OrganismSpec {
    fn default() -> Self {
        Self {
            params: OrganismParams::DEFAULT,
            ablations: Ablations::default(),
            after_brownout: AfterBrownout::Remembers,
        }
    }
}

/// `[organism]` as written; `params` is read from the document itself so
/// its errors can name each key.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOrganism {
    #[serde(default)]
    #[allow(dead_code)]
    params: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    ablations: RawAblations,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAblations {
    #[serde(default)]
    no_noise: bool,
    #[serde(default)]
    frozen_contingencies: bool,
    #[serde(default)]
    cleared_spatial: bool,
    #[serde(default)]
    flat_drives: bool,
    #[serde(default)]
    energy_decoupled: bool,
    #[serde(default)]
    no_trend_stay: bool,
    #[serde(default)]
    no_critic: bool,
    #[serde(default)]
    no_taxis: bool,
    #[serde(default)]
    forget_at_brownout: bool,
    #[serde(default)]
    forget_learned_at_brownout: bool,
    #[serde(default)]
    masked_channels: Vec<String>,
    #[serde(default)]
    randomised_channels: Vec<String>,
}

/// Keys `[organism.params]` accepts, for messages.
pub fn param_keys() -> Vec<&'static str> {
    let mut keys: Vec<&'static str> = PARAMS.iter().map(|p| p.key).collect();
    keys.extend(["unmatched_decay_factor", "bands", "level_tau_ticks"]);
    keys
}

fn number(
    doc: &Document<'_>,
    path: &[Seg<'_>],
    v: &Spanned<DeValue<'_>>,
) -> Result<f64, ScenarioError> {
    let n = f64::deserialize(ValueDeserializer::from(v.clone()))
        .map_err(|e| doc.serde_error(path, e))?;
    if !n.is_finite() {
        return Err(doc.error(path, format!("{n} is not a finite number")));
    }
    Ok(n)
}

fn in_range(
    doc: &Document<'_>,
    path: &[Seg<'_>],
    n: f64,
    (min, max): (Fx, Fx),
) -> Result<Fx, ScenarioError> {
    Fx::checked_from_num(n)
        .filter(|v| (min..=max).contains(v))
        .ok_or_else(|| {
            doc.error(path, format!("{n} is outside {min}..={max}"))
                .with_hint(format!("use a value between {min} and {max}"))
        })
}

fn variable_index(
    doc: &Document<'_>,
    path: &[Seg<'_>],
    name: &str,
) -> Result<usize, ScenarioError> {
    VARIABLES.iter().position(|v| *v == name).ok_or_else(|| {
        doc.error(
            path,
            format!(
                "unknown physiology variable `{name}`; valid: {}",
                list(&VARIABLES)
            ),
        )
    })
}

fn table<'a, 'i>(
    doc: &Document<'_>,
    path: &[Seg<'_>],
    v: &'a Spanned<DeValue<'i>>,
) -> Result<&'a toml::de::DeTable<'i>, ScenarioError> {
    match v.get_ref() {
        DeValue::Table(t) => Ok(t),
        other => Err(doc.error(
            path,
            format!(
                "expected a table of per-variable values, found a {}",
                other.type_str()
            ),
        )),
    }
}

/// Applies `[organism.params]`.
fn params(doc: &Document<'_>) -> Result<OrganismParams, ScenarioError> {
    let mut p = OrganismParams::DEFAULT;
    let base = [Seg::Key("organism"), Seg::Key("params")];
    let Some(v) = doc.get(&base) else {
        return Ok(p);
    };
    for (k, v) in table(doc, &base, v)?.iter() {
        let key = k.get_ref().as_ref();
        let path = [base[0], base[1], Seg::Key(key)];
        match key {
            "bands" => {
                for (var, band) in table(doc, &path, v)?.iter() {
                    let var = var.get_ref().as_ref();
                    let at = [base[0], base[1], Seg::Key("bands"), Seg::Key(var)];
                    let i = variable_index(doc, &at, var)?;
                    let pair = <[f64; 2]>::deserialize(ValueDeserializer::from(band.clone()))
                        .map_err(|e| {
                            doc.serde_error(&at, e)
                                .with_hint("write a band as `[lo, hi]`, e.g. energy = [0.5, 1.0]")
                        })?;
                    let lo = in_range(doc, &at, pair[0], FRACTION)?;
                    let hi = in_range(doc, &at, pair[1], FRACTION)?;
                    if lo > hi {
                        return Err(doc
                            .error(
                                &at,
                                format!("the band [{}, {}] is reversed", pair[0], pair[1]),
                            )
                            .with_hint("write the lower edge first"));
                    }
                    if let Some(slot) = p.bands.get_mut(i) {
                        *slot = Band { lo, hi };
                    }
                }
            }
            "level_tau_ticks" => {
                for (var, tau) in table(doc, &path, v)?.iter() {
                    let var = var.get_ref().as_ref();
                    let at = [base[0], base[1], Seg::Key("level_tau_ticks"), Seg::Key(var)];
                    let i = variable_index(doc, &at, var)?;
                    let n = number(doc, &at, tau)?;
                    let fx = in_range(doc, &at, n, TAU)?;
                    if let Some(slot) = p.level_tau_ticks.get_mut(i) {
                        *slot = fx;
                    }
                }
            }
            "unmatched_decay_factor" => {
                let n = number(doc, &path, v)?;
                if n.fract() != 0.0 || !(1.0..=255.0).contains(&n) {
                    return Err(doc
                        .error(&path, format!("{n} is not a whole number in 1..=255"))
                        .with_hint("a multiplier of the decay, e.g. 4"));
                }
                p.unmatched_decay_factor = n as u8;
            }
            _ => {
                let Some(param) = PARAMS.iter().find(|q| q.key == key) else {
                    return Err(doc
                        .error(
                            &path,
                            format!("unknown parameter `{key}`; valid: {}", list(&param_keys())),
                        )
                        .with_hint("parameter names are the fields of OrganismParams"));
                };
                let n = number(doc, &path, v)?;
                *(param.field)(&mut p) = in_range(doc, &path, n, (param.min, param.max))?;
            }
        }
    }
    if p.noise_floor > p.noise_ceiling {
        return Err(doc
            .error(
                &[base[0], base[1], Seg::Key("noise_floor")],
                "is above noise_ceiling",
            )
            .with_hint("keep noise_floor <= noise_ceiling"));
    }
    Ok(p)
}

fn mask(
    doc: &Document<'_>,
    key: &'static str,
    names: &[String],
    body: &[String],
) -> Result<u32, ScenarioError> {
    let mut bits = 0u32;
    for (i, name) in names.iter().enumerate() {
        let path = [
            Seg::Key("organism"),
            Seg::Key("ablations"),
            Seg::Key(key),
            Seg::Index(i),
        ];
        let Some(index) = body.iter().position(|b| b == name) else {
            return Err(doc
                .error(
                    &path,
                    format!(
                        "`{name}` is not a sensor channel of this body; valid: {}",
                        list(body)
                    ),
                )
                .with_hint("mask channels by their names in [body].sensors"));
        };
        if index >= 32 {
            return Err(doc.error(&path, "only the first 32 channels can be masked"));
        }
        bits |= 1 << index;
    }
    Ok(bits)
}

impl RawOrganism {
    /// Parameters and ablations, masks over `sensors` (the resolved body).
    pub fn resolve(
        &self,
        doc: &Document<'_>,
        sensors: &[String],
    ) -> Result<OrganismSpec, ScenarioError> {
        let a = &self.ablations;
        Ok(OrganismSpec {
            params: params(doc)?,
            ablations: Ablations {
                no_noise: a.no_noise,
                frozen_contingencies: a.frozen_contingencies,
                cleared_spatial: a.cleared_spatial,
                flat_drives: a.flat_drives,
                masked_channels: mask(doc, "masked_channels", &a.masked_channels, sensors)?,
                randomised_channels: mask(
                    doc,
                    "randomised_channels",
                    &a.randomised_channels,
                    sensors,
                )?,
                energy_decoupled: a.energy_decoupled,
                no_trend_stay: a.no_trend_stay,
                no_critic: a.no_critic,
                no_taxis: a.no_taxis,
            },
            after_brownout: match (a.forget_at_brownout, a.forget_learned_at_brownout) {
                (false, false) => AfterBrownout::Remembers,
                (true, false) => AfterBrownout::ForgetsAll,
                (false, true) => AfterBrownout::ForgetsLearned,
                (true, true) => {
                    let path = [
                        Seg::Key("organism"),
                        Seg::Key("ablations"),
                        Seg::Key("forget_learned_at_brownout"),
                    ];
                    return Err(doc
                        .error(&path, "forget_at_brownout already forgets everything")
                        .with_hint("set one of the two"));
                }
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_key_is_distinct() {
        let mut keys = param_keys();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), PARAMS.len() + 3);
    }
}
