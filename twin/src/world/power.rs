//! A robot's power train, stepped per substep against the dock's power stage.
//!
//! What it does: turns duty commands into wheel torques through the gearmotor
//! model (`crate::motor`), drains the cell (`crate::battery`) with motor, logic and
//! LED currents, and, while the pins close the charging circuit, solves the
//! circuit between the station's CC/CV power stage and the cell through the
//! contact resistance; it says what the station's own ADCs would measure, and
//! the world steps the one station on the inputs of the robot on its pins.
//! It also integrates the MCU's and the body's first-order thermal models.
//!
//! What it must not know: rapier, sensors, the firmware.
//!
//! Invariants: battery current is positive while discharging; when the rail is
//! browned out the bridge coasts (no motor torque, no motor current) and the
//! logic draws nothing; charging current is zero unless the circuit is closed
//! and the station's output is enabled; nothing here reads a clock.

use crate::battery::{Battery, BatteryConfig};
use crate::motor::{Motor, MotorConfig};
use crate::power_rail::{Rail, RailEvent};

use super::config::{PowerConfig, RobotConfig};
use super::error::WorldError;
use crate::dock_circuit::{ChargerSource, ChargerStage, DockContact, charge_flow};
use emergent_station::{SourceCommand, StationInputs};

/// One substep's electrical picture (ground truth and sensor source).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PowerSample {
    /// Cell terminal voltage, volts.
    pub battery_v: f32,
    /// Cell current, amperes, positive discharging.
    pub battery_current_a: f32,
    /// Motor supply currents (left, right), amperes.
    pub motor_current_a: [f32; 2],
    /// Current delivered by the dock into the robot, amperes.
    pub charge_current_a: f32,
    /// Voltage at the station's side of the contacts, volts.
    pub station_contact_v: f32,
    /// Heat dissipated inside the body (motors, cell, logic), watts.
    pub body_heat_w: f32,
    /// Logic power, watts.
    pub logic_w: f32,
}

/// A robot's electrics.
#[derive(Debug, Clone)]
pub struct PowerTrain {
    /// The cell.
    pub battery: Battery,
    motors: [Motor; 2],
    cfg: PowerConfig,
    /// Last substep's electrical picture.
    pub last: PowerSample,
    /// MCU die temperature, °C.
    pub mcu_temp_c: f32,
    /// Air inside the shell above its surroundings, kelvin.
    pub body_rise_k: f32,
    /// Brownouts so far.
    pub brownouts: u32,
    /// Recoveries (boots after a brownout) so far.
    pub recoveries: u32,
}

fn battery_config(cfg: &PowerConfig, ambient_c: f32, soc: f32) -> BatteryConfig {
    BatteryConfig {
        capacity_ah: f64::from(cfg.capacity_ah),
        internal_resistance_ohm: f64::from(cfg.internal_resistance_ohm),
        initial_soc: f64::from(soc),
        ambient_c: f64::from(ambient_c),
        brownout_v: f64::from(cfg.brownout_v),
        recovery_v: f64::from(cfg.restart_v),
        ..BatteryConfig::default()
    }
}

impl PowerTrain {
    /// Builds cell and motors from the configuration.
    pub fn new(cfg: &PowerConfig, robot: &RobotConfig, ambient_c: f32) -> Result<Self, WorldError> {
        let battery = Battery::new(battery_config(cfg, ambient_c, cfg.initial_soc))
            .map_err(WorldError::Battery)?;
        let motor_cfg = MotorConfig {
            wheel_radius_m: f64::from(robot.wheel_radius_m),
            ..MotorConfig::default()
        };
        let motor = Motor::new(motor_cfg).map_err(WorldError::Motor)?;
        let v = battery.terminal_v(0.0) as f32;
        Ok(Self {
            battery,
            motors: [motor, motor],
            cfg: cfg.clone(),
            last: PowerSample {
                battery_v: v,
                ..PowerSample::default()
            },
            mcu_temp_c: ambient_c,
            body_rise_k: 0.0,
            brownouts: 0,
            recoveries: 0,
        })
    }

    /// Whether the robot's electronics are powered.
    pub fn rail_on(&self) -> bool {
        self.battery.rail() == Rail::On
    }

