//! The dock controller charging the robot's cell through the contact
//! circuit, without the physics world: station ↔ charger circuit ↔ battery.
//!
//! Invariant defended: the dock charges a cell only through physics — it
//! recognises the cell by the voltage it presents, charges CC then CV to
//! FULL, trips each protection, and no current flows without contact.
//!
//! In these tests the dock's thermistor reads the cell temperature (it sits
//! in the contact block pressed against the robot's cell pack).

use emergent_station::{
    ChargePhase, EmitterProfiles, Fault, Station, StationConfig, StationOutput, StationState,
};
use emergent_twin::battery::{Battery, BatteryConfig};
use emergent_twin::dock_circuit::{
    ChargeFlow, ChargerSource, ChargerStage, DockContact, DockingPolarity, charge_flow,
};
use emergent_twin::power_rail::Rail;

const STEP_MS: u32 = 100;
/// Robot electronics while powered (ESP32-C3 and sensors, motors idle).
const ROBOT_LOAD_A: f64 = 0.08;

const PINS: DockContact = DockContact {
    resistance_ohm: 0.05,
    polarity: DockingPolarity::Normal,
};

struct Bench {
    station: Station,
    battery: Battery,
    stage: ChargerStage,
    contact: Option<DockContact>,
    source: ChargerSource,
    now_ms: u32,
}

impl Bench {
    fn new(soc: f64, ambient_c: f64) -> Self {
        let battery = Battery::new(BatteryConfig {
            initial_soc: soc,
            ambient_c,
            ..BatteryConfig::default()
        });
        let station = Station::new(StationConfig::default());
        match (battery, station) {
            (Ok(battery), Ok(station)) => Self {
                station,
                battery,
                stage: ChargerStage::Healthy,
                contact: Some(PINS),
                source: ChargerSource {
                    enabled: false,
                    voltage_v: 0.0,
                    current_limit_a: 0.0,
                },
                now_ms: 0,
            },
            (b, s) => panic!("bench setup: {:?} {:?}", b.err(), s.err()),
        }
    }

    /// One control period: the circuit settles under the present command,
    /// the cell integrates it, the dock measures and commands the next period.
    fn tick(&mut self) -> (StationOutput, ChargeFlow) {
        let load_a = match self.battery.rail() {
            Rail::On => ROBOT_LOAD_A,
            Rail::BrownedOut => 0.0,
        };
        let flow = match charge_flow(self.source, self.stage, self.contact, &self.battery, load_a) {
            Ok(f) => f,
            Err(e) => panic!("{e}"),
        };
        if let Err(e) = self
            .battery
            .step(flow.battery_current_a, f64::from(STEP_MS) / 1000.0)
        {
            panic!("{e}");
        }
        let inputs = flow.station_inputs(self.now_ms, self.battery.temperature_c());
        let out = self.station.step(inputs);
        self.source = out.source.into();
        self.now_ms += STEP_MS;
        (out, flow)
    }

    /// Tick until `until` holds or `max_s` pass; returns the last output.
    fn run_until(
        &mut self,
        max_s: u32,
        mut until: impl FnMut(&StationOutput, &ChargeFlow) -> bool,
    ) -> StationOutput {
        let end = self.now_ms + max_s * 1000;
        loop {
            let (out, flow) = self.tick();
            if until(&out, &flow) || self.now_ms >= end {
                return out;
            }
        }
    }
}

