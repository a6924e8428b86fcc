//! The robot's 1S Li-ion cell and the brownout behaviour of the electronics
//! it feeds.
//!
//! Model (one cell, lumped):
//! - open-circuit voltage from a piecewise-linear table over state of charge
//!   (3.0 V empty .. 4.2 V full by default, the usual NMC shape: a steep knee
//!   below 10 %, a plateau around 3.7 V, a rise to 4.2 V);
//! - a constant internal resistance: terminal voltage `v = ocv(soc) − i·r`,
//!   current positive while discharging, negative while charging;
//! - coulomb counting: `dQ = −i·dt` (coulombic efficiency 1), charge clamped to
//!   `0 ..= capacity`;
//! - I²R heating into one thermal mass with a thermal resistance to ambient,
//!   integrated implicitly (stable for any `dt_s`, and only `+ − × ÷`, so the
//!   result is the same bit for bit on every host);
//! - the robot's electronics rail, fed from the terminal voltage: its
//!   brownouts and recoveries are [`crate::power_rail`]'s.
//!
//! Not modelled (documented simplifications): RC polarisation/relaxation,
//! temperature or ageing dependence of resistance and capacity, self-discharge
//! (the caller may pass a quiescent current).
//!
//! What it must not know: the firmware, the station controller, the physics
//! world. It sees a current and a time step, both passed in; it never reads a
//! clock.
//!
//! Invariants: `0 ≤ soc ≤ 1`; a step with non-finite or negative-time input is
//! refused with an error and changes nothing; the rail changes state only by
//! crossing `brownout_v` downward or `recovery_v` upward.

use crate::power_rail::{PowerRail, Rail, RailEvent};

/// A point of the open-circuit-voltage curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OcvPoint {
    /// State of charge, 0 (empty) ..= 1 (full).
    pub soc: f64,
    /// Open-circuit voltage at that state of charge.
    pub ocv_v: f64,
}

/// A typical 1S NMC/graphite cell at 25 °C, 3.0 V .. 4.2 V.
pub const DEFAULT_OCV_CURVE: [OcvPoint; 12] = [
    OcvPoint {
        soc: 0.00,
        ocv_v: 3.00,
    },
    OcvPoint {
        soc: 0.05,
        ocv_v: 3.30,
    },
    OcvPoint {
        soc: 0.10,
        ocv_v: 3.45,
    },
    OcvPoint {
        soc: 0.20,
        ocv_v: 3.60,
    },
    OcvPoint {
        soc: 0.30,
        ocv_v: 3.68,
    },
    OcvPoint {
        soc: 0.40,
        ocv_v: 3.74,
    },
    OcvPoint {
        soc: 0.50,
        ocv_v: 3.79,
    },
    OcvPoint {
        soc: 0.60,
        ocv_v: 3.85,
    },
    OcvPoint {
        soc: 0.70,
        ocv_v: 3.93,
    },
    OcvPoint {
        soc: 0.80,
        ocv_v: 4.02,
    },
    OcvPoint {
        soc: 0.90,
        ocv_v: 4.10,
    },
    OcvPoint {
        soc: 1.00,
        ocv_v: 4.20,
    },
];

/// Parameters of the cell and of the electronics' under-voltage lockout.
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryConfig {
    /// Rated capacity.
    pub capacity_ah: f64,
    /// Internal (ohmic) resistance, including the protection FETs.
    pub internal_resistance_ohm: f64,
    /// Open-circuit voltage curve: at least two points, `soc` strictly rising
    /// from exactly 0 to exactly 1, voltage never falling.
    pub ocv_curve: Vec<OcvPoint>,
    /// State of charge at construction.
    pub initial_soc: f64,
    /// Heat capacity of the cell (≈ 45 g × 1 J/(g·K) for an 18650).
    pub heat_capacity_j_per_k: f64,
    /// Thermal resistance from the cell to ambient inside the robot body.
    pub thermal_resistance_k_per_w: f64,
    /// Ambient temperature, and the cell's initial temperature.
    pub ambient_c: f64,
    /// The electronics brown out below this terminal voltage.
    pub brownout_v: f64,
    /// After a brownout they come back only above this terminal voltage.
    pub recovery_v: f64,
}