    /// Wheel torques for this substep, from duties and wheel speeds; records the
    /// motor currents drawn.
    pub fn motor_torques(&mut self, duty: [f32; 2], wheel_speed_rad_s: [f32; 2]) -> [f32; 2] {
        let mut torque = [0.0f32; 2];
        let v = f64::from(self.last.battery_v.max(0.0));
        for i in 0..2 {
            if !self.rail_on() {
                // A dead MCU leaves the bridge inputs low: the DRV8833 coasts.
                self.last.motor_current_a[i] = 0.0;
                continue;
            }
            match self.motors[i].drive(f64::from(duty[i]), v, f64::from(wheel_speed_rad_s[i])) {
                Ok(d) => {
                    torque[i] = d.wheel_torque_nm as f32;
                    self.last.motor_current_a[i] = d.supply_current_a as f32;
                    self.last.body_heat_w += d.heat_w as f32;
                }
                Err(_) => self.last.motor_current_a[i] = 0.0,
            }
        }
        torque
    }

    /// Each motor's [`Motor::wheel_damping_nm_s_per_rad`]; zero while the rail
    /// is off, since a coasting bridge leaves the winding open.
    pub fn motor_damping(&self) -> [f32; 2] {
        if self.rail_on() {
            self.motors.map(|m| m.wheel_damping_nm_s_per_rad() as f32)
        } else {
            [0.0; 2]
        }
    }

    /// Advances the electrics by one substep against the station's output
    /// `source`. `contact` is the closed charging loop, if the pins close
    /// it; `local_air_c` is the air around the robot, `dock_block_c` the
    /// station's contact block. Returns a rail transition and what the
    /// station's ADCs would read of this robot's side of the contacts.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        dt_s: f32,
        led_level: f32,
        source: SourceCommand,
        contact: Option<DockContact>,
        now_ms: u32,
        local_air_c: f32,
        dock_block_c: f32,
    ) -> (Option<RailEvent>, StationInputs) {
        let on = self.rail_on();
        let logic_a = if on {
            self.cfg.logic_current_a + self.cfg.led_current_a * led_level.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let motor_a: f32 = self.last.motor_current_a.iter().sum();
        // A back-driven motor returns current to the node; the node still draws
        // the logic load, and the circuit model wants a non-negative load.
        let load_a = (logic_a + motor_a).max(0.0);
        let regen_a = (logic_a + motor_a).min(0.0);

        let source = ChargerSource::from(source);
        let flow = charge_flow(
            source,
            ChargerStage::Healthy,
            contact,
            &self.battery,
            f64::from(load_a),
        );
        let (battery_current_a, charge_a, station_v) = match flow {
            Ok(f) => (
                f.battery_current_a as f32 + regen_a,
                f.station_current_a as f32,
                f.station_v,
            ),
            Err(_) => (load_a + regen_a, 0.0, 0.0),
        };
        let inputs = match flow {
            Ok(f) => f.station_inputs(now_ms, f64::from(dock_block_c)),
            Err(_) => StationInputs {
                now_ms,
                contact_mv: 0,
                contact_ma: 0,
                temperature_dc: (dock_block_c * 10.0) as i16,
            },
        };
        let reading = match self
            .battery
            .step(f64::from(battery_current_a), f64::from(dt_s))
        {
            Ok(r) => r,
            Err(_) => return (None, inputs),
        };
        self.last.battery_v = reading.terminal_v as f32;
        self.last.battery_current_a = battery_current_a;
        self.last.charge_current_a = charge_a;
        self.last.station_contact_v = station_v as f32;
        self.last.logic_w = logic_a * self.last.battery_v;
        let body_heat = self.last.body_heat_w + reading.heat_w as f32 + self.last.logic_w;

        // First-order thermal lags, implicit so any dt is stable.
        let k = dt_s / self.cfg.mcu_thermal_tau_s;
        let mcu_target = local_air_c
            + self.body_rise_k
            + self.cfg.mcu_thermal_resistance_k_per_w * self.last.logic_w;
        self.mcu_temp_c = (self.mcu_temp_c + k * mcu_target) / (1.0 + k);
        let kb = dt_s / self.cfg.body_thermal_tau_s;
        let body_target = self.cfg.body_thermal_resistance_k_per_w * body_heat;
        self.body_rise_k = (self.body_rise_k + kb * body_target) / (1.0 + kb);
        self.last.body_heat_w = 0.0;

        match reading.event {
            Some(RailEvent::BrownedOut) => self.brownouts += 1,
            Some(RailEvent::Recovered) => self.recoveries += 1,
            None => {}
        }
        (reading.event, inputs)
    }

    /// Sets the state of charge (a caretaker swaps or drains the cell). The cell
    /// model has no setter, so the cell is rebuilt at this charge; its temperature
    /// restarts at ambient.
    pub fn set_soc(&mut self, soc: f32, ambient_c: f32) -> Result<(), WorldError> {
        let battery =
            Battery::new(battery_config(&self.cfg, ambient_c, soc)).map_err(WorldError::Battery)?;
        self.battery = battery;
        self.last.battery_v = self.battery.terminal_v(0.0) as f32;
        Ok(())
    }
}
