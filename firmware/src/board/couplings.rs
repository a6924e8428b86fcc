//! The reference robot's coupling table: which of its channels feed which
//! physiology variable. This is body knowledge, so it lives with the board,
//! never in the core; the core receives it as data.
//!
//! - energy ← `1 − (2/π)·atan2(I/1 A, Q)`, Q from the battery voltage over
//!   3.3–4.15 V: charging current drives it to 1 with no "plugged" flag;
//! - safety ← −0.25 at each bumper onset, and an RC "pain" charge while the
//!   battery current exceeds 0.9 A (motors stalled against a wall);
//! - social ← the RF beacon's received power (some other emitter is near);
//! - arousal ← a little of the microphone level, each tick.
//!
//! Invariant: every row names a channel the reference body has.

use super::reference::{ReferenceBody, ReferenceBodyError, reference_body};
use super::wiring::Reading;
use crate::fixed_point::{Fx, ONE};
use crate::organism::OrganismConfig;
use crate::organism::coupling::{ChargeSource, Coupling, MAX_COUPLINGS, Transform, Variable};
use heapless::Vec;

/// Battery voltage meaning empty, mV.
pub const EMPTY_MV: i16 = 3300;
/// Battery voltage meaning full, mV.
pub const FULL_MV: i16 = 4150;
/// Current meaning `I_max` in the energy map, mA.
pub const ENERGY_FULL_SCALE_MA: i16 = 1000;
/// Current above which the motors hurt, mA.
pub const PAIN_THRESHOLD_MA: i16 = 900;

/// The reference coupling table for the reference body.
pub fn reference_couplings<const S: usize, const A: usize>(
    body: &ReferenceBody<S, A>,
) -> Vec<Coupling, MAX_COUPLINGS> {
    let ch = |r: Reading| body.wiring.sensor_channel(r).map(|c| c as u8);
    let mut rows: Vec<Coupling, MAX_COUPLINGS> = Vec::new();
    let mut add = |c: Option<Coupling>| {
        if let Some(c) = c {
            let _ = rows.push(c);
        }
    };
    let current = ch(Reading::BatteryMilliamps);
    let volts = ch(Reading::BatteryMillivolts);
    add(current.zip(volts).map(|(current, channel)| {
        Coupling::level(
            Variable::Energy,
            Transform::ArcTangentEnergy {
                current,
                current_full_scale: ENERGY_FULL_SCALE_MA,
                charge: ChargeSource::Channel {
                    channel,
                    empty: EMPTY_MV,
                    full: FULL_MV,
                },
            },
        )
        .scaled(-ONE, ONE)
    }));
    add(ch(Reading::Bump(0)).map(|channel| {
        Coupling::impulse(
            Variable::Safety,
            Transform::Onset {
                channel,
                threshold: Fx::lit("0.5"),
            },
            Fx::lit("-0.25"),
        )
    }));
    let span = current.and_then(|c| body.schema.sensors.get(usize::from(c)));
    if let (Some(channel), Some(span)) = (current, span) {
        // The threshold in the channel's normalised [0, 1] units.
        let threshold = crate::fixed_point::ratio(
            i32::from(PAIN_THRESHOLD_MA) - i32::from(span.min),
            i32::from(span.max) - i32::from(span.min),
        );
        add(Some(Coupling::impulse(
            Variable::Safety,
            Transform::Pain {
                channel,
                threshold,
                tau_ticks: Fx::lit("10"),
            },
            Fx::lit("-0.02"),
        )));
    }
    add(ch(Reading::RfPower)
        .map(|channel| Coupling::level(Variable::Social, Transform::Linear { channel })));
    add(ch(Reading::Sound).map(|channel| {
        Coupling::impulse(
            Variable::Arousal,
            Transform::Linear { channel },
            Fx::lit("0.005"),
        )
    }));
    rows
}

/// The reference robot's whole configuration: body, couplings, default
/// parameters, no ablations, and `seed`.
pub fn reference_config<const S: usize, const A: usize>(
    seed: u64,
) -> Result<OrganismConfig<S, A>, ReferenceBodyError> {
    let body = reference_body::<S, A>()?;
    let mut config = OrganismConfig::empty();
    config.couplings = reference_couplings(&body);
    config.schema = body.schema;
    config.seed = seed;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::board::reference::{ACTUATORS, SENSORS};
    use crate::organism::Organism;

    #[test]
    fn the_reference_configuration_is_accepted_by_the_organism() {
        let cfg = reference_config::<SENSORS, ACTUATORS>(1).unwrap();
        assert_eq!(cfg.couplings.len(), 5);
        let mut o = Organism::<SENSORS, ACTUATORS, 64>::new();
        assert_eq!(o.configure(&cfg), Ok(()));
    }
}
