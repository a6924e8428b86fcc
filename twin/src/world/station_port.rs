//! The dock's electronics as the twin sees them: the `emergent-station`
//! controller stepped on what its own ADCs measure, its power-stage setpoint,
//! mains power, and what it emits rendered as physical levels.
//!
//! What it does: keeps the controller, the last output, mains state and the
//! clicks its relay and audio make between two sensor readings.
//!
//! What it must not know: the robot, rapier, the circuit (see `crate::charger`).
//!
//! Invariants: with mains cut, the output is off and nothing is emitted; a
//! restored station boots fresh into IDLE; time is passed in.

use emergent_station::{
    AudioMode, SourceCommand, Station, StationConfig, StationInputs, StationOutput, StationState,
};

use super::noise::Fnv1a64;

/// What the dock emits right now, as physical levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Emission {
    /// LED beacon level, 0..1 of its full intensity.
    pub led_level: f32,
    /// Directional beams level, 0..1 (the beam LEDs share the LED driver).
    pub beams_level: f32,
    /// RF beacon duty (fraction of time on air), 0..1.
    pub rf_duty: f32,
    /// Transmit power relative to the configured reference power, dB.
    pub rf_power_offset_db: f32,
    /// A continuous tone (hum, or an alarm tone while it sounds).
    pub hum: bool,
}

/// The dock controller port.
#[derive(Debug, Clone)]
pub struct StationPort {
    station: Station,
    config: StationConfig,
    output: Option<StationOutput>,
    powered: bool,
    /// Clicks so far (wrapping): each robot's microphone keeps its own
    /// count of those it heard.
    clicks: u32,
    last_click_slot: u32,
}

impl StationPort {
    /// A powered, idle station.
    ///
    /// # Errors
    /// The station's own configuration error.
    pub fn new(config: StationConfig) -> Result<Self, emergent_station::StationConfigError> {
        Ok(Self {
            station: Station::new(config)?,
            config,
            output: None,
            powered: true,
            clicks: 0,
            last_click_slot: 0,
        })
    }

    /// Cuts or restores mains. A restored station boots fresh.
    pub fn set_powered(&mut self, powered: bool) {
        if powered == self.powered {
            return;
        }
        self.powered = powered;
        self.output = None;
        if powered && let Ok(s) = Station::new(self.config) {
            self.station = s;
        }
    }

    /// Whether mains is on.
    pub fn powered(&self) -> bool {
        self.powered
    }

    /// The controller's state; `None` while mains is cut (nothing runs).
    pub fn state(&self) -> Option<StationState> {
        self.powered.then(|| self.station.state())
    }

    /// Power stage setpoint in force (off until the first step, and without mains).
    pub fn source(&self) -> SourceCommand {
        match (&self.output, self.powered) {
            (Some(o), true) => o.source,
            _ => SourceCommand::OFF,
        }
    }

    /// One controller step on the station's measurements at its contacts.
    pub fn step(&mut self, inputs: StationInputs) {
        if !self.powered {
            return;
        }
        let before = self.source().enabled;
        let out = self.station.step(inputs);
        if out.source.enabled != before {
            // The output relay clicks whenever the stage switches.
            self.clicks = self.clicks.wrapping_add(1);
        }
        if let AudioMode::Click { interval_ms } = out.emitters.audio
            && interval_ms > 0
        {
            let slot = inputs.now_ms / u32::from(interval_ms);
            if slot != self.last_click_slot {
                self.clicks = self.clicks.wrapping_add(1);
            }
            self.last_click_slot = slot;
        }
        self.output = Some(out);
    }

    /// Emissions at `now_ms`.
    pub fn emission(&self, now_ms: u32) -> Emission {
        let Some(o) = self.output.filter(|_| self.powered) else {
            return Emission {
                led_level: 0.0,
                beams_level: 0.0,
                rf_duty: 0.0,
                rf_power_offset_db: 0.0,
                hum: false,
            };
        };
        let e = o.emitters;
        let led = f32::from(e.led.level_at(now_ms)) / 255.0;
        let hum = match e.audio {
            AudioMode::Hum { .. } => true,
            AudioMode::Alarm { on_ms, off_ms, .. } => {
                let period = u32::from(on_ms) + u32::from(off_ms);
                period > 0 && now_ms % period < u32::from(on_ms)
            }
            AudioMode::Silent | AudioMode::Click { .. } => false,
        };
        Emission {
            led_level: led,
            beams_level: led,
            rf_duty: f32::from(e.beacon.duty_permille()) / 1000.0,
            rf_power_offset_db: f32::from(e.beacon.tx_power_dbm),
            hum,
        }
    }

    /// Clicks since a listener last heard, `heard` being its count so far
    /// (a microphone integrates them); brings the count up to date.
    pub fn clicks_since(&self, heard: &mut u32) -> u32 {
        let new = self.clicks.wrapping_sub(*heard);
        *heard = self.clicks;
        new
    }

    /// Feeds the controller state into a hash, with the clicks a listener
    /// whose count is `heard` has yet to hear.
    pub fn hash_into(&self, h: &mut Fnv1a64, heard: u32) {
        use core::hash::Hash;
        self.station.hash(h);
        self.output.hash(h);
        h.bool(self.powered);
        h.u64(u64::from(self.clicks.wrapping_sub(heard)));
        h.u64(u64::from(self.last_click_slot));
    }
}