impl Default for BatteryConfig {
    fn default() -> Self {
        Self {
            capacity_ah: 2.0,
            internal_resistance_ohm: 0.07,
            ocv_curve: DEFAULT_OCV_CURVE.to_vec(),
            initial_soc: 1.0,
            heat_capacity_j_per_k: 45.0,
            thermal_resistance_k_per_w: 20.0,
            ambient_c: 25.0,
            brownout_v: 3.0,
            recovery_v: 3.4,
        }
    }
}

/// Why a [`BatteryConfig`] was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BatteryConfigError {
    /// A parameter that must be finite and positive is not.
    #[error("battery parameter `{name}` = {value} must be finite and > 0")]
    NotPositive {
        /// The field name in [`BatteryConfig`].
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// `initial_soc` is outside `0 ..= 1` or `ambient_c` is not finite.
    #[error("battery parameter `{name}` = {value} is out of range; hint: soc is 0..=1")]
    OutOfRange {
        /// The field name in [`BatteryConfig`].
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The OCV curve is malformed.
    #[error(
        "battery ocv_curve point {index} is invalid; hint: soc must rise strictly from 0 to 1 and voltage must not fall"
    )]
    BadOcvCurve {
        /// Index of the first offending point (or the length, if too short).
        index: usize,
    },
    /// `recovery_v` is not above `brownout_v`: the robot would boot-loop.
    #[error(
        "battery recovery_v {recovery_v} V must exceed brownout_v {brownout_v} V, or the robot boot-loops"
    )]
    NoHysteresis {
        /// Configured brownout voltage.
        brownout_v: f64,
        /// Configured recovery voltage.
        recovery_v: f64,
    },
}

/// Why a step was refused (nothing changed).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BatteryStepError {
    /// The current is NaN or infinite.
    #[error("battery current {current_a} A is not finite")]
    NonFiniteCurrent {
        /// The value given.
        current_a: f64,
    },
    /// The time step is negative, NaN or infinite.
    #[error("battery time step {dt_s} s must be finite and >= 0")]
    BadTimeStep {
        /// The value given.
        dt_s: f64,
    },
}

/// What the cell looks like after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryReading {
    /// Terminal voltage under the step's current.
    pub terminal_v: f64,
    /// The current of the step (positive = discharging).
    pub current_a: f64,
    /// State of charge after the step.
    pub soc: f64,
    /// Cell temperature after the step.
    pub temperature_c: f64,
    /// I²R heat dissipated during the step.
    pub heat_w: f64,
    /// Rail state after the step.
    pub rail: Rail,
    /// Rail transition during this step, if any.
    pub event: Option<RailEvent>,
}

/// A 1S Li-ion cell (see the module doc for the model).
#[derive(Debug, Clone, PartialEq)]
pub struct Battery {
    config: BatteryConfig,
    charge_ah: f64,
    temperature_c: f64,
    rail: PowerRail,
    throughput_ah: f64,
}

fn positive(name: &'static str, value: f64) -> Result<(), BatteryConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BatteryConfigError::NotPositive { name, value })
    }
}

impl BatteryConfig {
    /// Check every parameter.
    ///
    /// # Errors
    /// The first [`BatteryConfigError`] found.
    pub fn validate(&self) -> Result<(), BatteryConfigError> {
        positive("capacity_ah", self.capacity_ah)?;
        positive("internal_resistance_ohm", self.internal_resistance_ohm)?;
        positive("heat_capacity_j_per_k", self.heat_capacity_j_per_k)?;
        positive(
            "thermal_resistance_k_per_w",
            self.thermal_resistance_k_per_w,
        )?;
        positive("brownout_v", self.brownout_v)?;
        positive("recovery_v", self.recovery_v)?;
        if !(0.0..=1.0).contains(&self.initial_soc) {
            return Err(BatteryConfigError::OutOfRange {
                name: "initial_soc",
                value: self.initial_soc,
            });
        }
        if !self.ambient_c.is_finite() {
            return Err(BatteryConfigError::OutOfRange {
                name: "ambient_c",
                value: self.ambient_c,
            });
        }
        if self.recovery_v <= self.brownout_v {
            return Err(BatteryConfigError::NoHysteresis {
                brownout_v: self.brownout_v,
                recovery_v: self.recovery_v,
            });
        }
        let curve = &self.ocv_curve;
        if curve.len() < 2 {
            return Err(BatteryConfigError::BadOcvCurve { index: curve.len() });
        }
        for (i, p) in curve.iter().enumerate() {
            let first_ok = i != 0 || p.soc == 0.0;
            let last_ok = i + 1 != curve.len() || p.soc == 1.0;
            let rising = i == 0 || (p.soc > curve[i - 1].soc && p.ocv_v >= curve[i - 1].ocv_v);
            let finite = p.soc.is_finite() && p.ocv_v.is_finite() && p.ocv_v > 0.0;
            if !(finite && first_ok && last_ok && rising) {
                return Err(BatteryConfigError::BadOcvCurve { index: i });
            }
        }
        Ok(())
    }
}

