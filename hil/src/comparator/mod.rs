//! Observer-side comparators: controllers that are plainly not the organism,
//! run through the same [`Link`] so the rig's experiment tables can bound
//! the organism's results from above ([`axis_docker`], a scripted docker in
//! the style of a robot vacuum's) and from below ([`random_walk`]).
//!
//! What they may do that the organism must not: read channel names, and so
//! know what each channel means, and run behaviour code ("if the battery is
//! low, go to the dock"). What they must not do: see anything but the
//! run's configuration and sensor frames; no ground truth, no world map.
//!
//! Invariants: the same seed and frames give the same actions; every count
//! is inside its channel's range, safety envelope and rate limit; a body
//! without a channel a comparator needs is refused with its name.

pub mod axis_docker;
pub mod random_walk;

use emergent_firmware::frame::{ActionFrame, SensorFrame};
use emergent_firmware::organism::OrganismConfig;
use emergent_firmware::schema::BodySchema;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng as _, SeedableRng};

use crate::body_adapter::{ACTUATORS, SENSORS};
use crate::link::{Boot, Link, LinkError, TickAnswer};

/// Who drives the robot in a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Controller {
    /// The firmware: the thing under test.
    #[default]
    Organism,
    /// The scripted docker: the upper bound.
    AxisDocker,
    /// The random walk: the lower bound.
    RandomWalk,
}

impl Controller {
    /// Every controller, the organism first.
    pub const ALL: [Controller; 3] = [
        Controller::Organism,
        Controller::AxisDocker,
        Controller::RandomWalk,
    ];

    /// The name scenarios and tables use.
    pub fn name(self) -> &'static str {
        match self {
            Controller::Organism => "organism",
            Controller::AxisDocker => "axis-docker",
            Controller::RandomWalk => "random-walk",
        }
    }

    /// Whether it is a baseline rather than the firmware.
    pub fn is_comparator(self) -> bool {
        self != Controller::Organism
    }
}

/// A comparator as a link, or None for `Organism` (the caller opens a
/// firmware link).
pub fn comparator_link(controller: Controller, seed: u64) -> Option<Box<dyn Link>> {
    match controller {
        Controller::Organism => None,
        Controller::AxisDocker => Some(Box::new(ScriptLink::<axis_docker::AxisDocker>::new(seed))),
        Controller::RandomWalk => Some(Box::new(ScriptLink::<random_walk::RandomWalk>::new(seed))),
    }
}

/// The random stream of a comparator.
type Rng = Xoshiro256PlusPlus;

/// Uniform in [0, 1).
fn unit(rng: &mut Rng) -> f32 {
    (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32
}

/// Uniform in `lo..=hi` ticks.
fn ticks_between(rng: &mut Rng, lo: u32, hi: u32) -> u32 {
    lo + (unit(rng) * (hi.saturating_sub(lo) + 1) as f32) as u32
}

/// A fair coin.
fn coin(rng: &mut Rng) -> bool {
    rng.next_u64() & 1 == 1
}

/// Wheel commands as signed fractions of each motor's safe drive.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Wheels {
    left: f32,
    right: f32,
}

impl Wheels {
    const STOP: Wheels = Wheels::straight(0.0);

    /// Both wheels at `speed` (negative reverses).
    const fn straight(speed: f32) -> Self {
        Self {
            left: speed,
            right: speed,
        }
    }

    /// A turn in place at `speed`, counter-clockwise (left) or clockwise.
    const fn spin(speed: f32, left: bool) -> Self {
        let s = if left { speed } else { -speed };
        Self { left: -s, right: s }
    }
}

/// Wheel speed of a turn in place, fraction of the safe drive.
const TURN_SPEED: f32 = 0.45;
/// Wheel speed while backing off a contact.
const REVERSE_SPEED: f32 = 0.4;
/// How long a contact is backed off from: about 4 cm.
const REVERSE_TICKS: u32 = 15;

/// An open-loop motion, the comparators' building block.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Motion {
    /// Straight ahead at a speed, fraction of the safe drive.
    Run(f32),
    /// In place, left (counter-clockwise) if true.
    Turn(bool),
    /// Straight back, off a contact.
    Reverse,
}

/// A motion held for a number of ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Timed {
    motion: Motion,
    ticks_left: u32,
}

impl Timed {
    const fn new(motion: Motion, ticks: u32) -> Self {
        Self {
            motion,
            ticks_left: ticks,
        }
    }

    /// This tick's wheels, or `None` once the time is up.
    fn next(&mut self) -> Option<Wheels> {
        self.ticks_left = self.ticks_left.checked_sub(1)?;
        Some(match self.motion {
            Motion::Run(speed) => Wheels::straight(speed),
            Motion::Turn(left) => Wheels::spin(TURN_SPEED, left),
            Motion::Reverse => Wheels::straight(-REVERSE_SPEED),
        })
    }
}

/// A turn in place of a random side and length in `lo..=hi` ticks.
fn random_turn(rng: &mut Rng, lo: u32, hi: u32) -> Timed {
    Timed::new(Motion::Turn(coin(rng)), ticks_between(rng, lo, hi))
}

/// A scripted controller: its channels, its state, one decision per tick.
/// Its whole state is RAM: a brownout rebuilds it with [`Script::new`].
trait Script: Sized {
    /// Finds the channels it needs in `schema`, in its start state.
    fn new(schema: &BodySchema<SENSORS, ACTUATORS>) -> Result<Self, LinkError>;

    /// The wheels for one sensor frame.
    fn step(&mut self, frame: &SensorFrame<SENSORS>, rng: &mut Rng) -> Wheels;
}

