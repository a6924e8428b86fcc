//! A brushed DC gearmotor behind an H-bridge: PWM duty and supply voltage in,
//! wheel torque and drawn current out.
//!
//! Model (averaged over the PWM period, quasi-static electrically):
//! - the bridge applies `v_a = duty · v_supply` (slow decay: during the off
//!   part of the period the winding is shorted, so braking and back-driving
//!   are modelled, and the supply sees `i_supply = duty · i_motor`, which is
//!   negative when the wheel back-drives the motor);
//! - winding plus bridge resistance `r`, back-EMF `e = k_e · ω_motor`, with
//!   `k_e = k_t` (SI units, one constant for both);
//! - `i_motor = (v_a − e) / r`: at `ω = 0` (a robot pushing a wall) the motor
//!   draws its stall current `v_a / r`, the current the firmware's "pain"
//!   coupling feels;
//! - motor torque `k_t · i` minus Coulomb and viscous friction (stiction: at
//!   rest, friction cancels up to `friction_torque_nm` of drive torque);
//! - a gearbox of `gear_ratio` and `gearbox_efficiency` to the wheel.
//!
//! The winding inductance (L/R ≈ 0.1 ms for an N20) is far below any physics
//! step, so current follows voltage instantly; that is why the model has no
//! state and [`Motor::drive`] is a pure function.
//!
//! Default parameters: an N20-class 6 V, ~300 rpm (50:1) gearmotor run from a
//! 1S cell through a DRV8833-class bridge, driving a 0.02 m wheel of a 0.6 kg,
//! 0.16 m robot: stall ≈ 0.36 A at 3.7 V, free wheel speed ≈ 19 rad/s
//! (≈ 0.38 m/s), stall wheel torque ≈ 0.04 N·m (≈ 2 N of traction per wheel).
//!
//! What it must not know: the physics world (it gets the wheel's angular
//! velocity, returns a torque), the battery (it gets a voltage, returns a
//! current), the firmware.
//!
//! Invariants: no input panics; non-finite inputs are refused; duty outside
//! `-1 ..= 1` is saturated (as the PWM peripheral would) and reported.

/// Parameters of one gearmotor and its bridge channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorConfig {
    /// Winding resistance.
    pub winding_resistance_ohm: f64,
    /// H-bridge on-resistance in the current path (high + low side).
    pub bridge_resistance_ohm: f64,
    /// Torque constant `k_t` [N·m/A], equal to the back-EMF constant `k_e` [V·s/rad].
    pub k_t_nm_per_a: f64,
    /// Motor revolutions per wheel revolution.
    pub gear_ratio: f64,
    /// Fraction of motor torque that reaches the wheel, 0 < η ≤ 1.
    pub gearbox_efficiency: f64,
    /// Coulomb (dry) friction torque at the motor shaft.
    pub friction_torque_nm: f64,
    /// Viscous friction at the motor shaft [N·m·s/rad].
    pub viscous_nm_s_per_rad: f64,
    /// Wheel radius, for the force and speed helpers.
    pub wheel_radius_m: f64,
}

impl Default for MotorConfig {
    fn default() -> Self {
        Self {
            winding_resistance_ohm: 9.6,
            bridge_resistance_ohm: 0.4,
            k_t_nm_per_a: 0.0038,
            gear_ratio: 50.0,
            gearbox_efficiency: 0.65,
            // ≈ 20 mA of no-load current worth of dry friction, 10 mA viscous.
            friction_torque_nm: 7.6e-5,
            viscous_nm_s_per_rad: 3.9e-8,
            wheel_radius_m: 0.02,
        }
    }
}

