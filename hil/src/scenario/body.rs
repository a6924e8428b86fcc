//! The `[body]` table: which reference-body channels the firmware gets, in
//! which order, and the organism configuration built from that choice.
//!
//! What it does: resolves channel names against the reference body
//! ([`emergent_firmware::board::reference`]), then builds the schema, the
//! wiring and the coupling table for the chosen channels. Couplings are the
//! reference table re-indexed to the new order; a row that reads a dropped
//! channel is dropped with it.
//!
//! What it must not know: what a channel means. Names are matched as text.
//!
//! Invariants: a resolved [`BodySpec`] names only reference channels, each
//! at most once, at least one sensor and one actuator; building for a
//! build too small for it is a [`ScenarioError`], never a panic or a
//! truncated body.

use emergent_firmware::board::reference::{ACTUATORS, ReferenceBody, SENSORS, reference_body};
use emergent_firmware::board::reference_couplings::reference_couplings;
use emergent_firmware::board::wiring::BoardWiring;
use emergent_firmware::organism::coupling::{ChargeSource, Coupling, FuelGauge, Transform};
use emergent_firmware::schema::BodySchema;
use serde::Deserialize;

use super::document::{Document, Seg};
use super::error::{InvalidValue, Location, ScenarioError, list};

/// The channels of the body the firmware sees.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct BodySpec {
    /// Reference sensor channel names in the firmware's order; `None` means
    /// all of them in reference order.
    pub sensors: Option<Vec<String>>,
    /// Reference actuator channel names likewise.
    pub actuators: Option<Vec<String>>,
}

/// `[body]` as written.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBody {
    pub sensors: Option<Vec<String>>,
    pub actuators: Option<Vec<String>>,
}

type Reference = ReferenceBody<SENSORS, ACTUATORS>;

/// The reference body at its own size; `None` only if the firmware's own
/// reference stopped fitting its own constants.
fn reference() -> Option<Reference> {
    reference_body::<SENSORS, ACTUATORS>().ok()
}

/// Reference sensor channel names, in reference order.
pub fn reference_sensor_names() -> Vec<String> {
    reference().map_or_else(Vec::new, |b| {
        b.schema
            .sensors
            .iter()
            .map(|s| s.name.as_str().to_owned())
            .collect()
    })
}

/// Reference actuator channel names, in reference order.
pub fn reference_actuator_names() -> Vec<String> {
    reference().map_or_else(Vec::new, |b| {
        b.schema
            .actuators
            .iter()
            .map(|a| a.name.as_str().to_owned())
            .collect()
    })
}

fn resolve_list(
    doc: &Document<'_>,
    key: &'static str,
    given: Option<&Vec<String>>,
    valid: &[String],
) -> Result<Option<Vec<String>>, ScenarioError> {
    let Some(given) = given else { return Ok(None) };
    if given.is_empty() {
        return Err(doc
            .error(
                &[Seg::Key("body"), Seg::Key(key)],
                "the body needs at least one channel",
            )
            .with_hint(format!(
                "remove `body.{key}` to use every reference channel"
            )));
    }
    for (i, name) in given.iter().enumerate() {
        let path = [Seg::Key("body"), Seg::Key(key), Seg::Index(i)];
        if !valid.contains(name) {
            return Err(doc
                .error(
                    &path,
                    format!("unknown channel `{name}`; valid: {}", list(valid)),
                )
                .with_hint("use the reference body's channel names"));
        }
        if given[..i].contains(name) {
            return Err(doc
                .error(&path, format!("channel `{name}` is listed twice"))
                .with_hint("list each channel once"));
        }
    }
    Ok(Some(given.clone()))
}

impl RawBody {
    /// The body with every name checked.
    pub fn resolve(&self, doc: &Document<'_>) -> Result<BodySpec, ScenarioError> {
        Ok(BodySpec {
            sensors: resolve_list(
                doc,
                "sensors",
                self.sensors.as_ref(),
                &reference_sensor_names(),
            )?,
            actuators: resolve_list(
                doc,
                "actuators",
                self.actuators.as_ref(),
                &reference_actuator_names(),
            )?,
        })
    }
}

