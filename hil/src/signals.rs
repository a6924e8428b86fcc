//! What a tick leaves behind for observers: the record every recording,
//! report and expectation reads, and the names by which expectations ask
//! for its signals.
//!
//! Signal names:
//! - a sensor channel by its schema name (`battery_mv`), in raw counts;
//! - `action.<actuator name>` in counts;
//! - `physiology.<variable>` and `drive.<variable>` (`energy`, `fatigue`,
//!   `safety`, `arousal`, `curiosity`, `boredom`, `social`), 0..1;
//! - `fuzz`;
//! - ground truth: `truth.x_m`, `truth.y_m`, `truth.yaw_deg`, `truth.soc`,
//!   `truth.contact` (0/1), `truth.pin_compression_m` (the smaller of the
//!   two pins), `truth.charge_current_a`, `truth.battery_v`,
//!   `truth.station_state` (0 idle, 1 charging, 2 full, 3 fault),
//!   `truth.powered` (0/1).
//!
//! Invariant: nothing here flows back into the firmware.

pub use emergent_station::StationState;
use serde::{Deserialize, Serialize};

/// Physiology variable names, indexed by the firmware's
/// [`Variable::index`](emergent_firmware::organism::coupling::Variable::index):
/// the one place the rig names them (scenario keys, signal names, reports).
pub const VARIABLES: [&str; emergent_firmware::organism::coupling::VARIABLES] = [
    "energy",
    "fatigue",
    "safety",
    "arousal",
    "curiosity",
    "boredom",
    "social",
];

/// Ground truth of one tick: for observers only.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Robot position, metres.
    pub x_m: f32,
    /// Robot position, metres.
    pub y_m: f32,
    /// Robot heading, degrees.
    pub yaw_deg: f32,
    /// State of charge, 0..1.
    pub soc: f32,
    /// Electrical contact on both pins.
    pub contact: bool,
    /// Compression of each pin, metres.
    pub pin_compression_m: [f32; 2],
    /// Spring force of each pin, newtons.
    pub pin_force_n: [f32; 2],
    /// Current from the dock into the robot, amperes.
    pub charge_current_a: f32,
    /// Cell terminal voltage, volts.
    pub battery_v: f32,
    /// The station controller's state (idle while mains is cut).
    pub station_state: StationState,
    /// Whether the robot's electronics are powered.
    pub powered: bool,
    /// Distance from the robot's centre to the dock's mouth frame origin, metres.
    #[serde(default)]
    pub dock_distance_m: f32,
}

#[cfg(test)]
impl Truth {
    /// A powered robot at `(x_m, y_m)` facing east, off the dock, at `soc`
    /// and 3.7 V, 1 m from it: the tests' starting point.
    pub(crate) fn at(x_m: f32, y_m: f32, soc: f32) -> Self {
        Self {
            x_m,
            y_m,
            yaw_deg: 0.0,
            soc,
            contact: false,
            pin_compression_m: [0.0; 2],
            pin_force_n: [0.0; 2],
            charge_current_a: 0.0,
            battery_v: 3.7,
            station_state: StationState::Idle,
            powered: true,
            dock_distance_m: 1.0,
        }
    }
}

#[cfg(test)]
impl TickRecord {
    /// Tick `tick` of a 20 Hz run with no frame exchanged, mid physiology,
    /// no drive: the tests' record of where `truth` says the robot is.
    pub(crate) fn at(tick: u32, truth: Truth) -> Self {
        Self {
            tick,
            sim_s: f64::from(tick) / 20.0,
            sensors: Vec::new(),
            actions: Vec::new(),
            physiology: [0.5; 7],
            drives: [0.0; 7],
            fuzz: 0.1,
            truth,
        }
    }
}

/// One tick as observed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// Virtual time, ticks since the run started.
    pub tick: u32,
    /// Virtual time, seconds.
    pub sim_s: f64,
    /// The sensor frame the firmware got (empty while unpowered).
    pub sensors: Vec<i16>,
    /// The action frame it answered (empty while unpowered).
    pub actions: Vec<i16>,
    /// Physiology, in [`VARIABLES`] order.
    pub physiology: [f32; VARIABLES.len()],
    /// Drives, in [`VARIABLES`] order.
    pub drives: [f32; VARIABLES.len()],
    /// The noise scale of the tick.
    pub fuzz: f32,
    /// Ground truth.
    pub truth: Truth,
}

/// The organism's memory health as observers read it (the firmware's
/// `MemoryHealth` in plain numbers).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MemoryFigures {
    /// Ticks alive.
    pub age_ticks: u32,
    /// Contingencies at or above the live floor.
    pub live_contingencies: u32,
    /// Distinct contexts among them.
    pub contexts: u32,
    /// Live contingencies with positive drive credit.
    pub credited: u32,
    /// Live contingencies with negative drive credit.
    pub discredited: u32,
    /// Place cells in use.
    pub place_cells: u32,
    /// Visit entropy over the place cells, 0..1.
    pub place_entropy: f64,
    /// Highest minus lowest place value.
    pub place_value_spread: f64,
}

