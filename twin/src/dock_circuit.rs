//! The electrical circuit between the dock's power stage and the robot's
//! cell: which current flows, and what each side measures.
//!
//! Circuit: the dock's CC/CV stage (an ideal source holding `voltage_v`
//! unless that needs more than `current_limit_a`, with an output switch that
//! blocks reverse current) → the pogo-pin contact resistance `r_c` → the
//! robot's battery node, where the robot's own load `i_load` also hangs →
//! the cell (`ocv`, internal resistance `r_i`).
//!
//! Solving Kirchhoff's laws for the source held at `v_set`:
//! - normal polarity: `i = (v_set − ocv + i_load·r_i) / (r_c + r_i)`, clamped
//!   to `0 ..= limit` (the switch blocks reverse current, so a cell above the
//!   setpoint simply sees no current);
//! - reversed polarity (a robot docked backwards): the cell adds to the
//!   source, `i = (v_set + ocv − i_load·r_i) / (r_c + r_i)`, clamped the same
//!   way, and it *discharges* the cell.
//!
//! With the stage off or the contact open nothing flows; the dock then
//! measures the voltage the cell presents through the contact (no current,
//! so no drop) or, with an open contact, its own open-circuit voltage (0 V
//! when off, via its pull-down).
//!
//! [`ChargerStage::CurrentLimitFailed`] injects a failed current limit (a
//! shorted pass FET): only the voltage setpoint and the resistances limit the
//! current, which is what the dock's over-current protection exists for.
//!
//! What it must not know: the dock's state machine (it takes setpoints), the
//! physics world (it takes a contact resistance, which the world derives
//! from pin compression), the firmware.
//!
//! Invariants: no panic; non-finite or negative inputs are refused;
//! `battery_current_a = load_a − charge_current_a` for normal polarity and
//! `load_a + charge_current_a` reversed.

use crate::battery::Battery;
use emergent_station::{SourceCommand, StationInputs};

/// The dock's power-stage setpoints in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargerSource {
    /// Whether the stage drives the contacts.
    pub enabled: bool,
    /// Voltage held at the contacts while under the current limit.
    pub voltage_v: f64,
    /// Current the stage will not exceed (if healthy).
    pub current_limit_a: f64,
}

impl From<SourceCommand> for ChargerSource {
    fn from(c: SourceCommand) -> Self {
        Self {
            enabled: c.enabled,
            voltage_v: f64::from(c.voltage_mv) / 1000.0,
            current_limit_a: f64::from(c.current_limit_ma) / 1000.0,
        }
    }
}

/// Health of the dock's power stage (a fault-injection switch).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChargerStage {
    /// Holds both the voltage setpoint and the current limit.
    #[default]
    Healthy,
    /// The current limit has failed; only the voltage setpoint holds.
    CurrentLimitFailed,
}

/// How the robot sits on the pins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DockingPolarity {
    /// Dock + to robot +.
    #[default]
    Normal,
    /// Dock + to robot − (docked backwards).
    Reversed,
}

/// A closed dock contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DockContact {
    /// Total resistance of both pins and their landing pads (from compression).
    pub resistance_ohm: f64,
    /// Orientation.
    pub polarity: DockingPolarity,
}

/// Why a circuit evaluation was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ChargerError {
    /// An input is NaN, infinite or negative.
    #[error("charger input `{name}` = {value} must be finite and >= 0")]
    BadInput {
        /// `voltage_v`, `current_limit_a`, `resistance_ohm` or `load_a`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
}

/// The currents and voltages of the circuit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargeFlow {
    /// Current out of the dock's + pin (≥ 0).
    pub station_current_a: f64,
    /// Voltage across the dock's pins, + relative to − (negative when a
    /// reversed cell is presented with the stage off).
    pub station_v: f64,
    /// Current of the cell, positive = discharging (what
    /// [`Battery::step`] takes).
    pub battery_current_a: f64,
    /// Voltage across the robot's battery terminals.
    pub robot_terminal_v: f64,
    /// Heat in the contact resistance.
    pub contact_heat_w: f64,
}

impl ChargeFlow {
    /// What the dock's ADCs read, rounded to mV and mA (saturating), with the
    /// contact-block temperature supplied by the caller.
    pub fn station_inputs(&self, now_ms: u32, temperature_c: f64) -> StationInputs {
        // `as` from f64 saturates and maps NaN to 0: the ADC clamps likewise.
        #[allow(clippy::cast_possible_truncation)]
        StationInputs {
            now_ms,
            contact_mv: (self.station_v * 1000.0).round() as i32,
            contact_ma: (self.station_current_a * 1000.0).round() as i32,
            temperature_dc: (temperature_c * 10.0).round() as i16,
        }
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<f64, ChargerError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ChargerError::BadInput { name, value })
    }
}