#[test]
fn a_low_cell_charges_constant_current_then_tapers_at_constant_voltage_to_full() {
    // CC/CV: i = min(I_cc, (V_cv − ocv)/(r_c + r_i)); the CV current decays as the
    // OCV rises toward V_cv, and the charge ends at C/10.
    let mut bench = Bench::new(0.2, 25.0);
    let mut phases: Vec<Option<ChargePhase>> = Vec::new();
    let mut cc_currents = Vec::new();
    let mut cv_samples: Vec<(f64, f64)> = Vec::new();
    let out = bench.run_until(4 * 3600, |out, flow| {
        let phase = if out.state == StationState::Charging {
            out.phase
        } else {
            None
        };
        if phases.last() != Some(&phase) && out.state == StationState::Charging {
            phases.push(phase);
        }
        // `flow` is the period the previous command drove; classify by that command's phase.
        match phases.last() {
            Some(Some(ChargePhase::ConstantCurrent)) => cc_currents.push(flow.station_current_a),
            Some(Some(ChargePhase::ConstantVoltage)) => {
                cv_samples.push((flow.station_v, flow.station_current_a))
            }
            _ => {}
        }
        out.state == StationState::Full
    });
    let t_s = f64::from(bench.now_ms) / 1000.0;
    assert_eq!(out.state, StationState::Full, "not full after {t_s} s");
    assert_eq!(
        phases,
        vec![
            Some(ChargePhase::SoftStart),
            Some(ChargePhase::ConstantCurrent),
            Some(ChargePhase::ConstantVoltage)
        ]
    );
    // CC: the stage holds 1 A (the first sample may still be the ramp's last step).
    assert!(cc_currents.len() > 1000);
    assert!(cc_currents.iter().skip(1).all(|&i| (i - 1.0).abs() < 1e-9));
    // CV: within the 20 mV band the stage may still be current-limited; once the
    // current leaves the limit the contacts sit at 4.2 V while it tapers to C/10.
    assert!(
        cv_samples
            .iter()
            .all(|&(v, _)| v > 4.18 - 0.0005 && v < 4.2 + 1e-9)
    );
    let cv_v_dev = cv_samples
        .iter()
        .filter(|&&(_, i)| i < 1.0 - 1e-9)
        .map(|&(v, _)| (v - 4.2).abs())
        .fold(0.0, f64::max);
    assert!(cv_v_dev < 0.001, "CV deviation {cv_v_dev} V");
    let currents: Vec<f64> = cv_samples.iter().skip(1).map(|&(_, i)| i).collect();
    assert!(
        currents.windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "taper not monotonic"
    );
    let (first, last) = (
        currents.first().copied().unwrap_or(0.0),
        currents.last().copied().unwrap_or(1.0),
    );
    assert!(
        first > 0.9 && last < 0.2 && last > 0.15,
        "taper {first} A → {last} A"
    );
    let cv_s = cv_samples.len() as f64 * f64::from(STEP_MS) / 1000.0;
    let soc = bench.battery.soc();
    assert!(soc > 0.95, "soc at FULL {soc}");
    assert!(
        bench.battery.ocv_v() < 4.2,
        "over-charged: ocv {}",
        bench.battery.ocv_v()
    );
    eprintln!(
        "20 % → FULL in {:.2} h (to CV {:.2} h, CV {:.2} h), soc at FULL {:.3}, taper {first:.3} A → {last:.3} A",
        t_s / 3600.0,
        (t_s - cv_s) / 3600.0,
        cv_s / 3600.0,
        soc
    );
    // FULL switches the stage off and dims the lure.
    let (out, flow) = bench.tick();
    assert_eq!(out.state, StationState::Full);
    assert!(!out.source.enabled);
    assert_eq!(flow.station_current_a, 0.0);
    assert_eq!(out.emitters, EmitterProfiles::default().full);
}

#[test]
fn no_current_flows_without_contact() {
    // Charge conservation: with the circuit open the cell loses exactly load × time.
    let mut bench = Bench::new(0.6, 25.0);
    bench.contact = None;
    let q0 = bench.battery.charge_ah();
    for _ in 0..36_000 {
        let (out, flow) = bench.tick();
        assert_eq!(out.state, StationState::Idle);
        assert!(!out.source.enabled);
        assert_eq!(out.emitters, EmitterProfiles::default().idle);
        assert_eq!(flow.station_current_a, 0.0);
    }
    let lost_ah = q0 - bench.battery.charge_ah();
    assert!(
        (lost_ah - ROBOT_LOAD_A).abs() < 1e-9,
        "lost {lost_ah} Ah in 1 h"
    );
}

#[test]
fn an_opening_contact_stops_the_charge_and_returns_to_idle() {
    let mut bench = Bench::new(0.3, 25.0);
    let out = bench.run_until(60, |out, _| out.phase == Some(ChargePhase::ConstantCurrent));
    assert_eq!(out.phase, Some(ChargePhase::ConstantCurrent));
    bench.contact = None;
    let out = bench.run_until(5, |out, _| out.state == StationState::Idle);
    assert_eq!(out.state, StationState::Idle);
    assert!(!out.source.enabled);
    let (_, flow) = bench.tick();
    assert_eq!(flow.station_current_a, 0.0);
}

