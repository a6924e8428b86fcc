//! The well-known [`ChannelKind`] tags of this board family.
//!
//! A kind says which *phenomenon* a channel senses or which *part* an
//! actuator drives, so that a life moving into another body can find its
//! channels again. The core only ever compares two kinds for equality; the
//! meaning below is for boards, the rig and people.
//!
//! What it must not know: channel indices, ranges or units; those live in
//! the body schema.
//!
//! Invariants:
//! - every value is distinct (a test checks it);
//! - values never change once released: they feed the body-schema
//!   fingerprint, so renumbering one would orphan every stored life state.
//!   New kinds take new numbers.
//! - sensors use `0x00xx`, actuators `0x01xx`.

use crate::schema::ChannelKind;

/// Battery (or any supply) voltage.
pub const VOLTAGE: ChannelKind = ChannelKind(0x0001);
/// Battery (or any supply) current; positive while discharging.
pub const CURRENT: ChannelKind = ChannelKind(0x0002);
/// Distance to the nearest obstacle along the sensor's axis.
pub const RANGE: ChannelKind = ChannelKind(0x0003);
/// Linear acceleration along one body axis.
pub const ACCELERATION: ChannelKind = ChannelKind(0x0004);
/// Angular rate about one body axis.
pub const ANGULAR_RATE: ChannelKind = ChannelKind(0x0005);
/// Light level at a photodiode.
pub const LIGHT: ChannelKind = ChannelKind(0x0006);
/// Temperature of the body or its surroundings.
pub const TEMPERATURE: ChannelKind = ChannelKind(0x0007);
/// Die temperature of a chip (the MCU's own sensor), which mostly tracks
/// self-heating rather than the world, hence its own kind.
pub const DIE_TEMPERATURE: ChannelKind = ChannelKind(0x0008);
/// Mechanical contact: a bump switch or a whisker.
pub const CONTACT: ChannelKind = ChannelKind(0x0009);
/// Received radio power (RSSI).
pub const RF_POWER: ChannelKind = ChannelKind(0x000A);
/// Sound level at a microphone.
pub const SOUND: ChannelKind = ChannelKind(0x000B);
/// Magnetic field along one body axis.
pub const MAGNETIC_FIELD: ChannelKind = ChannelKind(0x000C);
/// Electrical contact with a charger (dock pins), as a level.
pub const CHARGE_CONTACT: ChannelKind = ChannelKind(0x000D);
/// Strength of a modulated infrared carrier at a demodulating receiver
/// (room light, unmodulated, does not count).
pub const INFRARED: ChannelKind = ChannelKind(0x000E);

/// A drive motor: a signed command, sign = direction.
pub const MOTOR: ChannelKind = ChannelKind(0x0101);
/// A light emitter (one colour of an LED).
pub const LED: ChannelKind = ChannelKind(0x0102);
/// A sound emitter (buzzer).
pub const BUZZER: ChannelKind = ChannelKind(0x0103);

/// Every kind above, for tables and uniqueness checks.
pub const ALL: [ChannelKind; 17] = [
    VOLTAGE,
    CURRENT,
    RANGE,
    ACCELERATION,
    ANGULAR_RATE,
    LIGHT,
    TEMPERATURE,
    DIE_TEMPERATURE,
    CONTACT,
    RF_POWER,
    SOUND,
    MAGNETIC_FIELD,
    CHARGE_CONTACT,
    INFRARED,
    MOTOR,
    LED,
    BUZZER,
];

/// True for the actuator kinds (`0x01xx`).
pub const fn is_actuator(kind: ChannelKind) -> bool {
    kind.0 >> 8 == 0x01
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_is_distinct() {
        for (i, a) in ALL.iter().enumerate() {
            for b in &ALL[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn actuator_kinds_live_in_their_own_block() {
        assert!(is_actuator(MOTOR) && is_actuator(LED) && is_actuator(BUZZER));
        assert!(!is_actuator(VOLTAGE) && !is_actuator(CHARGE_CONTACT));
    }
}