/// Solve the dock–robot circuit for this instant.
///
/// `contact` is `None` when the pins do not touch. `load_a` is the robot's
/// own draw at its battery node (electronics and motors, ≥ 0).
///
/// # Errors
/// [`ChargerError::BadInput`] for a non-finite or negative input.
pub fn charge_flow(
    source: ChargerSource,
    stage: ChargerStage,
    contact: Option<DockContact>,
    battery: &Battery,
    load_a: f64,
) -> Result<ChargeFlow, ChargerError> {
    let v_set = non_negative("voltage_v", source.voltage_v)?;
    let limit = non_negative("current_limit_a", source.current_limit_a)?;
    let load_a = non_negative("load_a", load_a)?;
    let ocv = battery.ocv_v();
    let r_i = battery.internal_resistance_ohm();
    let alone = ChargeFlow {
        station_current_a: 0.0,
        station_v: if source.enabled { v_set } else { 0.0 },
        battery_current_a: load_a,
        robot_terminal_v: ocv - load_a * r_i,
        contact_heat_w: 0.0,
    };
    let Some(contact) = contact else {
        return Ok(alone);
    };
    let r_c = non_negative("resistance_ohm", contact.resistance_ohm)?;
    let limit = match stage {
        ChargerStage::Healthy => limit,
        ChargerStage::CurrentLimitFailed => f64::INFINITY,
    };
    let (sign, drive_v) = match contact.polarity {
        DockingPolarity::Normal => (1.0, v_set - ocv + load_a * r_i),
        DockingPolarity::Reversed => (-1.0, v_set + ocv - load_a * r_i),
    };
    // r_i > 0 (validated by the battery), so the division is defined.
    let i = if source.enabled {
        (drive_v / (r_c + r_i)).clamp(0.0, limit)
    } else {
        0.0
    };
    // Normal: the charge current offsets the load; reversed: it adds to it.
    let battery_current_a = load_a - sign * i;
    let robot_terminal_v = ocv - battery_current_a * r_i;
    Ok(ChargeFlow {
        station_current_a: i,
        station_v: sign * robot_terminal_v + i * r_c,
        battery_current_a,
        robot_terminal_v,
        contact_heat_w: i * i * r_c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::battery::BatteryConfig;

    fn cell(soc: f64) -> Battery {
        match Battery::new(BatteryConfig {
            initial_soc: soc,
            ..BatteryConfig::default()
        }) {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        }
    }

    fn flow(
        source: ChargerSource,
        stage: ChargerStage,
        contact: Option<DockContact>,
        b: &Battery,
        load: f64,
    ) -> ChargeFlow {
        match charge_flow(source, stage, contact, b, load) {
            Ok(f) => f,
            Err(e) => panic!("{e}"),
        }
    }

    const ON: ChargerSource = ChargerSource {
        enabled: true,
        voltage_v: 4.2,
        current_limit_a: 1.0,
    };
    const PIN: Option<DockContact> = Some(DockContact {
        resistance_ohm: 0.05,
        polarity: DockingPolarity::Normal,
    });

    #[test]
    fn no_current_flows_without_contact() {
        let b = cell(0.2);
        let f = flow(ON, ChargerStage::Healthy, None, &b, 0.1);
        assert_eq!(f.station_current_a, 0.0);
        assert_eq!(f.battery_current_a, 0.1);
        assert_eq!(f.station_v, 4.2);
    }

    #[test]
    fn a_low_cell_is_current_limited_and_a_near_full_one_is_voltage_limited() {
        // KVL: i = (v_set − ocv)/(r_c + r_i), capped by the stage's limit.
        let low = cell(0.2);
        let f = flow(ON, ChargerStage::Healthy, PIN, &low, 0.0);
        assert_eq!(f.station_current_a, 1.0);
        assert!(f.station_v < 4.2);
        let high = cell(0.98);
        let f = flow(ON, ChargerStage::Healthy, PIN, &high, 0.0);
        let expected = (4.2 - high.ocv_v()) / 0.12;
        assert!((f.station_current_a - expected).abs() < 1e-12);
        assert!((f.station_v - 4.2).abs() < 1e-12);
        assert!((f.robot_terminal_v - (4.2 - expected * 0.05)).abs() < 1e-12);
    }

    #[test]
    fn the_robot_load_is_fed_first_and_the_rest_charges_the_cell() {
        // KCL at the battery node: i_cell = i_load − i_charge.
        let b = cell(0.2);
        let f = flow(ON, ChargerStage::Healthy, PIN, &b, 0.3);
        assert!((f.battery_current_a - (0.3 - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn with_the_stage_off_the_dock_sees_the_cell_voltage_undropped() {
        // No current, no I·R drop: the dock reads the robot's terminal voltage.
        let b = cell(0.5);
        let off = ChargerSource {
            enabled: false,
            ..ON
        };
        let f = flow(off, ChargerStage::Healthy, PIN, &b, 0.0);
        assert_eq!(f.station_current_a, 0.0);
        assert!((f.station_v - b.ocv_v()).abs() < 1e-12);
        let rev = Some(DockContact {
            resistance_ohm: 0.05,
            polarity: DockingPolarity::Reversed,
        });
        let f = flow(off, ChargerStage::Healthy, rev, &b, 0.0);
        assert!((f.station_v + b.ocv_v()).abs() < 1e-12);
    }

    #[test]
    fn a_failed_current_limit_lets_ohms_law_decide() {
        let b = cell(0.2);
        let f = flow(ON, ChargerStage::CurrentLimitFailed, PIN, &b, 0.0);
        assert!((f.station_current_a - (4.2 - b.ocv_v()) / 0.12).abs() < 1e-12);
        assert!(f.station_current_a > 4.0);
    }

    #[test]
    fn bad_inputs_are_refused() {
        let b = cell(0.5);
        assert!(charge_flow(ON, ChargerStage::Healthy, PIN, &b, f64::NAN).is_err());
        assert!(charge_flow(ON, ChargerStage::Healthy, PIN, &b, -1.0).is_err());
        let bad_pin = Some(DockContact {
            resistance_ohm: f64::INFINITY,
            polarity: DockingPolarity::Normal,
        });
        assert!(charge_flow(ON, ChargerStage::Healthy, bad_pin, &b, 0.0).is_err());
    }
}