impl Battery {
    /// A cell at `config.initial_soc`, at ambient temperature, rail on if the
    /// open-circuit voltage is above `recovery_v` (a robot switched on with a
    /// charged cell), otherwise browned out.
    ///
    /// # Errors
    /// [`BatteryConfigError`] from [`BatteryConfig::validate`].
    pub fn new(config: BatteryConfig) -> Result<Self, BatteryConfigError> {
        config.validate()?;
        let mut battery = Self {
            charge_ah: config.initial_soc * config.capacity_ah,
            temperature_c: config.ambient_c,
            rail: PowerRail::new(Rail::On),
            throughput_ah: 0.0,
            config,
        };
        if battery.ocv_v() <= battery.config.recovery_v {
            battery.rail = PowerRail::new(Rail::BrownedOut);
        }
        Ok(battery)
    }

    /// The configuration in use.
    pub const fn config(&self) -> &BatteryConfig {
        &self.config
    }

    /// State of charge, 0 ..= 1.
    pub fn soc(&self) -> f64 {
        self.charge_ah / self.config.capacity_ah
    }

    /// Remaining charge.
    pub const fn charge_ah(&self) -> f64 {
        self.charge_ah
    }

    /// Open-circuit voltage at the present state of charge.
    pub fn ocv_v(&self) -> f64 {
        ocv_at(&self.config.ocv_curve, self.soc())
    }

    /// Internal resistance.
    pub const fn internal_resistance_ohm(&self) -> f64 {
        self.config.internal_resistance_ohm
    }

    /// Terminal voltage if `current_a` flowed now (positive = discharging).
    pub fn terminal_v(&self, current_a: f64) -> f64 {
        self.ocv_v() - current_a * self.config.internal_resistance_ohm
    }

    /// Cell temperature.
    pub const fn temperature_c(&self) -> f64 {
        self.temperature_c
    }

    /// Rail state.
    pub const fn rail(&self) -> Rail {
        self.rail.state()
    }

    /// Brownouts so far.
    pub const fn brownouts(&self) -> u32 {
        self.rail.brownouts()
    }

    /// Recoveries (boots after a brownout) so far.
    pub const fn recoveries(&self) -> u32 {
        self.rail.recoveries()
    }

    /// Total charge moved in either direction (for cycle counting).
    pub const fn throughput_ah(&self) -> f64 {
        self.throughput_ah
    }

    /// Change the ambient temperature (e.g. a scenario's hot room).
    ///
    /// # Errors
    /// [`BatteryConfigError::OutOfRange`] for a non-finite value.
    pub fn set_ambient_c(&mut self, ambient_c: f64) -> Result<(), BatteryConfigError> {
        if !ambient_c.is_finite() {
            return Err(BatteryConfigError::OutOfRange {
                name: "ambient_c",
                value: ambient_c,
            });
        }
        self.config.ambient_c = ambient_c;
        Ok(())
    }

