//! The dock's thresholds, setpoints and timings, and their validation.
//!
//! What it must not know: the robot. The defaults suit a 1S Li-ion cell of
//! about 2 Ah behind pogo-pin contacts of ~0.05 Ω; nothing else about the
//! robot is assumed.
//!
//! Invariant: a [`StationConfig`] accepted by [`StationConfig::validate`]
//! orders its thresholds so the state machine cannot chatter (each exit
//! threshold lies on the far side of its entry threshold).

use crate::emitter::EmitterProfiles;

/// Configuration of a [`crate::Station`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StationConfig {
    /// CV setpoint at the contacts (the cell's maximum voltage).
    pub cv_mv: u16,
    /// CC current (0.5 C for 2 Ah).
    pub cc_ma: u16,
    /// Current limit at the start of the soft-start ramp.
    pub soft_start_ma: u16,
    /// Length of the ramp from `soft_start_ma` to `cc_ma`.
    pub soft_start_ms: u32,
    /// Contact voltage at or above `cv_mv − cv_band_mv` counts as the CV phase.
    pub cv_band_mv: u16,
    /// Charge terminates (FULL) when, in CV, the current stays below this (C/10).
    pub termination_ma: u16,
    /// ... for this long.
    pub termination_hold_ms: u32,
    /// Lowest presented voltage recognised as a battery (with the output off).
    pub presence_min_mv: u16,
    /// Highest presented voltage recognised as a 1S battery.
    pub presence_max_mv: u16,
    /// A battery must be presented this long before charging starts
    /// (pogo pins bounce while a robot settles in the funnel).
    pub detect_debounce_ms: u32,
    /// A battery presenting this much or more needs no charge: go to FULL.
    pub recharge_mv: u16,
    /// While charging, a current below this means the contact opened.
    pub lost_contact_ma: u16,
    /// ... for this long.
    pub lost_contact_ms: u32,
    /// Any |current| above this trips [`crate::Fault::OverCurrent`] at once.
    pub over_current_ma: u16,
    /// Any contact voltage above this trips [`crate::Fault::OverVoltage`].
    pub over_voltage_mv: u16,
    /// Any contact voltage below `-reverse_mv` trips [`crate::Fault::ReversePolarity`].
    pub reverse_mv: u16,
    /// Temperature at or above this trips [`crate::Fault::OverTemperature`]
    /// (45 °C: Li-ion must not be charged hotter).
    pub over_temperature_dc: i16,
    /// An over-temperature fault may clear only at or below this.
    pub temperature_clear_dc: i16,
    /// A fault's clearing condition must hold this long.
    pub fault_clear_ms: u32,
    /// CHARGING longer than this trips [`crate::Fault::ChargeTimeout`].
    pub charge_timeout_ms: u32,
    /// Emitter profile per state.
    pub profiles: EmitterProfiles,
}

impl Default for StationConfig {
    fn default() -> Self {
        Self {
            cv_mv: 4200,
            cc_ma: 1000,
            soft_start_ma: 100,
            soft_start_ms: 500,
            cv_band_mv: 20,
            termination_ma: 200,
            termination_hold_ms: 1000,
            presence_min_mv: 2500,
            presence_max_mv: 4300,
            detect_debounce_ms: 200,
            recharge_mv: 4050,
            lost_contact_ma: 20,
            lost_contact_ms: 100,
            over_current_ma: 1500,
            over_voltage_mv: 4500,
            reverse_mv: 300,
            over_temperature_dc: 450,
            temperature_clear_dc: 400,
            fault_clear_ms: 2000,
            charge_timeout_ms: 5 * 3600 * 1000,
            profiles: EmitterProfiles::default(),
        }
    }
}

/// Why a [`StationConfig`] was refused. Each variant names the ordering that
/// failed; the fix is to restore it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StationConfigError {
    /// Needs `0 < lost_contact_ma < termination_ma < cc_ma < over_current_ma`.
    CurrentOrder,
    /// Needs `soft_start_ma <= cc_ma`.
    SoftStartAboveCc,
    /// Needs `presence_min_mv < recharge_mv < cv_mv <= presence_max_mv < over_voltage_mv`
    /// and `cv_band_mv < cv_mv - recharge_mv`.
    VoltageOrder,
    /// Needs `temperature_clear_dc < over_temperature_dc`.
    TemperatureOrder,
    /// Needs `reverse_mv > 0`.
    ZeroReverseThreshold,
}

impl StationConfig {
    /// Check the orderings the state machine relies on.
    ///
    /// # Errors
    /// The first [`StationConfigError`] found.
    pub fn validate(&self) -> Result<(), StationConfigError> {
        if !(0 < self.lost_contact_ma
            && self.lost_contact_ma < self.termination_ma
            && self.termination_ma < self.cc_ma
            && self.cc_ma < self.over_current_ma)
        {
            return Err(StationConfigError::CurrentOrder);
        }
        if self.soft_start_ma > self.cc_ma {
            return Err(StationConfigError::SoftStartAboveCc);
        }
        if !(self.presence_min_mv < self.recharge_mv
            && self.recharge_mv < self.cv_mv
            && self.cv_mv <= self.presence_max_mv
            && self.presence_max_mv < self.over_voltage_mv
            && self.cv_band_mv < self.cv_mv - self.recharge_mv)
        {
            return Err(StationConfigError::VoltageOrder);
        }
        if self.temperature_clear_dc >= self.over_temperature_dc {
            return Err(StationConfigError::TemperatureOrder);
        }
        if self.reverse_mv == 0 {
            return Err(StationConfigError::ZeroReverseThreshold);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_config_is_valid() {
        assert_eq!(StationConfig::default().validate(), Ok(()));
    }

    #[test]
    fn misordered_thresholds_are_refused() {
        let d = StationConfig::default;
        let bad = StationConfig {
            termination_ma: 1200,
            ..d()
        };
        assert_eq!(bad.validate(), Err(StationConfigError::CurrentOrder));
        let bad = StationConfig {
            recharge_mv: 4250,
            ..d()
        };
        assert_eq!(bad.validate(), Err(StationConfigError::VoltageOrder));
        let bad = StationConfig {
            temperature_clear_dc: 460,
            ..d()
        };
        assert_eq!(bad.validate(), Err(StationConfigError::TemperatureOrder));
        let bad = StationConfig {
            reverse_mv: 0,
            ..d()
        };
        assert_eq!(
            bad.validate(),
            Err(StationConfigError::ZeroReverseThreshold)
        );
        let bad = StationConfig {
            soft_start_ma: 2000,
            ..d()
        };
        assert_eq!(bad.validate(), Err(StationConfigError::SoftStartAboveCc));
    }
}
