//! The reference board's physical inputs: the one table of what each input
//! is, which firmware reading its driver produces, the unit its part takes,
//! and which twin channel the reference map feeds it from.
//!
//! What it must not know: the parts' registers or the frame's channels.
//!
//! Invariant: `INPUTS[slot as usize].slot == slot` for every [`Slot`] (a
//! test holds it), so a slot indexes the table and every array of values
//! presented per input.

use emergent_firmware::board::{Axis, Reading, tof};
use emergent_twin::world::Unit;

use crate::peripherals::VirtualRadio;

/// One physical input of the reference board; its value is its index in
/// [`INPUTS`] and in every per-input array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub(super) enum Slot {
    BusVoltage,
    Current,
    AccelX,
    AccelY,
    AccelZ,
    GyroX,
    GyroY,
    GyroZ,
    ImuDie,
    Range0,
    Range1,
    Range2,
    Light0,
    Light1,
    Temperature,
    McuDie,
    Bump,
    Rssi,
    Sound,
    Infrared0,
    Infrared1,
}

/// One row of the board's input table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BoardInput {
    /// The input, equal to its index in [`INPUTS`].
    pub slot: Slot,
    /// The reading the firmware's driver for this input produces.
    pub reading: Reading,
    /// What the part measures.
    pub unit: Unit,
    /// The default twin's channel that feeds it ([`super::ChannelMap::reference`]).
    /// ToF and photodiode sides follow the mounts: the reference body's
    /// `RangeMm(0)` points left (+30°), so it reads `tof_left`.
    pub reference_channel: &'static str,
}

const fn row(slot: Slot, reading: Reading, unit: Unit, channel: &'static str) -> BoardInput {
    BoardInput {
        slot,
        reading,
        unit,
        reference_channel: channel,
    }
}

/// Every physical input of the board, in the order the parts are presented.
pub(super) const INPUTS: [BoardInput; 21] = [
    row(
        Slot::BusVoltage,
        Reading::BatteryMillivolts,
        Unit::Volts,
        "battery.voltage",
    ),
    row(
        Slot::Current,
        Reading::BatteryMilliamps,
        Unit::Amperes,
        "battery.current",
    ),
    row(
        Slot::AccelX,
        Reading::Accel(Axis::X),
        Unit::MetresPerSecondSquared,
        "imu.ax",
    ),
    row(
        Slot::AccelY,
        Reading::Accel(Axis::Y),
        Unit::MetresPerSecondSquared,
        "imu.ay",
    ),
    row(
        Slot::AccelZ,
        Reading::Accel(Axis::Z),
        Unit::MetresPerSecondSquared,
        "imu.az",
    ),
    row(
        Slot::GyroX,
        Reading::Gyro(Axis::X),
        Unit::RadiansPerSecond,
        "imu.gx",
    ),
    row(
        Slot::GyroY,
        Reading::Gyro(Axis::Y),
        Unit::RadiansPerSecond,
        "imu.gy",
    ),
    row(
        Slot::GyroZ,
        Reading::Gyro(Axis::Z),
        Unit::RadiansPerSecond,
        "imu.gz",
    ),
    row(Slot::ImuDie, Reading::ImuTemperature, Unit::Celsius, "temp"),
    row(Slot::Range0, Reading::RangeMm(0), Unit::Metres, "tof_left"),
    row(Slot::Range1, Reading::RangeMm(1), Unit::Metres, "tof_front"),
    row(Slot::Range2, Reading::RangeMm(2), Unit::Metres, "tof_right"),
    row(Slot::Light0, Reading::Light(0), Unit::Lux, "light_left"),
    row(Slot::Light1, Reading::Light(1), Unit::Lux, "light_right"),
    row(
        Slot::Temperature,
        Reading::Temperature(0),
        Unit::Celsius,
        "temp",
    ),
    row(
        Slot::McuDie,
        Reading::McuTemperature,
        Unit::Celsius,
        "mcu_temp",
    ),
    row(Slot::Bump, Reading::Bump(0), Unit::Switch, "bumper"),
    row(Slot::Rssi, Reading::RfPower, Unit::Dbm, "rssi"),
    row(Slot::Sound, Reading::Sound, Unit::DbSpl, "mic"),
    row(
        Slot::Infrared0,
        Reading::Infrared(0),
        Unit::MilliwattsPerSquareMetre,
        "ir_left",
    ),
    row(
        Slot::Infrared1,
        Reading::Infrared(1),
        Unit::MilliwattsPerSquareMetre,
        "ir_right",
    ),
];

/// How many physical inputs the board has.
pub(super) const INPUT_COUNT: usize = INPUTS.len();

impl BoardInput {
    /// The board's input for `reading`, if it has a part for it.
    pub fn of(reading: Reading) -> Option<&'static Self> {
        INPUTS.iter().find(|i| i.reading == reading)
    }

    /// What the part sees with no twin channel behind it, or in place of a
    /// non-finite value: a part at rest in a quiet, dark, 25 °C room, level
    /// and still, nothing in range, nothing heard, no carrier.
    pub fn rest(&self) -> f32 {
        match self.unit {
            Unit::Celsius => 25.0,
            Unit::Metres => f32::from(tof::regs::MAX_RANGE_MM) / 1000.0,
            Unit::Dbm => f32::from(VirtualRadio::SPAN_DBM.0),
            _ => 0.0,
        }
    }
}

/// The readings the board has parts for, for error messages.
pub(super) fn supported_readings() -> String {
    INPUTS
        .iter()
        .map(|i| format!("{:?}", i.reading))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_slot_indexes_its_own_row() {
        for (k, input) in INPUTS.iter().enumerate() {
            assert_eq!(input.slot as usize, k, "{:?}", input.slot);
        }
    }

    #[test]
    fn each_reading_has_at_most_one_input() {
        for input in &INPUTS {
            assert_eq!(BoardInput::of(input.reading), Some(input));
        }
    }
}