impl BodySpec {
    /// Sensor names in the firmware's order (all, when not restricted).
    pub fn sensor_names(&self) -> Vec<String> {
        self.sensors.clone().unwrap_or_else(reference_sensor_names)
    }

    /// Actuator names in the firmware's order (all, when not restricted).
    pub fn actuator_names(&self) -> Vec<String> {
        self.actuators
            .clone()
            .unwrap_or_else(reference_actuator_names)
    }

    /// For each firmware sensor channel, its index in the reference body.
    pub fn sensor_indices(&self) -> Vec<usize> {
        let all = reference_sensor_names();
        self.sensor_names()
            .iter()
            .filter_map(|n| all.iter().position(|a| a == n))
            .collect()
    }

    /// For each firmware actuator channel, its index in the reference body.
    pub fn actuator_indices(&self) -> Vec<usize> {
        let all = reference_actuator_names();
        self.actuator_names()
            .iter()
            .filter_map(|n| all.iter().position(|a| a == n))
            .collect()
    }
}

/// The body-fit error for a build with maxima `s` and `a`.
fn does_not_fit(
    origin: &str,
    sensors: usize,
    actuators: usize,
    s: usize,
    a: usize,
) -> ScenarioError {
    let (key, message) = if sensors > s {
        (
            "body.sensors",
            format!("{sensors} sensor channels do not fit this build (S = {s})"),
        )
    } else {
        (
            "body.actuators",
            format!("{actuators} actuator channels do not fit this build (A = {a})"),
        )
    };
    ScenarioError::from(InvalidValue {
        at: Location {
            origin: origin.to_owned(),
            line_col: None,
        },
        key: key.into(),
        message,
        hint: Some(format!(
            "list at most {s} sensors and {a} actuators under [body], or use a build with larger maxima"
        )),
        source: None,
    })
}

/// The parts of the reference body a [`BodySpec`] keeps, in its order.
pub(crate) struct ChosenBody<const S: usize, const A: usize> {
    pub schema: BodySchema<S, A>,
    pub wiring: BoardWiring<S, A>,
    /// For each reference sensor index, its new index, if kept.
    pub sensor_map: [Option<u8>; SENSORS],
}

/// Builds the chosen body for a build with maxima `S`, `A`.
pub(crate) fn choose<const S: usize, const A: usize>(
    spec: &BodySpec,
    origin: &str,
) -> Result<(ChosenBody<S, A>, Reference), ScenarioError> {
    let sensors = spec.sensor_indices();
    let actuators = spec.actuator_indices();
    if sensors.len() > S || actuators.len() > A {
        return Err(does_not_fit(origin, sensors.len(), actuators.len(), S, A));
    }
    let internal = |what: &str| {
        ScenarioError::from(InvalidValue {
            at: Location {
                origin: origin.to_owned(),
                line_col: None,
            },
            key: "body".into(),
            message: format!("the reference body could not be built ({what})"),
            hint: Some(
                "this is a firmware bug: the reference body must fit its own constants".into(),
            ),
            source: None,
        })
    };
    let full = reference().ok_or_else(|| internal("reference_body"))?;
    let mut schema = BodySchema::<S, A>::empty();
    let mut wiring = BoardWiring::<S, A>::new();
    let mut sensor_map = [None; SENSORS];
    for (new, &old) in sensors.iter().enumerate() {
        let channel = full
            .schema
            .sensors
            .get(old)
            .ok_or_else(|| internal("sensor"))?;
        let reading = full
            .wiring
            .sensor(old)
            .ok_or_else(|| internal("sensor wiring"))?;
        schema
            .sensors
            .push(channel.clone())
            .map_err(|_| does_not_fit(origin, sensors.len(), actuators.len(), S, A))?;
        wiring
            .wire_sensor(new, reading)
            .map_err(|_| internal("wire_sensor"))?;
        if let Some(slot) = sensor_map.get_mut(old) {
            *slot = u8::try_from(new).ok();
        }
    }
    for (new, &old) in actuators.iter().enumerate() {
        let channel = full
            .schema
            .actuators
            .get(old)
            .ok_or_else(|| internal("actuator"))?;
        let output = full
            .wiring
            .actuator(old)
            .ok_or_else(|| internal("actuator wiring"))?;
        schema
            .actuators
            .push(channel.clone())
            .map_err(|_| does_not_fit(origin, sensors.len(), actuators.len(), S, A))?;
        wiring
            .wire_actuator(new, output)
            .map_err(|_| internal("wire_actuator"))?;
    }
    Ok((
        ChosenBody {
            schema,
            wiring,
            sensor_map,
        },
        full,
    ))
}

