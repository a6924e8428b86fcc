//! `[power]`: the cell, the loads, the brownout thresholds and the heat paths.

use serde::Deserialize;

use super::checks::{check, non_negative, positive};
use crate::world::error::ConfigError;

/// Battery and electrical loads.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerConfig {
    /// Cell capacity, ampere-hours.
    pub capacity_ah: f32,
    /// Cell internal resistance including protection FETs, ohms.
    pub internal_resistance_ohm: f32,
    /// State of charge at start, 0..1.
    pub initial_soc: f32,
    /// Terminal voltage below which the MCU browns out, volts.
    pub brownout_v: f32,
    /// Terminal voltage at which a browned-out MCU boots again, volts.
    pub restart_v: f32,
    /// MCU and sensors when running, amperes.
    pub logic_current_a: f32,
    /// Robot LED at full brightness, amperes.
    pub led_current_a: f32,
    /// Thermal resistance MCU to air, K/W.
    pub mcu_thermal_resistance_k_per_w: f32,
    /// MCU thermal time constant, seconds.
    pub mcu_thermal_tau_s: f32,
    /// Body (shell air) heating per watt dissipated inside, K/W.
    pub body_thermal_resistance_k_per_w: f32,
    /// Body thermal time constant, seconds.
    pub body_thermal_tau_s: f32,
}

impl Default for PowerConfig {
    fn default() -> Self {
        Self {
            capacity_ah: 2.0,
            internal_resistance_ohm: 0.07,
            initial_soc: 0.8,
            brownout_v: 3.0,
            restart_v: 3.3,
            logic_current_a: 0.06,
            led_current_a: 0.02,
            mcu_thermal_resistance_k_per_w: 60.0,
            mcu_thermal_tau_s: 30.0,
            body_thermal_resistance_k_per_w: 8.0,
            body_thermal_tau_s: 300.0,
        }
    }
}

impl PowerConfig {
    /// Checks the cell, loads and thermal paths; never panics.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            self.initial_soc.is_finite() && (0.0..=1.0).contains(&self.initial_soc),
            "power.initial_soc",
            "must be between 0 and 1",
        )?;
        positive(self.brownout_v, "power.brownout_v")?;
        positive(self.capacity_ah, "power.capacity_ah")?;
        positive(
            self.internal_resistance_ohm,
            "power.internal_resistance_ohm",
        )?;
        check(
            self.restart_v.is_finite() && self.restart_v > self.brownout_v,
            "power.restart_v",
            "must exceed power.brownout_v (hysteresis)",
        )?;
        non_negative(self.logic_current_a, "power.logic_current_a")?;
        non_negative(self.led_current_a, "power.led_current_a")?;
        non_negative(
            self.mcu_thermal_resistance_k_per_w,
            "power.mcu_thermal_resistance_k_per_w",
        )?;
        positive(self.mcu_thermal_tau_s, "power.mcu_thermal_tau_s")?;
        non_negative(
            self.body_thermal_resistance_k_per_w,
            "power.body_thermal_resistance_k_per_w",
        )?;
        positive(self.body_thermal_tau_s, "power.body_thermal_tau_s")?;
        Ok(())
    }
}