    /// Advance by `dt_s` with `current_a` flowing (positive = discharging,
    /// negative = charging). The terminal voltage that decides the rail is
    /// the one under this step's current.
    ///
    /// # Errors
    /// [`BatteryStepError`] for a non-finite current or a bad time step;
    /// nothing changes then.
    pub fn step(&mut self, current_a: f64, dt_s: f64) -> Result<BatteryReading, BatteryStepError> {
        if !current_a.is_finite() {
            return Err(BatteryStepError::NonFiniteCurrent { current_a });
        }
        if !(dt_s.is_finite() && dt_s >= 0.0) {
            return Err(BatteryStepError::BadTimeStep { dt_s });
        }
        let c = &self.config;
        let dq_ah = current_a * dt_s / 3600.0;
        self.charge_ah = (self.charge_ah - dq_ah).clamp(0.0, c.capacity_ah);
        self.throughput_ah += dq_ah.abs();

        // Implicit Euler of C·dT/dt = P − (T − T_amb)/R_th: unconditionally stable.
        let heat_w = current_a * current_a * c.internal_resistance_ohm;
        let k = dt_s / (c.heat_capacity_j_per_k * c.thermal_resistance_k_per_w);
        self.temperature_c =
            (self.temperature_c + k * c.ambient_c + dt_s * heat_w / c.heat_capacity_j_per_k)
                / (1.0 + k);

        let terminal_v = self.terminal_v(current_a);
        let event = self
            .rail
            .follow(terminal_v, self.config.brownout_v, self.config.recovery_v);
        Ok(BatteryReading {
            terminal_v,
            current_a,
            soc: self.soc(),
            temperature_c: self.temperature_c,
            heat_w,
            rail: self.rail.state(),
            event,
        })
    }
}