#[test]
fn a_full_cell_docking_is_recognised_as_full_and_gets_no_current() {
    let mut bench = Bench::new(0.98, 25.0);
    for _ in 0..100 {
        let (out, flow) = bench.tick();
        assert_ne!(out.state, StationState::Charging);
        assert_eq!(flow.station_current_a, 0.0);
    }
    assert_eq!(bench.station.state(), StationState::Full);
}

#[test]
fn a_failed_current_limit_trips_over_current_and_cuts_the_output() {
    // Ohm's law without a current limit: (4.2 V − 3.6 V) / 0.12 Ω ≈ 5 A ≫ the 1.5 A trip.
    let mut bench = Bench::new(0.2, 25.0);
    bench.stage = ChargerStage::CurrentLimitFailed;
    let mut peak_a: f64 = 0.0;
    let out = bench.run_until(10, |out, flow| {
        peak_a = peak_a.max(flow.station_current_a);
        out.state == StationState::Fault
    });
    assert_eq!(out.fault, Some(Fault::OverCurrent));
    assert!(!out.source.enabled);
    assert!(peak_a > 4.0, "peak {peak_a} A");
    // Latched while the robot stays on the pins; no more current.
    for _ in 0..600 {
        let (out, flow) = bench.tick();
        assert_eq!(out.state, StationState::Fault);
        assert_eq!(out.emitters, EmitterProfiles::default().fault);
        assert_eq!(flow.station_current_a, 0.0);
    }
    eprintln!(
        "failed current limit: peak {peak_a:.2} A for one {STEP_MS} ms period before the trip"
    );
}

#[test]
fn charging_heat_in_a_hot_room_trips_over_temperature_until_the_cell_cools() {
    // Newton cooling with Joule heating: T → T_amb + I²·r·R_th = 44 + 1.4 °C, which crosses
    // the 45 °C charging limit; with the output off the cell relaxes back to ambient.
    let mut bench = Bench::new(0.2, 44.0);
    let out = bench.run_until(2 * 3600, |out, _| out.state == StationState::Fault);
    assert_eq!(out.fault, Some(Fault::OverTemperature));
    let trip_s = f64::from(bench.now_ms) / 1000.0;
    // The dock reads tenths of a degree: 44.95 °C already reads 45.0 °C.
    assert!(bench.battery.temperature_c() >= 44.95);
    // The room stays at 44 °C: the cell never cools to the 40 °C clearing threshold.
    let out = bench.run_until(3600, |out, _| out.state != StationState::Fault);
    assert_eq!(out.state, StationState::Fault);
    // The room cools: the fault clears in place and charging resumes.
    if let Err(e) = bench.battery.set_ambient_c(25.0) {
        panic!("{e}");
    }
    let out = bench.run_until(2 * 3600, |out, _| out.state == StationState::Charging);
    assert_eq!(out.state, StationState::Charging);
    assert!(bench.battery.temperature_c() < 40.05);
    eprintln!("over-temperature tripped {trip_s:.0} s into a charge in a 44 °C room");
}

#[test]
fn a_robot_docked_backwards_trips_reverse_polarity_and_never_gets_current() {
    let mut bench = Bench::new(0.5, 25.0);
    bench.contact = Some(DockContact {
        polarity: DockingPolarity::Reversed,
        ..PINS
    });
    let (out, flow) = bench.tick();
    assert_eq!(out.fault, Some(Fault::ReversePolarity));
    assert!(flow.station_v < -3.0);
    for _ in 0..600 {
        let (out, flow) = bench.tick();
        assert_eq!(out.state, StationState::Fault);
        assert_eq!(flow.station_current_a, 0.0);
        assert_eq!(flow.battery_current_a, ROBOT_LOAD_A);
    }
    // The robot leaves for the clearing time, then docks the right way round.
    bench.contact = None;
    let out = bench.run_until(5, |out, _| out.state == StationState::Idle);
    assert_eq!(out.state, StationState::Idle);
    bench.contact = Some(PINS);
    let out = bench.run_until(5, |out, _| out.state == StationState::Charging);
    assert_eq!(out.state, StationState::Charging);
}