/// The index of the sensor channel `name`, or the body is refused.
fn sensor(schema: &BodySchema<SENSORS, ACTUATORS>, name: &str) -> Result<usize, LinkError> {
    schema
        .sensors
        .iter()
        .position(|c| c.name == name)
        .ok_or_else(|| missing("sensor", name))
}

fn missing(what: &str, name: &str) -> LinkError {
    LinkError::BoardIncompatible(format!(
        "the comparator needs a {what} channel named `{name}`, and the body has none"
    ))
}

/// Turns wheel fractions into actuator counts the body accepts: inside
/// each channel's range and safety envelope, and no faster than its rate
/// limit, as the firmware's own output stage does. Other actuators (LEDs)
/// rest at the value nearest zero.
#[derive(Clone, Debug)]
struct Drive {
    motors: [usize; 2],
    /// Allowed span per actuator: range intersected with the envelope.
    span: [(i16, i16); ACTUATORS],
    rate_limit: [i16; ACTUATORS],
    last: [i16; ACTUATORS],
    active: usize,
}

impl Drive {
    fn new(schema: &BodySchema<SENSORS, ACTUATORS>) -> Result<Self, LinkError> {
        let actuator = |name: &str| {
            schema
                .actuators
                .iter()
                .position(|c| c.name == name)
                .ok_or_else(|| missing("actuator", name))
        };
        let motors = [actuator("motor_l")?, actuator("motor_r")?];
        let mut span = [(0, 0); ACTUATORS];
        let mut rate_limit = [0; ACTUATORS];
        for (i, c) in schema.actuators.iter().enumerate() {
            span[i] = (c.min.max(c.safe_min), c.max.min(c.safe_max));
            rate_limit[i] = c.rate_limit.max(1);
        }
        let mut drive = Self {
            motors,
            span,
            rate_limit,
            last: [0; ACTUATORS],
            active: schema.actuators.len(),
        };
        drive.reset();
        Ok(drive)
    }

    /// Outputs at rest, as after a boot.
    fn reset(&mut self) {
        let n = self.active;
        for (last, &(lo, hi)) in self.last[..n].iter_mut().zip(&self.span[..n]) {
            *last = 0i16.clamp(lo, hi.max(lo));
        }
    }

    fn action(&mut self, tick: u32, wheels: Wheels) -> ActionFrame<ACTUATORS> {
        let mut target = [0; ACTUATORS];
        for (&m, fraction) in self.motors.iter().zip([wheels.left, wheels.right]) {
            let (lo, hi) = self.span[m];
            let f = fraction.clamp(-1.0, 1.0);
            let reach = if f >= 0.0 {
                f32::from(hi)
            } else {
                -f32::from(lo)
            };
            target[m] = (f * reach).round() as i16;
        }
        let n = self.active;
        let limits = self.span[..n].iter().zip(&self.rate_limit[..n]);
        for ((last, &want), (&(lo, hi), &step)) in
            self.last[..n].iter_mut().zip(&target[..n]).zip(limits)
        {
            let limited = want.clamp(last.saturating_sub(step), last.saturating_add(step));
            *last = limited.clamp(lo, hi.max(lo));
        }
        ActionFrame {
            counts: self.last,
            ..ActionFrame::zeroed(tick)
        }
    }
}

/// A [`Script`] behind the [`Link`] interface.
///
/// The random stream stands for a hardware entropy source, not RAM: it
/// carries on through brownouts, so a rebooted controller does not replay
/// the choices of its previous boot.
struct ScriptLink<S> {
    seed: u64,
    rng: Rng,
    schema: Option<BodySchema<SENSORS, ACTUATORS>>,
    drive: Option<Drive>,
    /// `None` while unpowered or unconfigured.
    script: Option<S>,
}

impl<S: Script> ScriptLink<S> {
    fn new(seed: u64) -> Self {
        Self {
            seed,
            rng: Rng::seed_from_u64(seed),
            schema: None,
            drive: None,
            script: None,
        }
    }

    /// A fresh controller, its RAM cleared.
    fn boot(&mut self) -> Result<Boot, LinkError> {
        let schema = self.schema.as_ref().ok_or(LinkError::NotRunning)?;
        self.script = Some(S::new(schema)?);
        if let Some(drive) = &mut self.drive {
            drive.reset();
        }
        Ok(Boot {
            restored: false,
            age_ticks: 0,
        })
    }
}

impl<S: Script> Link for ScriptLink<S> {
    fn configure(
        &mut self,
        config: &OrganismConfig<SENSORS, ACTUATORS>,
    ) -> Result<Boot, LinkError> {
        self.rng = Rng::seed_from_u64(self.seed);
        self.drive = Some(Drive::new(&config.schema)?);
        self.schema = Some(config.schema.clone());
        self.boot()
    }

    fn tick(&mut self, frame: &SensorFrame<SENSORS>) -> Result<TickAnswer, LinkError> {
        let (Some(script), Some(drive)) = (&mut self.script, &mut self.drive) else {
            return Err(LinkError::NotRunning);
        };
        let wheels = script.step(frame, &mut self.rng);
        Ok(TickAnswer {
            action: drive.action(frame.tick, wheels),
            introspection: None,
        })
    }

    fn power_off(&mut self) {
        self.script = None;
    }

    fn power_on(&mut self) -> Result<Boot, LinkError> {
        self.boot()
    }

    /// A comparator has no life to carry: what it does depends on the
    /// frame and its seed, never on what it learnt. The blob is empty.
    fn life_state(&mut self) -> Result<Vec<u8>, LinkError> {
        Ok(Vec::new())
    }

    /// Accepted and ignored, for the same reason: an organism's life given
    /// to a comparator must not make the run fail, and cannot change it.
    fn restore_life(&mut self, _blob: &[u8]) -> Result<(), LinkError> {
        Ok(())
    }
}
