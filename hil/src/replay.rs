//! Replay: feed a recording's sensor frames back to the firmware, with the
//! recorded power events, and verify that every action is identical.
//!
//! The recording carries the resolved scenario (hence body, parameters and
//! seed) and the power state of every tick, so a replay needs nothing else.
//! Perturbations need no replaying: they acted on the twin, and the twin's
//! effect on the firmware is entirely in the recorded frames.

use std::fmt;
use std::path::Path;

use emergent_firmware::frame::SensorFrame;

use crate::backend::native_link;
use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::error::RigError;
use crate::record;
use crate::scenario::Scenario;

/// The first tick whose action differs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mismatch {
    /// The tick.
    pub tick: u32,
    /// What the recording holds.
    pub recorded: Vec<i16>,
    /// What the firmware answered now.
    pub replayed: Vec<i16>,
}

/// What a replay found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReplayOutcome {
    /// Ticks in the recording.
    pub ticks: u64,
    /// Ticks the firmware was powered and answered.
    pub compared: u64,
    /// Power cycles replayed.
    pub power_cycles: u32,
    /// The first difference, if any.
    pub mismatch: Option<Mismatch>,
    /// Set when the recording ends early (a killed run): its length in
    /// bytes; the replay covered its readable ticks.
    pub ends_early_at: Option<u64>,
}

impl ReplayOutcome {
    /// Whether every action matched.
    pub fn identical(&self) -> bool {
        self.mismatch.is_none()
    }
}

impl fmt::Display for ReplayOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.mismatch {
            None => write!(
                f,
                "replay identical: {} of {} ticks compared, {} power cycles",
                self.compared, self.ticks, self.power_cycles
            ),
            Some(m) => write!(
                f,
                "replay MISMATCH at tick {}: recorded {:?}, replayed {:?} ({} ticks matched before)",
                m.tick, m.recorded, m.replayed, self.compared
            ),
        }?;
        if let Some(offset) = self.ends_early_at {
            write!(
                f,
                " (the recording ends early, at byte {offset}: a killed run; only the {} ticks of its complete chunks were replayed)",
                self.ticks
            )?;
        }
        Ok(())
    }
}

/// Replays the recording at `path`.
pub fn replay(path: &Path) -> Result<ReplayOutcome, RigError> {
    let recording = record::read_recording(path).map_err(RigError::BadRecording)?;
    let origin = format!("{} (recorded scenario)", path.display());
    let scenario = Scenario::parse(&recording.meta.scenario_toml, &origin)?;
    let config = scenario.config::<SENSORS, ACTUATORS>()?;
    if config.schema.fingerprint() != recording.meta.fingerprint {
        return Err(RigError::Body(format!(
            "the recorded body (fingerprint {:08x}) is not the one its scenario describes ({:08x})",
            recording.meta.fingerprint,
            config.schema.fingerprint()
        )));
    }
    // The recorded controller: the firmware, or the comparator that ran.
    let mut link = native_link(&scenario)?;
    link.configure(&config)?;
    if let Some(blob) = &recording.meta.initial_life {
        link.restore_life(blob)?;
    }
    let mut outcome = ReplayOutcome {
        ticks: recording.frames.len() as u64,
        compared: 0,
        power_cycles: 0,
        mismatch: None,
        ends_early_at: recording.ends_early_at,
    };
    let mut powered = true;
    for f in &recording.frames {
        if !f.powered {
            if powered {
                link.power_off();
                powered = false;
            }
            continue;
        }
        if !powered {
            link.power_on()?;
            powered = true;
            outcome.power_cycles += 1;
        }
        let mut frame = SensorFrame::zeroed(f.tick);
        for (c, v) in frame.counts.iter_mut().zip(&f.sensors) {
            *c = *v;
        }
        let answer = link.tick(&frame)?;
        let replayed = answer.action.counts[..f.actions.len().min(ACTUATORS)].to_vec();
        if replayed != f.actions {
            outcome.mismatch = Some(Mismatch {
                tick: f.tick,
                recorded: f.actions.clone(),
                replayed,
            });
            break;
        }
        outcome.compared += 1;
    }
    Ok(outcome)
}