/// Piecewise-linear interpolation of a validated curve; `soc` is clamped.
fn ocv_at(curve: &[OcvPoint], soc: f64) -> f64 {
    let soc = soc.clamp(0.0, 1.0);
    let mut prev = match curve.first() {
        Some(p) => *p,
        None => return 0.0,
    };
    for &p in curve.iter().skip(1) {
        if soc <= p.soc {
            let span = p.soc - prev.soc;
            return prev.ocv_v + (p.ocv_v - prev.ocv_v) * (soc - prev.soc) / span;
        }
        prev = p;
    }
    prev.ocv_v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(config: BatteryConfig) -> Battery {
        match Battery::new(config) {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        }
    }

    fn step(b: &mut Battery, i: f64, dt: f64) -> BatteryReading {
        match b.step(i, dt) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn a_constant_one_amp_discharge_lasts_about_the_capacity_in_hours() {
        // Charge conservation: t = Q / I. 1 A from full to brownout ≈ 2.0 Ah / 1 A = 2 h,
        // short only by the charge left when the sagging voltage hits the cutoff.
        let mut b = cell(BatteryConfig::default());
        let dt = 1.0;
        let mut t_s = 0.0;
        while b.rail() == Rail::On && t_s < 10.0 * 3600.0 {
            step(&mut b, 1.0, dt);
            t_s += dt;
        }
        let hours = t_s / 3600.0;
        let error = (hours - 2.0).abs() / 2.0;
        eprintln!(
            "1 A discharge: {hours:.4} h of 2 h rated, error {:.2} %",
            error * 100.0
        );
        assert!(
            error < 0.05,
            "ran {hours:.4} h, error {:.2} %",
            error * 100.0
        );
    }

    #[test]
    fn terminal_voltage_sags_by_current_times_resistance() {
        // Ohm's law across the internal resistance: v(0) − v(i) = i·r.
        let b = cell(BatteryConfig {
            initial_soc: 0.5,
            ..BatteryConfig::default()
        });
        for i in [0.1, 0.5, 1.0, 2.5, -1.0] {
            let sag = b.terminal_v(0.0) - b.terminal_v(i);
            assert!((sag - i * 0.07).abs() < 1e-12, "i = {i}, sag = {sag}");
        }
        assert!((b.ocv_v() - 3.79).abs() < 1e-12);
    }

    #[test]
    fn coulomb_counting_moves_charge_by_current_times_time() {
        // dQ = −I·dt: 0.5 A for 1 h is 0.5 Ah, i.e. 25 % of a 2 Ah cell.
        let mut b = cell(BatteryConfig {
            initial_soc: 0.8,
            ..BatteryConfig::default()
        });
        for _ in 0..3600 {
            step(&mut b, 0.5, 1.0);
        }
        assert!((b.soc() - 0.55).abs() < 1e-9, "soc {}", b.soc());
        for _ in 0..3600 {
            step(&mut b, -0.5, 1.0);
        }
        assert!((b.soc() - 0.8).abs() < 1e-9, "soc {}", b.soc());
        assert!((b.throughput_ah() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn joule_heating_settles_at_ambient_plus_power_times_thermal_resistance() {
        // Steady state of C·dT/dt = I²R − (T − T_amb)/R_th: T = T_amb + I²R·R_th.
        let mut b = cell(BatteryConfig::default());
        let i: f64 = 2.0;
        for _ in 0..20_000 {
            step(&mut b, i, 1.0);
            if b.soc() < 0.2 {
                break;
            }
        }
        // τ = C·R_th = 900 s; after ≥ 2600 s we are within e^-2.9 of steady state.
        let expected = 25.0 + i * i * 0.07 * 20.0;
        assert!(
            (b.temperature_c() - expected).abs() < 0.06 * (expected - 25.0),
            "T {}",
            b.temperature_c()
        );
    }

    #[test]
    fn brownout_hysteresis_prevents_a_boot_loop() {
        // Ohmic rebound: when the load is shed at brownout the voltage jumps by I·R;
        // it stays below recovery_v, so the rail stays off until real charge arrives.
        let mut b = cell(BatteryConfig {
            initial_soc: 0.1,
            ..BatteryConfig::default()
        });
        assert_eq!(b.rail(), Rail::On);
        while b.rail() == Rail::On {
            step(&mut b, 1.5, 1.0);
        }
        assert_eq!(b.brownouts(), 1);
        // The robot is off: only a 50 µA quiescent drain for an hour.
        for _ in 0..3600 {
            let r = step(&mut b, 50e-6, 1.0);
            assert_eq!(r.rail, Rail::BrownedOut, "rebooted at {} V", r.terminal_v);
        }
        // Charging at the dock brings it back, once.
        let mut events = Vec::new();
        for _ in 0..3600 {
            if let Some(e) = step(&mut b, -1.0, 1.0).event {
                events.push(e);
            }
        }
        assert_eq!(events, vec![RailEvent::Recovered]);
        assert_eq!(b.recoveries(), 1);
        assert_eq!(b.brownouts(), 1);
    }

    #[test]
    fn a_flat_cell_starts_browned_out() {
        let b = cell(BatteryConfig {
            initial_soc: 0.0,
            ..BatteryConfig::default()
        });
        assert_eq!(b.rail(), Rail::BrownedOut);
    }

    #[test]
    fn bad_inputs_are_refused_and_change_nothing() {
        let mut b = cell(BatteryConfig::default());
        let before = b.clone();
        assert!(b.step(f64::NAN, 1.0).is_err());
        assert!(b.step(f64::INFINITY, 1.0).is_err());
        assert!(b.step(1.0, -1.0).is_err());
        assert!(b.step(1.0, f64::NAN).is_err());
        assert_eq!(b, before);
    }

    #[test]
    fn malformed_configs_are_refused() {
        let d = BatteryConfig::default;
        assert!(
            Battery::new(BatteryConfig {
                capacity_ah: 0.0,
                ..d()
            })
            .is_err()
        );
        assert!(
            Battery::new(BatteryConfig {
                internal_resistance_ohm: f64::NAN,
                ..d()
            })
            .is_err()
        );
        assert!(
            Battery::new(BatteryConfig {
                initial_soc: 1.5,
                ..d()
            })
            .is_err()
        );
        assert!(
            Battery::new(BatteryConfig {
                recovery_v: 2.9,
                ..d()
            })
            .is_err()
        );
        assert!(
            Battery::new(BatteryConfig {
                ocv_curve: vec![],
                ..d()
            })
            .is_err()
        );
        let mut falling = DEFAULT_OCV_CURVE.to_vec();
        falling[3].ocv_v = 3.0;
        assert!(
            Battery::new(BatteryConfig {
                ocv_curve: falling,
                ..d()
            })
            .is_err()
        );
    }
}
