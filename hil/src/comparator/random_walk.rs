//! The lower bound: straight runs of random length and turns of random
//! side and angle, with one reflex, backing off when the front bumper
//! closes. It reads nothing else; whatever docking it does is luck.

use emergent_firmware::frame::SensorFrame;
use emergent_firmware::schema::BodySchema;

use super::{
    Motion, REVERSE_TICKS, Rng, Script, Timed, Wheels, random_turn, sensor, ticks_between,
};
use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::link::LinkError;

/// Cruising speed, fraction of the safe drive.
const RUN_SPEED: f32 = 0.6;
/// Run lengths: 1 to 8 s at 20 Hz.
const RUN_TICKS: (u32, u32) = (20, 160);
/// Turn lengths: up to about a full turn.
const TURN_TICKS: (u32, u32) = (3, 45);

/// The random walk.
#[derive(Clone, Debug)]
pub struct RandomWalk {
    bump: usize,
    motion: Timed,
}

impl Script for RandomWalk {
    fn new(schema: &BodySchema<SENSORS, ACTUATORS>) -> Result<Self, LinkError> {
        Ok(Self {
            bump: sensor(schema, "bump_front")?,
            // A finished turn: the first thing it does is a run.
            motion: Timed::new(Motion::Turn(true), 0),
        })
    }

    fn step(&mut self, frame: &SensorFrame<SENSORS>, rng: &mut Rng) -> Wheels {
        if frame.counts[self.bump] > 0 && self.motion.motion != Motion::Reverse {
            self.motion = Timed::new(Motion::Reverse, REVERSE_TICKS);
        }
        loop {
            if let Some(wheels) = self.motion.next() {
                return wheels;
            }
            self.motion = match self.motion.motion {
                Motion::Run(_) | Motion::Reverse => random_turn(rng, TURN_TICKS.0, TURN_TICKS.1),
                Motion::Turn(_) => Timed::new(
                    Motion::Run(RUN_SPEED),
                    ticks_between(rng, RUN_TICKS.0, RUN_TICKS.1),
                ),
            };
        }
    }
}