/// Why a [`MotorConfig`] was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MotorConfigError {
    /// A parameter that must be finite and > 0 is not.
    #[error("motor parameter `{name}` = {value} must be finite and > 0")]
    NotPositive {
        /// The field name in [`MotorConfig`].
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter that must be finite and ≥ 0 (or ≤ 1 for efficiency) is not.
    #[error(
        "motor parameter `{name}` = {value} is out of range; hint: friction >= 0, 0 < efficiency <= 1"
    )]
    OutOfRange {
        /// The field name in [`MotorConfig`].
        name: &'static str,
        /// The value given.
        value: f64,
    },
}

/// Why a drive evaluation was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MotorInputError {
    /// One input is NaN or infinite.
    #[error("motor input `{name}` = {value} is not finite")]
    NonFinite {
        /// `duty`, `supply_v` or `wheel_speed_rad_s`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The supply voltage is negative (the bridge cannot run reversed).
    #[error("motor supply {supply_v} V is negative")]
    NegativeSupply {
        /// The value given.
        supply_v: f64,
    },
}

/// The electrical and mechanical result of one drive evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorDrive {
    /// Torque the gearbox applies to the wheel, positive = forward.
    pub wheel_torque_nm: f64,
    /// Current in the winding (signed with the applied voltage).
    pub motor_current_a: f64,
    /// Current drawn from the supply (negative = regenerating into it).
    pub supply_current_a: f64,
    /// Back-EMF at this speed.
    pub back_emf_v: f64,
    /// Voltage the bridge applies on average.
    pub applied_v: f64,
    /// Heat in winding and bridge, `i²·r`.
    pub heat_w: f64,
    /// The duty actually applied (saturated to `-1 ..= 1`).
    pub duty: f64,
    /// Whether the commanded duty had to be saturated.
    pub duty_saturated: bool,
}

/// One gearmotor (stateless: see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motor {
    config: MotorConfig,
}

fn finite(name: &'static str, value: f64) -> Result<f64, MotorInputError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MotorInputError::NonFinite { name, value })
    }
}

impl MotorConfig {
    /// Check every parameter.
    ///
    /// # Errors
    /// The first [`MotorConfigError`] found.
    pub fn validate(&self) -> Result<(), MotorConfigError> {
        let positive = [
            ("winding_resistance_ohm", self.winding_resistance_ohm),
            ("k_t_nm_per_a", self.k_t_nm_per_a),
            ("gear_ratio", self.gear_ratio),
            ("wheel_radius_m", self.wheel_radius_m),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(MotorConfigError::NotPositive { name, value });
            }
        }
        let non_negative = [
            ("bridge_resistance_ohm", self.bridge_resistance_ohm),
            ("friction_torque_nm", self.friction_torque_nm),
            ("viscous_nm_s_per_rad", self.viscous_nm_s_per_rad),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(MotorConfigError::OutOfRange { name, value });
            }
        }
        let eta = self.gearbox_efficiency;
        if !(eta > 0.0 && eta <= 1.0) {
            return Err(MotorConfigError::OutOfRange {
                name: "gearbox_efficiency",
                value: eta,
            });
        }
        Ok(())
    }

    /// Total resistance in the current path.
    pub fn circuit_resistance_ohm(&self) -> f64 {
        self.winding_resistance_ohm + self.bridge_resistance_ohm
    }
}

impl Motor {
    /// A motor with `config`.
    ///
    /// # Errors
    /// [`MotorConfigError`] from [`MotorConfig::validate`].
    pub fn new(config: MotorConfig) -> Result<Self, MotorConfigError> {
        config.validate()?;
        Ok(Self { config })
    }

    /// The configuration in use.
    pub const fn config(&self) -> &MotorConfig {
        &self.config
    }

    /// Stall current at full duty: `v / r` (ω = 0, no back-EMF).
    pub fn stall_current_a(&self, supply_v: f64) -> f64 {
        supply_v / self.config.circuit_resistance_ohm()
    }