impl From<emergent_firmware::organism::health::MemoryHealth> for MemoryFigures {
    fn from(h: emergent_firmware::organism::health::MemoryHealth) -> Self {
        let c = h.contingencies;
        Self {
            age_ticks: h.age,
            live_contingencies: c.live.into(),
            contexts: c.contexts.into(),
            credited: c.credited.into(),
            discredited: c.discredited.into(),
            place_cells: h.places.into(),
            place_entropy: h.place_entropy.to_num(),
            place_value_spread: h.place_value_spread.to_num(),
        }
    }
}

/// Something that happened between ticks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// The tick it happened at.
    pub tick: u32,
    /// What happened.
    pub kind: EventKind,
}

/// Kinds of [`Event`]. Internally tagged, so no variant may carry a float:
/// under serde_json's `arbitrary_precision` (which defmt-decoder turns on)
/// a float inside such an enum does not read back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// The cell browned out: the firmware lost power and RAM.
    Brownout,
    /// The firmware booted (at the start, or after a brownout).
    Boot {
        /// Whether a life-state snapshot was restored.
        restored: bool,
    },
    /// A caretaker helped.
    Rescue {
        /// What they did.
        how: String,
    },
    /// A scenario perturbation took effect.
    Perturbation {
        /// Its description.
        what: String,
    },
    /// Electrical contact with the dock began.
    DockContact,
    /// Electrical contact with the dock ended.
    DockRelease,
    /// The bumper closed.
    Collision,
    /// The board logged a line (its agent's text, or a defmt frame decoded
    /// on the host); only boards at the end of a serial line log.
    BoardLog(BoardLog),
}

/// How much a board's log line matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoardLogLevel {
    /// Something failed.
    Error,
    /// Something looks wrong (also: a frame the host could not decode).
    Warn,
    /// Progress.
    Info,
    /// Detail.
    Debug,
    /// Finer detail (defmt's `trace!`).
    Trace,
}

/// One line a board logged, as the host decoded it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BoardLog {
    /// How much it matters.
    pub level: BoardLogLevel,
    /// The line.
    pub text: String,
}

/// Looks signals up by name in tick records of one body.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SignalNames {
    sensors: Vec<String>,
    actuators: Vec<String>,
}

impl SignalNames {
    /// Names for a body with these sensor and actuator channel names.
    pub fn new(sensors: Vec<String>, actuators: Vec<String>) -> Self {
        Self { sensors, actuators }
    }

    /// Every name [`Self::value`] answers, for error messages.
    pub fn all(&self) -> Vec<String> {
        let mut names = self.sensors.clone();
        names.extend(self.actuators.iter().map(|a| format!("action.{a}")));
        for v in VARIABLES {
            names.push(format!("physiology.{v}"));
            names.push(format!("drive.{v}"));
        }
        names.push("fuzz".into());
        for t in [
            "x_m",
            "y_m",
            "yaw_deg",
            "soc",
            "contact",
            "pin_compression_m",
            "charge_current_a",
            "battery_v",
            "station_state",
            "powered",
        ] {
            names.push(format!("truth.{t}"));
        }
        names
    }

    /// Whether `name` is a signal of this body.
    pub fn knows(&self, name: &str) -> bool {
        self.all().iter().any(|n| n == name)
    }

    /// The value of signal `name` in `r`; `None` for an unknown name or a
    /// channel with no value this tick (firmware unpowered).
    pub fn value(&self, r: &TickRecord, name: &str) -> Option<f64> {
        let index = |list: &[String], n: &str| list.iter().position(|x| x == n);
        if let Some(rest) = name.strip_prefix("action.") {
            return index(&self.actuators, rest)
                .and_then(|i| r.actions.get(i))
                .map(|v| f64::from(*v));
        }
        if let Some(rest) = name.strip_prefix("physiology.") {
            return VARIABLES
                .iter()
                .position(|v| *v == rest)
                .map(|i| f64::from(r.physiology[i]));
        }
        if let Some(rest) = name.strip_prefix("drive.") {
            return VARIABLES
                .iter()
                .position(|v| *v == rest)
                .map(|i| f64::from(r.drives[i]));
        }
        if let Some(rest) = name.strip_prefix("truth.") {
            let t = &r.truth;
            let b = |x: bool| if x { 1.0 } else { 0.0 };
            return Some(match rest {
                "x_m" => f64::from(t.x_m),
                "y_m" => f64::from(t.y_m),
                "yaw_deg" => f64::from(t.yaw_deg),
                "soc" => f64::from(t.soc),
                "contact" => b(t.contact),
                "pin_compression_m" => {
                    f64::from(t.pin_compression_m[0].min(t.pin_compression_m[1]))
                }
                "charge_current_a" => f64::from(t.charge_current_a),
                "battery_v" => f64::from(t.battery_v),
                "station_state" => f64::from(t.station_state as u8),
                "powered" => b(t.powered),
                _ => return None,
            });
        }
        if name == "fuzz" {
            return Some(f64::from(r.fuzz));
        }
        index(&self.sensors, name)
            .and_then(|i| r.sensors.get(i))
            .map(|v| f64::from(*v))
    }
}

#[cfg(test)]
mod tests {
    use super::VARIABLES;
    use emergent_firmware::organism::coupling::Variable;

    #[test]
    fn each_variable_name_is_its_firmware_variable_in_lower_case() {
        for v in Variable::ALL {
            assert_eq!(VARIABLES[v.index()], format!("{v:?}").to_lowercase());
        }
    }
}