/// `c` with every channel index moved by `map`; `None` if it reads a
/// channel `map` drops.
pub(crate) fn remap(c: &Coupling, map: &dyn Fn(u8) -> Option<u8>) -> Option<Coupling> {
    let transform = match c.transform {
        Transform::Linear { channel } => Transform::Linear {
            channel: map(channel)?,
        },
        Transform::Onset { channel, threshold } => Transform::Onset {
            channel: map(channel)?,
            threshold,
        },
        Transform::Pain {
            channel,
            threshold,
            tau_ticks,
        } => Transform::Pain {
            channel: map(channel)?,
            threshold,
            tau_ticks,
        },
        Transform::ArcTangentEnergy {
            current,
            current_full_scale,
            charge,
        } => Transform::ArcTangentEnergy {
            current: map(current)?,
            current_full_scale,
            charge: match charge {
                ChargeSource::Channel {
                    channel,
                    empty,
                    full,
                } => ChargeSource::Channel {
                    channel: map(channel)?,
                    empty,
                    full,
                },
                other @ ChargeSource::CoulombCount { .. } => other,
            },
        },
        Transform::FuelGauge(g) => Transform::FuelGauge(FuelGauge {
            voltage: map(g.voltage)?,
            current: map(g.current)?,
            ..g
        }),
    };
    Some(Coupling { transform, ..*c })
}

/// The reference couplings re-indexed to `chosen`.
pub(crate) fn couplings<const S: usize, const A: usize>(
    chosen: &ChosenBody<S, A>,
    full: &Reference,
) -> Vec<Coupling> {
    let map = |old: u8| chosen.sensor_map.get(usize::from(old)).copied().flatten();
    reference_couplings(full)
        .iter()
        .filter_map(|c| remap(c, &map))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_body_is_the_whole_reference_body_in_order() {
        let spec = BodySpec::default();
        assert_eq!(spec.sensor_names().len(), SENSORS);
        assert_eq!(spec.sensor_indices(), (0..SENSORS).collect::<Vec<_>>());
        assert_eq!(spec.actuator_names()[0], "motor_l");
    }

    #[test]
    fn a_reordered_body_keeps_its_couplings_on_the_same_channels() {
        let spec = BodySpec {
            sensors: Some(vec![
                "battery_ma".into(),
                "mic_level".into(),
                "battery_mv".into(),
            ]),
            actuators: None,
        };
        let (chosen, full) = choose::<16, 5>(&spec, "x").expect("fits");
        let rows = couplings(&chosen, &full);
        // Energy (current + voltage), pain (current), arousal (mic); no bumper, no RF.
        assert_eq!(rows.len(), 3);
        for row in &rows {
            for ch in row.channels() {
                assert!(usize::from(ch) < 3, "{row:?}");
            }
        }
        assert!(matches!(
            rows[0].transform,
            Transform::FuelGauge(FuelGauge {
                current: 0,
                voltage: 2,
                ..
            })
        ));
        assert_eq!(chosen.schema.sensors[1].name.as_str(), "mic_level");
        assert_eq!(chosen.wiring.check(&chosen.schema), Ok(()));
    }

    #[test]
    fn a_body_larger_than_the_build_is_refused_with_the_maxima() {
        let err = choose::<8, 5>(&BodySpec::default(), "x.toml").err();
        let text = err.map(|e| e.to_string()).unwrap_or_default();
        assert_eq!(
            text,
            "x.toml: body.sensors: 16 sensor channels do not fit this build (S = 8)"
        );
    }
}
