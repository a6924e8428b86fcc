//! The upper bound: a scripted docker in the style of a robot vacuum's.
//!
//! It wanders in straight lines, turning away from close range readings
//! and backing off bumps, while the battery voltage is comfortable. Below
//! [`SEEK_MV`] it seeks the dock by climbing the RF beacon's signal
//! strength: straight runs, kept while the smoothed RSSI rises, a tumble
//! when it falls (the reference body has no beam receiver, and its
//! photodiodes see the window and the lamp far more than the dock's LED).
//! While seeking it avoids only what it bumps into, since the funnel's
//! walls are what guide it; close to the beacon it answers a bump by
//! pushing on with a wiggle until the station has detected it, backs off
//! and tries from another side after repeated contacts without charge,
//! and drives away to seek anew when it has lingered near the beacon
//! without charging (the shadowing field has strong pockets beside and
//! behind the dock). While charge current flows (battery current
//! negative: discharge is positive) it holds still; once the current stops
//! with the battery at [`FULL_MV`] it backs out and wanders.
//!
//! The name follows the robot-vacuum docks it stands for; with no beam
//! receiver on the body it has no axis to follow but the funnel's.

use emergent_firmware::frame::SensorFrame;
use emergent_firmware::schema::BodySchema;

use super::{
    Motion, REVERSE_TICKS, Rng, Script, Timed, Wheels, random_turn, sensor, ticks_between,
};
use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::link::LinkError;

/// Battery voltage below which it seeks the dock (about 30 % charge).
pub const SEEK_MV: f32 = 3700.0;
/// Battery voltage at which a finished charge counts as full.
pub const FULL_MV: f32 = 4100.0;
/// Battery current below which charge flows, milliamperes.
const CHARGING_MA: i16 = -30;
/// Smoothed RSSI above which the dock is close (about half a metre).
const NEAR_DBM: f32 = -32.0;
/// Rise of the smoothed RSSI over a run that keeps the heading, dB.
const IMPROVE_DB: f32 = 0.3;
/// Weight of a new reading in the smoothed voltage and RSSI (about 0.5 s).
const SMOOTHING: f32 = 0.1;
/// Front range below which it turns away, millimetres.
const CLEAR_FRONT_MM: i16 = 300;
/// Side range below which it turns away, millimetres.
const CLEAR_SIDE_MM: i16 = 200;

/// Speeds, fractions of the safe drive.
const WANDER_SPEED: f32 = 0.6;
const SEEK_SPEED: f32 = 0.6;
const NEAR_SPEED: f32 = 0.55;
const SETTLE_SPEED: f32 = 0.6;
/// Steering swing while settling: a wiggle lets the funnel's walls turn
/// the chassis onto the dock's axis.
const WIGGLE: f32 = 0.25;
/// Ticks per half period of the wiggle.
const WIGGLE_TICKS: u32 = 8;

/// Run lengths, ticks: wandering runs are long, seeking runs short enough
/// to correct often and long enough for the RSSI to change.
const WANDER_RUN_TICKS: (u32, u32) = (40, 160);
const SEEK_RUN_TICKS: u32 = 30;
const NEAR_RUN_TICKS: u32 = 20;
/// Turn lengths, ticks (about 3° a tick): away from an obstacle, after a
/// bump, a tumble (40° to 90°), and a correction near the dock.
const AVOID_TURN_TICKS: (u32, u32) = (8, 25);
const BUMP_TURN_TICKS: (u32, u32) = (10, 35);
const TUMBLE_TURN_TICKS: (u32, u32) = (12, 30);
const NEAR_TURN_TICKS: (u32, u32) = (3, 10);
/// After contacts near the dock that did not charge (the funnel's outer
/// wall, the gap behind the dock; one alone may be the funnel's tip):
/// back off about 10 cm and turn 60° to 150°, so the next try comes from
/// another side.
const RETRY_AFTER_SETTLES: u32 = 3;
const RETRY_REVERSE_TICKS: u32 = 40;
const RETRY_TURN_TICKS: (u32, u32) = (20, 50);
/// Seeking near the dock this long without charging means it is stuck in
/// a pocket of strong signal: it drives off (about a metre) and seeks anew.
const STUCK_TICKS: u32 = 30 * 20;
const ESCAPE_TICKS: u32 = 100;
/// How long it pushes at a contact near the dock for the station to
/// detect it (debounce and soft start take 0.7 s).
const SETTLE_TICKS: u32 = 48;
/// How long charge current must be absent before it decides: full, or
/// contact lost.
const DOCK_IDLE_TICKS: u32 = 40;
/// How far it backs out of the dock when full: about 10 cm.
const LEAVE_TICKS: u32 = 40;