    /// How steeply the wheel torque falls with wheel speed, N·m·s/rad: back-EMF
    /// through the winding plus viscous friction, seen at the wheel. A model
    /// that integrates a light wheel needs it to stay stable.
    pub fn wheel_damping_nm_s_per_rad(&self) -> f64 {
        let c = &self.config;
        let shaft =
            c.k_t_nm_per_a * c.k_t_nm_per_a / c.circuit_resistance_ohm() + c.viscous_nm_s_per_rad;
        shaft * c.gear_ratio * c.gear_ratio * c.gearbox_efficiency
    }

    /// Steady free-running wheel speed at full duty, friction included:
    /// where `k_t·(v − k_e·ω)/r = τ_c + b·ω`. Ideal (frictionless) it is `v / k_e / gear_ratio`.
    pub fn no_load_wheel_speed_rad_s(&self, supply_v: f64) -> f64 {
        let c = &self.config;
        let r = c.circuit_resistance_ohm();
        let k = c.k_t_nm_per_a;
        let omega_m = ((k * supply_v / r) - c.friction_torque_nm).max(0.0)
            / (k * k / r + c.viscous_nm_s_per_rad);
        omega_m / c.gear_ratio
    }

    /// Evaluate the motor at a duty (−1 ..= 1, saturated), a supply voltage
    /// and the wheel's angular velocity (positive = forward).
    ///
    /// # Errors
    /// [`MotorInputError`] for a non-finite input or a negative supply.
    pub fn drive(
        &self,
        duty: f64,
        supply_v: f64,
        wheel_speed_rad_s: f64,
    ) -> Result<MotorDrive, MotorInputError> {
        let duty_in = finite("duty", duty)?;
        let supply_v = finite("supply_v", supply_v)?;
        let wheel_speed_rad_s = finite("wheel_speed_rad_s", wheel_speed_rad_s)?;
        if supply_v < 0.0 {
            return Err(MotorInputError::NegativeSupply { supply_v });
        }
        let c = &self.config;
        let duty = duty_in.clamp(-1.0, 1.0);
        let r = c.circuit_resistance_ohm();
        let omega_m = wheel_speed_rad_s * c.gear_ratio;
        let applied_v = duty * supply_v;
        let back_emf_v = c.k_t_nm_per_a * omega_m;
        let motor_current_a = (applied_v - back_emf_v) / r;
        let electromagnetic_nm = c.k_t_nm_per_a * motor_current_a;
        let motor_torque_nm = if omega_m == 0.0 {
            // Stiction: friction holds the shaft until the drive torque exceeds it.
            electromagnetic_nm.signum() * (electromagnetic_nm.abs() - c.friction_torque_nm).max(0.0)
        } else {
            electromagnetic_nm
                - c.friction_torque_nm * omega_m.signum()
                - c.viscous_nm_s_per_rad * omega_m
        };
        Ok(MotorDrive {
            wheel_torque_nm: motor_torque_nm * c.gear_ratio * c.gearbox_efficiency,
            motor_current_a,
            supply_current_a: duty * motor_current_a,
            back_emf_v,
            applied_v,
            heat_w: motor_current_a * motor_current_a * r,
            duty,
            duty_saturated: duty != duty_in,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motor() -> Motor {
        match Motor::new(MotorConfig::default()) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    }

    fn drive(m: &Motor, duty: f64, v: f64, w: f64) -> MotorDrive {
        match m.drive(duty, v, w) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn a_stalled_motor_draws_supply_voltage_over_resistance() {
        // Ohm's law with no back-EMF: at ω = 0, i = v / r.
        let m = motor();
        for v in [3.0, 3.7, 4.2] {
            let d = drive(&m, 1.0, v, 0.0);
            assert!((d.motor_current_a - v / 10.0).abs() < 1e-12);
            assert!((d.motor_current_a - m.stall_current_a(v)).abs() < 1e-12);
            assert!(
                d.wheel_torque_nm > 0.03,
                "stall torque {}",
                d.wheel_torque_nm
            );
        }
        // Pushing a wall backwards is the same current, reversed.
        let d = drive(&m, -1.0, 3.7, 0.0);
        assert!((d.motor_current_a + 0.37).abs() < 1e-12);
        assert!((d.supply_current_a - 0.37).abs() < 1e-12);
    }

    #[test]
    fn the_free_wheel_settles_near_supply_voltage_over_back_emf_constant() {
        // Back-EMF balances the supply: ω_motor ≈ v / k_e, less a little for friction.
        let m = motor();
        let v = 3.7;
        let ideal_wheel = v / 0.0038 / 50.0;
        // Integrate a free wheel (rotor inertia reflected through the gearbox).
        let inertia = 1e-7 * 50.0 * 50.0;
        let (mut w, dt) = (0.0_f64, 1e-4);
        for _ in 0..50_000 {
            w += drive(&m, 1.0, v, w).wheel_torque_nm / inertia * dt;
        }
        assert!(
            (w - ideal_wheel).abs() / ideal_wheel < 0.08,
            "w {w}, ideal {ideal_wheel}"
        );
        assert!((w - m.no_load_wheel_speed_rad_s(v)).abs() < 1e-3 * ideal_wheel);
        let surface_m_s = w * 0.02;
        assert!((0.3..0.45).contains(&surface_m_s), "{surface_m_s} m/s");
    }

    #[test]
    fn current_falls_as_speed_rises() {
        // i = (v − k_e·ω)/r is strictly decreasing in ω.
        let m = motor();
        let mut last = f64::INFINITY;
        for k in 0..20 {
            let i = drive(&m, 1.0, 3.7, f64::from(k)).motor_current_a;
            assert!(i < last);
            last = i;
        }
    }

    #[test]
    fn a_back_driven_motor_regenerates_into_the_supply() {
        // When back-EMF exceeds the applied voltage, current (and power) reverse.
        let m = motor();
        let d = drive(&m, 0.5, 3.7, 30.0);
        assert!(d.back_emf_v > d.applied_v);
        assert!(d.supply_current_a < 0.0);
        assert!(d.wheel_torque_nm < 0.0);
    }

    #[test]
    fn half_duty_halves_the_stall_current_and_quarters_the_supply_current() {
        // Averaged PWM: v_a = d·v, so i_motor = d·v/r and i_supply = d·i_motor.
        let m = motor();
        let full = drive(&m, 1.0, 3.7, 0.0);
        let half = drive(&m, 0.5, 3.7, 0.0);
        assert!((half.motor_current_a - full.motor_current_a / 2.0).abs() < 1e-12);
        assert!((half.supply_current_a - full.supply_current_a / 4.0).abs() < 1e-12);
    }

    #[test]
    fn stiction_holds_a_weakly_driven_wheel() {
        // Dry friction at rest cancels any drive torque below the friction torque.
        let m = motor();
        let d = drive(&m, 0.01, 3.7, 0.0);
        assert_eq!(d.wheel_torque_nm, 0.0);
        assert!(d.motor_current_a > 0.0);
    }

    #[test]
    fn bad_inputs_are_refused_or_saturated() {
        let m = motor();
        assert!(m.drive(f64::NAN, 3.7, 0.0).is_err());
        assert!(m.drive(1.0, f64::INFINITY, 0.0).is_err());
        assert!(m.drive(1.0, 3.7, f64::NAN).is_err());
        assert!(m.drive(1.0, -1.0, 0.0).is_err());
        let d = drive(&m, 3.0, 3.7, 0.0);
        assert!(d.duty_saturated);
        assert_eq!(d.duty, 1.0);
        assert!(
            Motor::new(MotorConfig {
                gearbox_efficiency: 1.5,
                ..MotorConfig::default()
            })
            .is_err()
        );
        assert!(
            Motor::new(MotorConfig {
                winding_resistance_ohm: 0.0,
                ..MotorConfig::default()
            })
            .is_err()
        );
    }
}
