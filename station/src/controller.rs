//! The dock's state machine: IDLE → CHARGING → FULL, FAULT from anywhere.
//!
//! One [`Station::step`] per control period takes the latest measurements
//! ([`StationInputs`], time included) and returns the command for the next
//! period ([`StationOutput`]). The measurements of a step reflect the source
//! command of the previous step, as on real hardware.
//!
//! The power stage is a CC/CV converter: it holds the commanded voltage at
//! the contacts unless that would exceed the commanded current limit, in
//! which case it holds the current. The controller chooses its setpoints
//! (off, soft-start ramp, CC level, CV level), tracks the phase from the
//! measured contact voltage, terminates, and protects. CV is held at the
//! contacts, not at the cell: the cell sees `cv_mv − i·r_contact`, so it can
//! never be over-charged whatever the contact resistance, at the cost of a
//! slightly longer taper.
//!
//! Protections (checked every step, in this priority; each trips at once
//! and switches the output off):
//! - reverse polarity: contact voltage below `−reverse_mv`;
//! - over-current: |contact current| above `over_current_ma`;
//! - over-voltage: contact voltage above `over_voltage_mv`;
//! - over-temperature: temperature at or above `over_temperature_dc`;
//! - charge timeout: CHARGING for longer than `charge_timeout_ms`.
//!
//! Clearing rule (faults latch): an over-temperature fault clears once the
//! temperature has stayed at or below `temperature_clear_dc` for
//! `fault_clear_ms`, even with a robot on the contacts (a cooled cell is safe
//! to charge, and a browned-out robot could never leave). Every other fault
//! clears only once the contacts have presented no battery (|voltage| below
//! `presence_min_mv`, |current| below `lost_contact_ma`) and the temperature
//! has been at or below `temperature_clear_dc`, continuously for
//! `fault_clear_ms`: the robot must leave (or be re-seated) before the dock
//! tries again. A cleared fault returns to IDLE.
//!
//! What it must not know: the robot's firmware, the twin. It never receives
//! a message from the robot; it recognises a battery by the voltage the
//! battery presents through the contact resistance while the output is off.
//!
//! Invariants: integer arithmetic only; no panic for any input (all
//! comparisons are widened, all time differences wrap); the output is off in
//! every state but CHARGING.

use crate::config::{StationConfig, StationConfigError};
use crate::emitter::EmitterProfile;

/// What the dock measures, sampled at `now_ms`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StationInputs {
    /// The station's clock (wraps after ~49 days; differences are wrapping).
    pub now_ms: u32,
    /// Voltage across the contacts, + pin relative to − pin (negative when a
    /// battery sits reversed).
    pub contact_mv: i32,
    /// Current out of the + pin (positive = into the robot).
    pub contact_ma: i32,
    /// Temperature at the contact block, in tenths of a degree Celsius.
    pub temperature_dc: i16,
}

/// The state of the dock. The discriminants are its code in records and
/// plots (0 idle, 1 charging, 2 full, 3 fault).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum StationState {
    /// Output off, waiting for a battery; emits the attractor profile.
    Idle = 0,
    /// Output on, CC then CV.
    Charging = 1,
    /// Charge terminated, output off, battery still on the contacts.
    Full = 2,
    /// A protection tripped; output off until the clearing rule is met.
    Fault = 3,
}

impl StationState {
    /// Its lower-case name, as records and reports spell it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Charging => "charging",
            Self::Full => "full",
            Self::Fault => "fault",
        }
    }
}

/// Sub-phase of CHARGING.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChargePhase {
    /// The current limit is ramping from `soft_start_ma` to `cc_ma`.
    SoftStart,
    /// The stage is current-limited: the contact voltage is below CV.
    ConstantCurrent,
    /// The contact voltage is at the CV setpoint; the current tapers.
    ConstantVoltage,
}

/// Why the dock is in FAULT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fault {
    /// The contact current exceeded `over_current_ma` (a failed current
    /// limit, a short behind the contacts).
    OverCurrent,
    /// The temperature reached `over_temperature_dc`.
    OverTemperature,
    /// A battery presented a negative voltage (docked reversed).
    ReversePolarity,
    /// The contact voltage exceeded `over_voltage_mv` (not a 1S cell, or a
    /// failed voltage regulation).
    OverVoltage,
    /// CHARGING lasted longer than `charge_timeout_ms` (a cell that never
    /// reaches CV is damaged or shorted).
    ChargeTimeout,
}