#[derive(Clone, Copy, Debug)]
struct Channels {
    battery_mv: usize,
    battery_ma: usize,
    range_fl: usize,
    range_f: usize,
    range_fr: usize,
    bump: usize,
    rssi: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    /// An open-loop motion; a seeking run ends with an RSSI comparison.
    Moving(Timed),
    /// At a contact near the dock, pushing gently while the station
    /// detects the robot.
    Settling(Timed),
    /// Charge current flows, or did until `idle_ticks` ago.
    Docked { idle_ticks: u32 },
    /// Out of a pocket of strong signal: a turn, then a run away.
    Escaping(Timed, Timed),
}

/// The scripted docker.
#[derive(Clone, Debug)]
pub struct AxisDocker {
    ch: Channels,
    mode: Mode,
    seeking: bool,
    battery_mv: Option<f32>,
    rssi_dbm: Option<f32>,
    /// Smoothed RSSI when the current run began.
    run_start_dbm: f32,
    /// Ticks seeking near the dock since it last charged.
    near_ticks: u32,
    /// Contacts near the dock in a row that brought no charge.
    failed_settles: u32,
}

/// Folds `reading` into the smoothed value `state`.
fn smooth(state: &mut Option<f32>, reading: i16) -> f32 {
    let x = f32::from(reading);
    let v = state.map_or(x, |v| v + SMOOTHING * (x - v));
    *state = Some(v);
    v
}

impl AxisDocker {
    /// What follows a finished `motion`.
    fn after(&mut self, motion: Motion, dbm: f32, rng: &mut Rng) -> Timed {
        let near = self.seeking && dbm > NEAR_DBM;
        match motion {
            Motion::Reverse if near && self.failed_settles >= RETRY_AFTER_SETTLES => {
                random_turn(rng, RETRY_TURN_TICKS.0, RETRY_TURN_TICKS.1)
            }
            Motion::Reverse if near => random_turn(rng, NEAR_TURN_TICKS.0, NEAR_TURN_TICKS.1),
            Motion::Reverse => random_turn(rng, BUMP_TURN_TICKS.0, BUMP_TURN_TICKS.1),
            Motion::Run(_) if !self.seeking => random_turn(rng, 5, 40),
            Motion::Run(_) if dbm - self.run_start_dbm < IMPROVE_DB => {
                let (lo, hi) = if near {
                    NEAR_TURN_TICKS
                } else {
                    TUMBLE_TURN_TICKS
                };
                random_turn(rng, lo, hi)
            }
            Motion::Run(_) | Motion::Turn(_) => {
                self.run_start_dbm = dbm;
                match (self.seeking, near) {
                    (false, _) => Timed::new(
                        Motion::Run(WANDER_SPEED),
                        ticks_between(rng, WANDER_RUN_TICKS.0, WANDER_RUN_TICKS.1),
                    ),
                    (true, false) => Timed::new(Motion::Run(SEEK_SPEED), SEEK_RUN_TICKS),
                    (true, true) => Timed::new(Motion::Run(NEAR_SPEED), NEAR_RUN_TICKS),
                }
            }
        }
    }
}

impl Script for AxisDocker {
    fn new(schema: &BodySchema<SENSORS, ACTUATORS>) -> Result<Self, LinkError> {
        let ch = Channels {
            battery_mv: sensor(schema, "battery_mv")?,
            battery_ma: sensor(schema, "battery_ma")?,
            range_fl: sensor(schema, "range_fl")?,
            range_f: sensor(schema, "range_f")?,
            range_fr: sensor(schema, "range_fr")?,
            bump: sensor(schema, "bump_front")?,
            rssi: sensor(schema, "rf_rssi")?,
        };
        Ok(Self {
            ch,
            // A finished turn: the first thing it does is a run.
            mode: Mode::Moving(Timed::new(Motion::Turn(true), 0)),
            seeking: false,
            battery_mv: None,
            rssi_dbm: None,
            run_start_dbm: 0.0,
            near_ticks: 0,
            failed_settles: 0,
        })
    }

