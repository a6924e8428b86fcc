//! The reference robot's coupling table: which of its channels feed which
//! physiology variable. This is body knowledge, so it lives with the board,
//! never in the core; the core receives it as data.
//!
//! - energy ← the stored charge, as the board's fuel gauge estimates it
//!   from the battery voltage and current ([`FuelGauge`]: OCV at rest,
//!   coulombs in between), so hunger follows the charge that is left and
//!   feeding lasts as long as the charge takes;
//! - safety ← −0.25 at each bumper onset, and an RC "pain" charge while the
//!   battery current exceeds 170 mA: measured in the twin at the wandering
//!   duty, the robot draws 100–125 mA running free and 150–290 mA with its
//!   wheels stalled against a wall;
//! - social ← the RF beacon's received power (some other emitter is near);
//! - arousal ← a little of the microphone level, each tick.
//!
//! Invariant: every row names a channel the reference body has.

use super::reference::{ReferenceBody, ReferenceBodyError, reference_body};
use super::wiring::Reading;
use crate::fixed_point::Fx;
use crate::organism::OrganismConfig;
use crate::organism::coupling::{Coupling, FuelGauge, MAX_COUPLINGS, Transform, Variable};
use heapless::Vec;

/// The reference cell's rating, mAh (a 1S 2 Ah pack).
pub const CELL_CAPACITY_MAH: u32 = 2000;
/// The tick rate the reference gauge counts coulombs at, Hz.
pub const GAUGE_TICK_HZ: u32 = 20;
/// The gauge's profile of a typical 1S LiPo: open-circuit mV at 0 %, 10 %,
/// … 100 %. A generic datasheet curve, not the fitted cell's own.
pub const GAUGE_OCV_MV: [i16; 11] = [
    3000, 3470, 3620, 3700, 3750, 3800, 3860, 3940, 4030, 4110, 4200,
];
/// Internal resistance the gauge assumes (cell, protection FETs, wiring), mΩ.
pub const GAUGE_INTERNAL_MILLIOHM: u16 = 100;
/// Below this the cell is at rest: the logic alone draws about 60 mA, mA.
pub const GAUGE_REST_MA: i16 = 100;
/// Current above which the motors hurt, mA. Measured in the twin at the
/// reference drift and noise: running free, median 136 mA (19 % of ticks
/// above this); stalled against something, median 190 mA (55 % above).
pub const PAIN_THRESHOLD_MA: i16 = 170;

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
    add(current.zip(volts).map(|(current, voltage)| {
        Coupling::level(
            Variable::Energy,
            Transform::FuelGauge(FuelGauge {
                voltage,
                current,
                capacity_ma_ticks: gauge_capacity(CELL_CAPACITY_MAH, GAUGE_TICK_HZ),
                internal_milliohm: GAUGE_INTERNAL_MILLIOHM,
                ocv_mv: GAUGE_OCV_MV,
                rest_ma: GAUGE_REST_MA,
                // Closes the gap to the voltage reading over ~30 s of rest.
                rest_gain: Fx::lit("0.0017"),
            }),
        )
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

/// A cell of `capacity_mah` counted at `tick_hz`, in mA·ticks (saturating).
pub fn gauge_capacity(capacity_mah: u32, tick_hz: u32) -> i32 {
    let ma_ticks = u64::from(capacity_mah) * 3600 * u64::from(tick_hz);
    ma_ticks.min(i32::MAX as u64) as i32
}

/// Programs every fuel gauge of `couplings` for a cell of `capacity_mah`
/// counted at `tick_hz`: what a board's build does when its cell is chosen.
pub fn fit_cell(couplings: &mut [Coupling], capacity_mah: u32, tick_hz: u32) {
    for c in couplings {
        if let Transform::FuelGauge(g) = &mut c.transform {
            g.capacity_ma_ticks = gauge_capacity(capacity_mah, tick_hz).max(1);
        }
    }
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