/// Setpoints for the CC/CV power stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SourceCommand {
    /// Whether the stage drives the contacts at all (off = high impedance).
    pub enabled: bool,
    /// Voltage the stage holds at the contacts while under the current limit.
    pub voltage_mv: u16,
    /// Current the stage will not exceed.
    pub current_limit_ma: u16,
}

impl SourceCommand {
    /// Output off.
    pub const OFF: Self = Self {
        enabled: false,
        voltage_mv: 0,
        current_limit_ma: 0,
    };
}

/// What the dock does until the next step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StationOutput {
    /// State after this step.
    pub state: StationState,
    /// Phase, while CHARGING.
    pub phase: Option<ChargePhase>,
    /// Latched fault, while in FAULT.
    pub fault: Option<Fault>,
    /// Power-stage setpoints.
    pub source: SourceCommand,
    /// What the dock emits in this state.
    pub emitters: EmitterProfile,
}

/// The dock controller. Construct with [`Station::new`], call
/// [`Station::step`] once per control period.
///
/// ```
/// use emergent_station::{Station, StationConfig, StationInputs, StationState};
///
/// let mut dock = Station::new(StationConfig::default())?;
/// let out = dock.step(StationInputs { now_ms: 0, contact_mv: 0, contact_ma: 0, temperature_dc: 250 });
/// assert_eq!(out.state, StationState::Idle);
/// assert!(!out.source.enabled);
/// # Ok::<(), emergent_station::StationConfigError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Station {
    config: StationConfig,
    state: StationState,
    phase: Option<ChargePhase>,
    fault: Option<Fault>,
    /// When CHARGING was entered.
    charging_since_ms: u32,
    /// Start of the current run of "battery presented" (IDLE).
    presence_since_ms: Option<u32>,
    /// Start of the current run of "current below termination in CV".
    taper_since_ms: Option<u32>,
    /// Start of the current run of "current below lost-contact".
    lost_since_ms: Option<u32>,
    /// Start of the current run of "fault clearing condition holds".
    clear_since_ms: Option<u32>,
    trips: u32,
    completed_charges: u32,
}

/// `now − since` has reached `duration` (wrapping time).
fn held(since_ms: &mut Option<u32>, now_ms: u32, duration_ms: u32) -> bool {
    let since = *since_ms.get_or_insert(now_ms);
    now_ms.wrapping_sub(since) >= duration_ms
}