    fn step(&mut self, frame: &SensorFrame<SENSORS>, rng: &mut Rng) -> Wheels {
        let count = |i: usize| frame.counts[i];
        let ch = self.ch;
        let mv = smooth(&mut self.battery_mv, count(ch.battery_mv));
        let dbm = smooth(&mut self.rssi_dbm, count(ch.rssi));
        let charging = count(ch.battery_ma) < CHARGING_MA;
        if mv < SEEK_MV {
            self.seeking = true;
        }
        if charging {
            self.mode = Mode::Docked { idle_ticks: 0 };
        }
        let near = self.seeking && dbm > NEAR_DBM;
        if charging || !near {
            self.near_ticks = 0;
            self.failed_settles = 0;
        } else {
            self.near_ticks += 1;
        }
        if self.near_ticks > STUCK_TICKS {
            self.near_ticks = 0;
            self.run_start_dbm = dbm;
            let away = Timed::new(Motion::Run(SEEK_SPEED), ESCAPE_TICKS);
            let turn = random_turn(rng, RETRY_TURN_TICKS.0, RETRY_TURN_TICKS.1);
            self.mode = Mode::Escaping(turn, away);
        }
        loop {
            match &mut self.mode {
                Mode::Docked { idle_ticks } => {
                    *idle_ticks += 1;
                    if *idle_ticks < DOCK_IDLE_TICKS {
                        return Wheels::STOP;
                    }
                    self.mode = if mv >= FULL_MV {
                        self.seeking = false;
                        Mode::Moving(Timed::new(Motion::Reverse, LEAVE_TICKS))
                    } else {
                        // Contact lost before the charge finished: back in.
                        Mode::Settling(Timed::new(Motion::Run(SETTLE_SPEED), SETTLE_TICKS))
                    };
                }
                Mode::Escaping(turn, away) => match turn.next() {
                    Some(wheels) => return wheels,
                    None => self.mode = Mode::Moving(*away),
                },
                Mode::Settling(t) => match t.next() {
                    Some(wheels) => {
                        let swing = if (t.ticks_left / WIGGLE_TICKS).is_multiple_of(2) {
                            WIGGLE
                        } else {
                            -WIGGLE
                        };
                        return Wheels {
                            left: wheels.left + swing,
                            right: wheels.right - swing,
                        };
                    }
                    None => {
                        self.failed_settles += 1;
                        let back = if self.failed_settles >= RETRY_AFTER_SETTLES {
                            RETRY_REVERSE_TICKS
                        } else {
                            REVERSE_TICKS
                        };
                        self.mode = Mode::Moving(Timed::new(Motion::Reverse, back));
                    }
                },
                Mode::Moving(t) => {
                    if let Motion::Run(_) = t.motion {
                        if count(ch.bump) > 0 {
                            self.mode = if near {
                                Mode::Settling(Timed::new(Motion::Run(SETTLE_SPEED), SETTLE_TICKS))
                            } else {
                                Mode::Moving(Timed::new(Motion::Reverse, REVERSE_TICKS))
                            };
                            continue;
                        }
                        let (fl, fr) = (count(ch.range_fl), count(ch.range_fr));
                        if !self.seeking
                            && (count(ch.range_f) < CLEAR_FRONT_MM || fl.min(fr) < CLEAR_SIDE_MM)
                        {
                            let left = fr < fl;
                            let ticks = ticks_between(rng, AVOID_TURN_TICKS.0, AVOID_TURN_TICKS.1);
                            self.mode = Mode::Moving(Timed::new(Motion::Turn(left), ticks));
                        }
                    }
                    let Mode::Moving(t) = &mut self.mode else {
                        continue;
                    };
                    match t.next() {
                        Some(wheels) => return wheels,
                        None => {
                            let motion = t.motion;
                            self.mode = Mode::Moving(self.after(motion, dbm, rng));
                        }
                    }
                }
            }
        }
    }
}