impl Station {
    /// A station in IDLE.
    ///
    /// # Errors
    /// [`StationConfigError`] from [`StationConfig::validate`].
    pub fn new(config: StationConfig) -> Result<Self, StationConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            state: StationState::Idle,
            phase: None,
            fault: None,
            charging_since_ms: 0,
            presence_since_ms: None,
            taper_since_ms: None,
            lost_since_ms: None,
            clear_since_ms: None,
            trips: 0,
            completed_charges: 0,
        })
    }

    /// The configuration in use.
    pub const fn config(&self) -> &StationConfig {
        &self.config
    }

    /// Current state.
    pub const fn state(&self) -> StationState {
        self.state
    }

    /// The latched fault, if in FAULT.
    pub const fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Protections tripped so far.
    pub const fn trips(&self) -> u32 {
        self.trips
    }

    /// Charges that ended in FULL so far.
    pub const fn completed_charges(&self) -> u32 {
        self.completed_charges
    }

    /// Advance the controller with the latest measurements.
    #[must_use = "the output holds this step's power-stage setpoints and emitters"]
    pub fn step(&mut self, inputs: StationInputs) -> StationOutput {
        let now = inputs.now_ms;
        if self.state != StationState::Fault
            && let Some(fault) = self.protection(&inputs)
        {
            self.trip(fault);
        }
        match self.state {
            StationState::Idle => self.step_idle(&inputs),
            StationState::Charging => self.step_charging(&inputs),
            StationState::Full => self.step_full(&inputs),
            StationState::Fault => self.step_fault(&inputs),
        }
        let c = &self.config;
        let (source, emitters) = match self.state {
            StationState::Idle => (SourceCommand::OFF, c.profiles.idle),
            StationState::Full => (SourceCommand::OFF, c.profiles.full),
            StationState::Fault => (SourceCommand::OFF, c.profiles.fault),
            StationState::Charging => {
                let t = now.wrapping_sub(self.charging_since_ms);
                (
                    SourceCommand {
                        enabled: true,
                        voltage_mv: c.cv_mv,
                        current_limit_ma: self.current_limit_ma(t),
                    },
                    c.profiles.charging,
                )
            }
        };
        StationOutput {
            state: self.state,
            phase: self.phase,
            fault: self.fault,
            source,
            emitters,
        }
    }

    /// The soft-start ramp, then `cc_ma`.
    fn current_limit_ma(&self, since_start_ms: u32) -> u16 {
        let c = &self.config;
        if since_start_ms >= c.soft_start_ms {
            return c.cc_ma;
        }
        let span = u64::from(c.cc_ma - c.soft_start_ma);
        let ramp = span * u64::from(since_start_ms) / u64::from(c.soft_start_ms.max(1));
        c.soft_start_ma
            .saturating_add(u16::try_from(ramp).unwrap_or(u16::MAX))
            .min(c.cc_ma)
    }

    fn protection(&self, inputs: &StationInputs) -> Option<Fault> {
        let c = &self.config;
        let mv = i64::from(inputs.contact_mv);
        if mv < -i64::from(c.reverse_mv) {
            Some(Fault::ReversePolarity)
        } else if i64::from(inputs.contact_ma).abs() > i64::from(c.over_current_ma) {
            Some(Fault::OverCurrent)
        } else if mv > i64::from(c.over_voltage_mv) {
            Some(Fault::OverVoltage)
        } else if inputs.temperature_dc >= c.over_temperature_dc {
            Some(Fault::OverTemperature)
        } else if self.state == StationState::Charging
            && inputs.now_ms.wrapping_sub(self.charging_since_ms) > c.charge_timeout_ms
        {
            Some(Fault::ChargeTimeout)
        } else {
            None
        }
    }

    fn trip(&mut self, fault: Fault) {
        self.trips = self.trips.saturating_add(1);
        self.fault = Some(fault);
        self.enter(StationState::Fault, 0);
    }

    fn enter(&mut self, state: StationState, now_ms: u32) {
        self.state = state;
        self.phase = None;
        self.presence_since_ms = None;
        self.taper_since_ms = None;
        self.lost_since_ms = None;
        self.clear_since_ms = None;
        if state == StationState::Charging {
            self.charging_since_ms = now_ms;
            self.phase = Some(ChargePhase::SoftStart);
        }
        if state != StationState::Fault {
            self.fault = None;
        }
    }

    fn step_idle(&mut self, inputs: &StationInputs) {
        let c = &self.config;
        let mv = inputs.contact_mv;
        let presented = (i32::from(c.presence_min_mv)..=i32::from(c.presence_max_mv)).contains(&mv);
        if !presented {
            self.presence_since_ms = None;
            return;
        }
        if held(
            &mut self.presence_since_ms,
            inputs.now_ms,
            c.detect_debounce_ms,
        ) {
            if mv >= i32::from(c.recharge_mv) {
                self.enter(StationState::Full, inputs.now_ms);
            } else {
                self.enter(StationState::Charging, inputs.now_ms);
            }
        }
    }

    fn step_charging(&mut self, inputs: &StationInputs) {
        let c = self.config;
        let now = inputs.now_ms;
        let t = now.wrapping_sub(self.charging_since_ms);
        let ma = inputs.contact_ma;
        let phase = if t < c.soft_start_ms {
            ChargePhase::SoftStart
        } else if inputs.contact_mv >= i32::from(c.cv_mv) - i32::from(c.cv_band_mv) {
            ChargePhase::ConstantVoltage
        } else {
            ChargePhase::ConstantCurrent
        };
        self.phase = Some(phase);

        // An open contact: the stage is on, yet nothing draws current.
        if ma < i32::from(c.lost_contact_ma) {
            if held(&mut self.lost_since_ms, now, c.lost_contact_ms) {
                self.enter(StationState::Idle, now);
                return;
            }
        } else {
            self.lost_since_ms = None;
        }

        if phase == ChargePhase::ConstantVoltage && ma < i32::from(c.termination_ma) {
            if held(&mut self.taper_since_ms, now, c.termination_hold_ms) {
                self.completed_charges = self.completed_charges.saturating_add(1);
                self.enter(StationState::Full, now);
            }
        } else {
            self.taper_since_ms = None;
        }
    }

    fn step_full(&mut self, inputs: &StationInputs) {
        let c = &self.config;
        if inputs.contact_mv < i32::from(c.presence_min_mv) {
            self.enter(StationState::Idle, inputs.now_ms);
        } else if inputs.contact_mv < i32::from(c.recharge_mv) {
            self.enter(StationState::Charging, inputs.now_ms);
        }
    }

    fn step_fault(&mut self, inputs: &StationInputs) {
        let c = &self.config;
        let cool = inputs.temperature_dc <= c.temperature_clear_dc;
        let contacts_clear = inputs.contact_mv.unsigned_abs() < u32::from(c.presence_min_mv)
            && inputs.contact_ma.unsigned_abs() < u32::from(c.lost_contact_ma);
        let clearing = match self.fault {
            Some(Fault::OverTemperature) => cool,
            _ => cool && contacts_clear,
        };
        if !clearing {
            self.clear_since_ms = None;
            return;
        }
        if held(&mut self.clear_since_ms, inputs.now_ms, c.fault_clear_ms) {
            self.enter(StationState::Idle, inputs.now_ms);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn station() -> Station {
        match Station::new(StationConfig::default()) {
            Ok(s) => s,
            Err(e) => panic!("{e:?}"),
        }
    }

    fn at(now_ms: u32, contact_mv: i32, contact_ma: i32) -> StationInputs {
        StationInputs {
            now_ms,
            contact_mv,
            contact_ma,
            temperature_dc: 250,
        }
    }

    /// Present a 3.7 V battery until CHARGING; returns the time reached.
    fn dock(s: &mut Station, from_ms: u32) -> u32 {
        let mut t = from_ms;
        while s.step(at(t, 3700, 0)).state == StationState::Idle {
            t += 10;
            assert!(t < from_ms + 1000, "never started charging");
        }
        t
    }

    #[test]
    fn an_open_contact_keeps_the_dock_idle_with_the_output_off() {
        let mut s = station();
        for t in (0..10_000).step_by(10) {
            let out = s.step(at(t, 0, 0));
            assert_eq!(out.state, StationState::Idle);
            assert_eq!(out.source, SourceCommand::OFF);
            assert_eq!(out.emitters, StationConfig::default().profiles.idle);
        }
    }

    #[test]
    fn a_bouncing_contact_does_not_start_a_charge() {
        let mut s = station();
        for t in (0..5_000).step_by(10) {
            // 150 ms on, 50 ms off: never the 200 ms of debounce.
            let mv = if t % 200 < 150 { 3700 } else { 0 };
            assert_eq!(s.step(at(t, mv, 0)).state, StationState::Idle);
        }
    }

    #[test]
    fn a_presented_battery_starts_a_soft_started_charge_after_the_debounce() {
        let mut s = station();
        let t = dock(&mut s, 0);
        assert_eq!(t, 200);
        let out = s.step(at(t + 10, 3700, 100));
        assert_eq!(out.phase, Some(ChargePhase::SoftStart));
        assert!(out.source.enabled);
        assert_eq!(out.source.voltage_mv, 4200);
        assert!(out.source.current_limit_ma < 200);
        let out = s.step(at(t + 600, 3800, 1000));
        assert_eq!(out.phase, Some(ChargePhase::ConstantCurrent));
        assert_eq!(out.source.current_limit_ma, 1000);
    }

    #[test]
    fn a_full_battery_goes_straight_to_full() {
        let mut s = station();
        let mut state = StationState::Idle;
        for t in (0..400).step_by(10) {
            state = s.step(at(t, 4150, 0)).state;
        }
        assert_eq!(state, StationState::Full);
    }

    #[test]
    fn taper_below_termination_in_cv_ends_in_full_and_a_sag_restarts() {
        let mut s = station();
        let t0 = dock(&mut s, 0) + 600;
        let mut t = t0;
        while s.step(at(t, 4195, 150)).state == StationState::Charging {
            t += 10;
            assert!(t < t0 + 2000);
        }
        assert_eq!(s.state(), StationState::Full);
        assert_eq!(s.completed_charges(), 1);
        assert_eq!(s.step(at(t + 10, 4100, 0)).state, StationState::Full);
        assert_eq!(s.step(at(t + 20, 4000, 0)).state, StationState::Charging);
        assert_eq!(s.step(at(t + 30, 0, 0)).state, StationState::Charging);
    }

    #[test]
    fn an_opened_contact_while_charging_returns_to_idle() {
        let mut s = station();
        let t = dock(&mut s, 0) + 600;
        assert_eq!(s.step(at(t, 3800, 1000)).state, StationState::Charging);
        // Unloaded, the stage sits at its CV setpoint with no current.
        assert_eq!(s.step(at(t + 50, 4200, 0)).state, StationState::Charging);
        assert_eq!(s.step(at(t + 160, 4200, 0)).state, StationState::Idle);
        assert_eq!(s.step(at(t + 170, 0, 0)).source, SourceCommand::OFF);
    }

    #[test]
    fn each_protection_trips_and_switches_the_output_off() {
        let cases = [
            (at(0, -3700, 0), Fault::ReversePolarity),
            (at(0, 3700, 1600), Fault::OverCurrent),
            (at(0, 3700, -1600), Fault::OverCurrent),
            (at(0, 4600, 0), Fault::OverVoltage),
            (
                StationInputs {
                    temperature_dc: 450,
                    ..at(0, 3700, 500)
                },
                Fault::OverTemperature,
            ),
        ];
        for (inputs, fault) in cases {
            let mut s = station();
            let t = dock(&mut s, 0) + 600;
            let out = s.step(StationInputs {
                now_ms: t,
                ..inputs
            });
            assert_eq!(out.state, StationState::Fault, "{fault:?}");
            assert_eq!(out.fault, Some(fault));
            assert_eq!(out.source, SourceCommand::OFF);
            assert_eq!(out.emitters, StationConfig::default().profiles.fault);
        }
    }

    #[test]
    fn a_charge_that_never_ends_times_out() {
        let mut s = station();
        let t = dock(&mut s, 0);
        let mut last = s.step(at(t + 1000, 3700, 1000));
        let mut now = t;
        while last.state == StationState::Charging && now < t + 6 * 3_600_000 {
            now += 60_000;
            last = s.step(at(now, 3700, 1000));
        }
        assert_eq!(last.fault, Some(Fault::ChargeTimeout));
    }

    #[test]
    fn a_latched_fault_clears_only_after_the_contacts_stay_clear() {
        let mut s = station();
        assert_eq!(s.step(at(0, -3700, 0)).fault, Some(Fault::ReversePolarity));
        // Still reversed on the contacts, however long: latched.
        for t in (10..10_000).step_by(100) {
            assert_eq!(s.step(at(t, -3700, 0)).state, StationState::Fault);
        }
        // A battery the right way round is not enough either: the robot must leave.
        for t in (10_000..20_000).step_by(100) {
            assert_eq!(s.step(at(t, 3700, 0)).state, StationState::Fault);
        }
        let mut t = 20_000;
        while s.step(at(t, 0, 0)).state == StationState::Fault {
            t += 10;
        }
        assert_eq!(t, 22_000);
        assert_eq!(s.state(), StationState::Idle);
        assert_eq!(s.fault(), None);
        assert_eq!(s.trips(), 1);
    }

    #[test]
    fn an_over_temperature_fault_clears_in_place_once_cool() {
        let mut s = station();
        let hot = StationInputs {
            temperature_dc: 460,
            ..at(0, 3700, 0)
        };
        assert_eq!(s.step(hot).fault, Some(Fault::OverTemperature));
        // 42 °C: above the clearing threshold, stays latched.
        for t in (10..5_000).step_by(10) {
            let warm = StationInputs {
                now_ms: t,
                temperature_dc: 420,
                ..hot
            };
            assert_eq!(s.step(warm).state, StationState::Fault);
        }
        let mut t = 5_000;
        while s.step(at(t, 3700, 0)).state == StationState::Fault {
            t += 10;
        }
        assert_eq!(t, 7_000);
        assert_eq!(s.state(), StationState::Idle);
    }

    #[test]
    fn time_may_wrap_without_breaking_the_timers() {
        let mut s = station();
        let start = u32::MAX - 100;
        let mut t = start;
        while s.step(at(t, 3700, 0)).state == StationState::Idle {
            t = t.wrapping_add(10);
        }
        assert_eq!(t.wrapping_sub(start), 200);
        let out = s.step(at(t.wrapping_add(600), 3800, 1000));
        assert_eq!(out.source.current_limit_ma, 1000);
    }

    #[test]
    fn extreme_inputs_never_panic() {
        let mut s = station();
        for (mv, ma, dc) in [
            (i32::MIN, i32::MIN, i16::MIN),
            (i32::MAX, i32::MAX, i16::MAX),
            (0, i32::MIN, 0),
            (3700, 0, i16::MIN),
        ] {
            let _ = s.step(StationInputs {
                now_ms: u32::MAX,
                contact_mv: mv,
                contact_ma: ma,
                temperature_dc: dc,
            });
        }
    }
}
