//! The twin's physical world: a rapier3d arena with its robots, the dock and its
//! electronics, stepped in lockstep and read through synthesised sensors.
//!
//! What it does: [`World`] is built from a [`WorldConfig`] and a seed, with one
//! robot or the population `[[world.robots]]` places, every robot with the same
//! body. [`World::step`] runs physics substeps; in each, every robot's motor model
//! turns duties into wheel torques, the dock's pins and soft stop push on the
//! chassis and its magnet pulls the striker in the nose, rapier integrates (the
//! robots' shells collide with each other), the cells drain, and the one station
//! controller steps and, with a robot's circuit closed, charges that robot's cell
//! through the contact resistance: one robot on the pins at a time.
//! [`World::sense_of`] synthesises one robot's [`SensorFrame`] in physical units
//! (the other robots block its rays and their lit LEDs reach its light sensors).
//! [`World::ground_truth_of`] is for observers. The methods without `_of` are the
//! first robot's, which is the only one of a world that places none. Perturbation
//! methods let caretakers and scenarios change the world mid-run.
//!
//! What it must not know: the firmware, channel indices, ADC encodings, the rig's
//! clock. Time advances only by substeps.
//!
//! Invariants: the same config and seed, driven by the same calls, give the same
//! [`World::state_hash`] after any number of steps (rapier runs with
//! `enhanced-determinism`; every random stream is derived by name from the seed,
//! a robot's by its id, the first robot's being the world's own); a world that
//! places one robot is the world of one, hash for hash; no method panics on bad
//! input; a browned-out robot's motors coast.

pub mod arena;
pub mod config;
pub mod detmath;
pub mod dock;
pub mod dock_outline;
pub mod error;
pub mod noise;
pub mod pins;
pub mod power;
pub mod robot;
pub mod scripted;
pub mod sensors;
pub mod station_port;
pub mod truth;

use rapier3d::prelude::*;

pub use config::{ObstacleConfig, PlanarPose, WorldConfig};
pub use dock_outline::DockOutline;
pub use error::{ConfigError, WorldError};
pub use pins::{Pad, PinState};
pub use sensors::{ChannelInfo, SensorFrame, Unit};
pub use truth::GroundTruth;

use crate::power_rail::RailEvent;
use arena::Arena;
use config::MAX_ROBOTS;
use dock::DockGeometry;
use emergent_station::StationConfig;
use noise::Fnv1a64;
use pins::DockSprings;
use power::PowerTrain;
use robot::RobotBody;
use sensors::{Glow, SenseContext, SensorSuite};
use station_port::StationPort;

/// What the firmware commands, as the body's actuators see it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorCommand {
    /// Left motor duty, −1..1 (saturated by the bridge).
    pub left_duty: f32,
    /// Right motor duty, −1..1.
    pub right_duty: f32,
    /// Robot LED brightness, 0..1.
    pub led_level: f32,
}

/// What happened during a [`World::step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepReport {
    /// Brownouts during this step.
    pub brownouts: u32,
    /// Boots after a brownout during this step.
    pub recoveries: u32,
    /// Whether the rail is on at the end of the step.
    pub rail_on: bool,
}

/// The simulated world.
///
/// ```
/// use emergent_twin::world::{ActuatorCommand, World, WorldConfig};
///
/// let mut world = World::new(WorldConfig::default(), 42)?;
/// world.set_actuators(ActuatorCommand { left_duty: 0.5, right_duty: 0.5, led_level: 0.0 })?;
/// let report = world.step(8); // one 1/30 s control period at 240 Hz
/// assert!(report.rail_on && report.brownouts == 0);
/// let values = world.sense().values.len();
/// assert_eq!(values, world.channels().len());
/// let truth = world.ground_truth(); // for observers, never for the firmware
/// assert!(truth.soc > 0.0 && truth.rail_on);
/// # Ok::<(), emergent_twin::world::WorldError>(())
/// ```
pub struct World {
    cfg: WorldConfig,
    seed: u64,
    physics: PhysicsWorld,
    arena: Arena,
    dock: DockGeometry,
    /// The dock's controller, shared by every robot.
    station: StationPort,
    /// In `cfg.placements(seed)` order; never empty.
    robots: Vec<Robot>,
    blocker: Option<ColliderHandle>,
    substeps: u64,
    dt_s: f32,
}

/// One robot of the world: its body, electrics, sensors and what it was
/// last commanded.
struct Robot {
    id: String,
    body: RobotBody,
    /// The dock's pins, soft stop and magnet as they press on this robot.
    springs: DockSprings,
    power: PowerTrain,
    sensors: SensorSuite,
    frame: SensorFrame,
    command: ActuatorCommand,
    bumper_now_n: f32,
    bumper_peak_n: f32,
    last_sense_s: Option<f64>,
    /// The station's relay clicks this robot's microphone has heard.
    clicks_heard: u32,
}

impl core::fmt::Debug for World {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("World")
            .field("seed", &self.seed)
            .field("substeps", &self.substeps)
            .field("robots", &self.robots.len())
            .finish_non_exhaustive()
    }
}

fn finite(field: &'static str, value: f32) -> Result<f32, WorldError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(WorldError::NonFiniteCommand { field, value })
    }
}

impl World {
    /// Builds a world; the config is validated first.
    ///
    /// # Errors
    /// [`WorldError::Config`] for any invalid value.
    pub fn new(cfg: WorldConfig, seed: u64) -> Result<Self, WorldError> {
        cfg.validate()?;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -cfg.physics.gravity_m_s2);
        let ip = &mut physics.integration_parameters;
        ip.dt = 1.0 / cfg.physics.physics_hz;
        // Tolerances scale with the robot: a 0.16 m body, millimetre contacts.
        ip.length_unit = 2.0 * cfg.robot.chassis_radius_m;
        ip.num_solver_iterations = cfg.physics.solver_iterations as usize;
        let dt_s = ip.dt;

        let arena = Arena::build(&cfg.arena, &mut physics)?;
        let mut robots = Vec::new();
        for (i, placement) in cfg.placements(seed)?.into_iter().enumerate() {
            let body = RobotBody::build(
                &cfg.robot,
                &placement.start,
                cfg.physics.fidelity,
                &mut physics,
            );
            // The first robot's streams are the world's own, as when a world
            // held one robot; the others' are derived from the seed by id.
            let sensor_seed = if i == 0 {
                seed
            } else {
                noise::twin_stream_seed(seed, &format!("robot/{}", placement.id))
            };
            robots.push(Robot {
                id: placement.id,
                body,
                springs: DockSprings::new(&cfg.dock, &cfg.robot.pads),
                power: PowerTrain::new(&cfg.power, &cfg.robot, cfg.arena.ambient_temp_c)?,
                sensors: SensorSuite::new(
                    &cfg.sensors.mounts,
                    &cfg.dock.lures.beam_names(),
                    sensor_seed,
                ),
                frame: SensorFrame::default(),
                command: ActuatorCommand::default(),
                bumper_now_n: 0.0,
                bumper_peak_n: 0.0,
                last_sense_s: None,
                clicks_heard: 0,
            });
        }
        let dock = DockGeometry::build(
            &cfg.dock,
            cfg.robot.chassis_radius_m,
            cfg.robot.pads.centre_height_m,
            arena.ground,
            &mut physics,
        );
        let station = StationPort::new(StationConfig::default()).map_err(WorldError::Station)?;
        Ok(Self {
            cfg,
            seed,
            physics,
            arena,
            dock,
            station,
            robots,
            blocker: None,
            substeps: 0,
            dt_s,
        })
    }

    /// The configuration the world was built from (obstacle edits not included).
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// Length of one physics substep, seconds.
    pub fn substep_s(&self) -> f32 {
        self.dt_s
    }

    /// Virtual time, seconds.
    pub fn time_s(&self) -> f64 {
        self.substeps as f64 / f64::from(self.cfg.physics.physics_hz)
    }

    fn now_ms(&self) -> u32 {
        // Wraps like the station MCU's millisecond counter.
        ((self.substeps as f64 * 1000.0 / f64::from(self.cfg.physics.physics_hz)) as u64
            & 0xffff_ffff) as u32
    }

    /// How many robots the world holds (at least one).
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// The robots' ids, in the order the `_of` methods number them.
    pub fn robot_ids(&self) -> impl Iterator<Item = &str> {
        self.robots.iter().map(|r| r.id.as_str())
    }

    fn robot(&self, robot: usize) -> Result<&Robot, WorldError> {
        let count = self.robots.len();
        self.robots
            .get(robot)
            .ok_or(WorldError::UnknownRobot { robot, count })
    }

    fn robot_mut(&mut self, robot: usize) -> Result<&mut Robot, WorldError> {
        let count = self.robots.len();
        self.robots
            .get_mut(robot)
            .ok_or(WorldError::UnknownRobot { robot, count })
    }

    /// Applies the first robot's actuator commands; see [`World::set_actuators_of`].
    ///
    /// # Errors
    /// [`WorldError::NonFiniteCommand`] for NaN or infinite values (nothing changes).
    pub fn set_actuators(&mut self, cmd: ActuatorCommand) -> Result<(), WorldError> {
        self.set_actuators_of(0, cmd)
    }

    /// Applies a robot's actuator commands; they hold until the next call.
    ///
    /// # Errors
    /// [`WorldError::NonFiniteCommand`] for NaN or infinite values (nothing
    /// changes); [`WorldError::UnknownRobot`].
    pub fn set_actuators_of(
        &mut self,
        robot: usize,
        cmd: ActuatorCommand,
    ) -> Result<(), WorldError> {
        finite("left_duty", cmd.left_duty)?;
        finite("right_duty", cmd.right_duty)?;
        finite("led_level", cmd.led_level)?;
        self.robot_mut(robot)?.command = ActuatorCommand {
            left_duty: cmd.left_duty.clamp(-1.0, 1.0),
            right_duty: cmd.right_duty.clamp(-1.0, 1.0),
            led_level: cmd.led_level.clamp(0.0, 1.0),
        };
        Ok(())
    }

    /// Runs `substeps` physics substeps (the station controller steps with
    /// each); the report is the first robot's (the others' rails are in
    /// their [`World::ground_truth_of`]).
    #[must_use = "the report says whether the robot browned out or booted during the step; \
                  `let _ =` says that only the state matters here"]
    pub fn step(&mut self, substeps: u32) -> StepReport {
        let mut report = StepReport::default();
        for _ in 0..substeps {
            match self.substep() {
                Some(RailEvent::BrownedOut) => report.brownouts += 1,
                Some(RailEvent::Recovered) => report.recoveries += 1,
                None => {}
            }
        }
        report.rail_on = self.robots[0].power.rail_on();
        report
    }

    /// One substep; returns the first robot's rail transition.
    fn substep(&mut self) -> Option<RailEvent> {
        let dt = self.dt_s;
        let mut spring_bumper_n = [0.0f32; MAX_ROBOTS];
        for (r, spring_n) in self.robots.iter_mut().zip(&mut spring_bumper_n) {
            r.body.clear_forces(&mut self.physics.bodies);
            *spring_n = r.springs.apply(&self.dock, &r.body, &mut self.physics, dt);
            let speeds = r.body.wheel_speeds_rad_s(&self.physics.bodies);
            let torques = r
                .power
                .motor_torques([r.command.left_duty, r.command.right_duty], speeds);
            let damping = r.power.motor_damping();
            r.body.drive_wheels(&mut self.physics, torques, damping, dt);
        }
        self.physics.step();
        for (r, spring_n) in self.robots.iter_mut().zip(spring_bumper_n) {
            r.body.after_step(&self.physics.bodies);
            // The magnet's pull may outweigh the push on the shell: the switch
            // then rests open, it does not read a negative force.
            r.bumper_now_n = (r.body.bumper_contact_force_n(&self.physics, dt) + spring_n).max(0.0);
            r.bumper_peak_n = r.bumper_peak_n.max(r.bumper_now_n);
        }
        self.substeps += 1;
        // The contact block sits in the dock's own warm air.
        let block = self.cfg.arena.ambient_temp_c + self.cfg.dock.lures.warmth_c;
        let now = self.now_ms();
        let source = self.station.source();
        // One robot on the pins at a time: the station charges the first
        // whose pads close its circuit and reads that robot's side; with
        // none, it reads the first robot's open contacts.
        let mut served = None;
        let mut first = None;
        for r in &mut self.robots {
            let contact = r.springs.circuit().filter(|_| served.is_none());
            let air = local_air_c(&self.cfg, &self.dock, &self.physics, &r.body);
            let stepped = r
                .power
                .step(dt, r.command.led_level, source, contact, now, air, block);
            if contact.is_some() {
                served = Some(stepped.1);
            }
            first.get_or_insert(stepped);
        }
        let (event, open) = first?;
        self.station.step(served.unwrap_or(open));
        event
    }

    /// Channel names and units of a sensor frame, in order (every robot's).
    pub fn channels(&self) -> &[ChannelInfo] {
        self.robots[0].sensors.channels()
    }

    /// Synthesises one reading of every channel of the first robot; see
    /// [`World::sense_of`].
    pub fn sense(&mut self) -> &SensorFrame {
        self.sense_robot(0)
    }

    /// Synthesises one reading of every channel of a robot (advances its
    /// sensors' noise streams).
    ///
    /// # Errors
    /// [`WorldError::UnknownRobot`].
    pub fn sense_of(&mut self, robot: usize) -> Result<&SensorFrame, WorldError> {
        self.robot(robot)?;
        Ok(self.sense_robot(robot))
    }

    /// [`World::sense_of`] for an index known to be in range.
    fn sense_robot(&mut self, robot: usize) -> &SensorFrame {
        let t = self.time_s();
        let now = self.now_ms();
        // What the others show this robot: their status LEDs, lit while
        // their rail is on.
        let mut leds = [Glow {
            at: Vector::ZERO,
            cd: 0.0,
        }; MAX_ROBOTS];
        let mut lit = 0;
        for (j, o) in self.robots.iter().enumerate() {
            if j != robot && o.power.rail_on() && lit < MAX_ROBOTS {
                let top = Vector::new(0.0, 0.0, self.cfg.robot.led_height_m - o.body.body_height_m);
                leds[lit] = Glow {
                    at: o.body.pose(&self.physics.bodies).transform_point(top),
                    cd: self.cfg.robot.led_intensity_cd * o.command.led_level,
                };
                lit += 1;
            }
        }
        let emission = self.station.emission(now);
        let r = &mut self.robots[robot];
        let since = r.last_sense_s.map_or(0.0, |l| (t - l) as f32);
        r.last_sense_s = Some(t);
        let clicks = self.station.clicks_since(&mut r.clicks_heard);
        let (linvel, angvel) = self
            .physics
            .bodies
            .get(r.body.chassis)
            .map_or((Vector::ZERO, Vector::ZERO), |b| (b.linvel(), b.angvel()));
        let ctx = SenseContext {
            physics: &self.physics,
            own_body: r.body.chassis,
            chassis: r.body.pose(&self.physics.bodies),
            other_leds: &leds[..lit],
            linvel,
            angvel,
            body_height_m: r.body.body_height_m,
            since_last_s: since,
            time_s: t,
            arena: &self.arena,
            dock: &self.dock,
            lures: &self.cfg.dock.lures,
            emission,
            clicks,
            power: r.power.last,
            mcu_temp_c: r.power.mcu_temp_c,
            body_rise_k: r.power.body_rise_k,
            ambient_c: self.cfg.arena.ambient_temp_c,
            background_db_spl: self.cfg.arena.background_noise_db_spl,
            diffuse_lux: self.cfg.arena.diffuse_light_lux,
            bumper_peak_n: r.bumper_peak_n,
            bumper_threshold_n: self.cfg.robot.bumper.threshold_n,
            gravity_m_s2: self.cfg.physics.gravity_m_s2,
            noise_on: self.cfg.sensors.noise_enabled,
        };
        let mut values = core::mem::take(&mut r.frame.values);
        r.sensors.read(&ctx, &mut values);
        r.frame = SensorFrame { time_s: t, values };
        r.bumper_peak_n = r.bumper_now_n;
        &r.frame
    }

    /// The first robot's last synthesised frame.
    pub fn frame(&self) -> &SensorFrame {
        &self.robots[0].frame
    }

    /// A channel's value in the first robot's last frame, by name.
    pub fn reading(&self, channel: &str) -> Option<f32> {
        let i = self.channels().iter().position(|c| c.name == channel)?;
        self.frame().values.get(i).copied()
    }

    /// The first robot's truth; see [`World::ground_truth_of`].
    pub fn ground_truth(&self) -> GroundTruth {
        self.truth_of(&self.robots[0])
    }

    /// A robot's truth, for observers only.
    ///
    /// # Errors
    /// [`WorldError::UnknownRobot`].
    pub fn ground_truth_of(&self, robot: usize) -> Result<GroundTruth, WorldError> {
        Ok(self.truth_of(self.robot(robot)?))
    }

    fn truth_of(&self, r: &Robot) -> GroundTruth {
        let bodies = &self.physics.bodies;
        let pose = r.body.planar(bodies);
        let chassis = r.body.pose(bodies);
        let (fwd, yaw_rate) = bodies.get(r.body.chassis).map_or((0.0, 0.0), |b| {
            (b.linvel().dot(chassis.rotation * Vector::X), b.angvel().z)
        });
        let local = self.dock.frame.local(chassis.translation);
        let facing_dock_deg = self.dock.outline.docked_pose.yaw_deg;
        let rel = (pose.yaw_deg - facing_dock_deg + 180.0).rem_euclid(360.0) - 180.0;
        let p = &r.power;
        let contact = r.springs.circuit();
        GroundTruth {
            time_s: self.time_s(),
            pose,
            height_m: chassis.translation.z,
            forward_speed_m_s: fwd,
            yaw_rate_rad_s: yaw_rate,
            wheel_speed_rad_s: r.body.wheel_speeds_rad_s(bodies),
            soc: p.battery.soc() as f32,
            battery_v: p.last.battery_v,
            battery_current_a: p.last.battery_current_a,
            charge_current_a: p.last.charge_current_a,
            rail_on: p.rail_on(),
            brownouts: p.brownouts,
            recoveries: p.recoveries,
            pins: r.springs.pins,
            circuit_closed: contact.is_some(),
            contact_resistance_ohm: contact.map(|c| c.resistance_ohm as f32),
            soft_stop_compression_m: r.springs.stop_compression_m,
            soft_stop_force_n: r.springs.stop_force_n,
            bumper_force_n: r.bumper_now_n,
            station: self.station.state(),
            dock_frame_position_m: [local.x, local.y],
            dock_relative_yaw_deg: rel,
            mcu_temp_c: p.mcu_temp_c,
        }
    }

    // ---- perturbations ----

    /// Puts the first robot somewhere; see [`World::teleport_robot_of`].
    ///
    /// # Errors
    /// [`WorldError::BadPerturbation`] for a non-finite pose.
    pub fn teleport_robot(&mut self, pose: PlanarPose) -> Result<(), WorldError> {
        self.teleport_robot_of(0, pose)
    }

    /// Puts a robot, at rest, at a pose (a caretaker picks it up).
    ///
    /// # Errors
    /// [`WorldError::BadPerturbation`] for a non-finite pose;
    /// [`WorldError::UnknownRobot`].
    pub fn teleport_robot_of(&mut self, robot: usize, pose: PlanarPose) -> Result<(), WorldError> {
        if !(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.yaw_deg.is_finite()) {
            return Err(WorldError::BadPerturbation {
                what: "teleport_robot",
                reason: "pose must be finite",
            });
        }
        self.robot(robot)?;
        // Land on whatever surface is there (room floor, dock ramp, pocket floor):
        // a body placed inside the raised pocket floor would be violently ejected.
        let probe_z = 0.05;
        let ray = Ray::new(Vector::new(pose.x_m, pose.y_m, probe_z), -Vector::Z);
        let filter = QueryFilter::default().groups(InteractionGroups::new(
            Group::ALL,
            robot::GROUP_STATIC,
            InteractionTestMode::And,
        ));
        let floor_z = self
            .physics
            .cast_ray(&ray, 0.1, true, filter)
            .map_or(0.0, |(_, toi)| probe_z - toi);
        self.robots[robot]
            .body
            .teleport(&mut self.physics.bodies, &pose, floor_z);
        Ok(())
    }

    /// Sets the first robot's state of charge; see [`World::set_soc_of`].
    ///
    /// # Errors
    /// [`WorldError::BadPerturbation`] unless `0 <= soc <= 1`.
    pub fn set_soc(&mut self, soc: f32) -> Result<(), WorldError> {
        self.set_soc_of(0, soc)
    }

    /// Sets a robot's state of charge.
    ///
    /// # Errors
    /// [`WorldError::BadPerturbation`] unless `0 <= soc <= 1`;
    /// [`WorldError::UnknownRobot`].
    pub fn set_soc_of(&mut self, robot: usize, soc: f32) -> Result<(), WorldError> {
        if !(soc.is_finite() && (0.0..=1.0).contains(&soc)) {
            return Err(WorldError::BadPerturbation {
                what: "set_soc",
                reason: "soc must be between 0 and 1",
            });
        }
        let ambient = self.cfg.arena.ambient_temp_c;
        self.robot_mut(robot)?.power.set_soc(soc, ambient)
    }

    /// Adds an obstacle.
    ///
    /// # Errors
    /// Invalid geometry or a duplicate id.
    pub fn add_obstacle(&mut self, obstacle: ObstacleConfig) -> Result<(), WorldError> {
        self.arena.add_obstacle(obstacle, &mut self.physics)
    }

    /// Moves an obstacle.
    ///
    /// # Errors
    /// [`WorldError::UnknownObstacle`].
    pub fn move_obstacle(&mut self, id: &str, pose: PlanarPose) -> Result<(), WorldError> {
        if !(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.yaw_deg.is_finite()) {
            return Err(WorldError::BadPerturbation {
                what: "move_obstacle",
                reason: "pose must be finite",
            });
        }
        self.arena.move_obstacle(id, pose, &mut self.physics)
    }

    /// Removes an obstacle.
    ///
    /// # Errors
    /// [`WorldError::UnknownObstacle`].
    pub fn remove_obstacle(&mut self, id: &str) -> Result<(), WorldError> {
        self.arena.remove_obstacle(id, &mut self.physics)
    }

    /// Switches an ambient light.
    ///
    /// # Errors
    /// [`WorldError::UnknownLight`].
    pub fn set_light(&mut self, id: &str, on: bool) -> Result<(), WorldError> {
        self.arena.set_light(id, on)
    }

    /// Blocks (or clears) the dock's pocket entrance with a box.
    pub fn block_dock(&mut self, blocked: bool) {
        match (blocked, self.blocker) {
            (true, None) => {
                self.blocker = Some(
                    self.dock
                        .insert_blocker(self.arena.ground, &mut self.physics),
                )
            }
            (false, Some(h)) => {
                self.physics.remove_collider(h);
                self.blocker = None;
            }
            _ => {}
        }
    }

    /// Cuts or restores the station's mains power.
    pub fn set_station_power(&mut self, powered: bool) {
        self.station.set_powered(powered);
    }

    /// Deterministic digest of the dynamic state: body poses and velocities (f32
    /// bits), cells, electrics, station, springs, sensor streams and time.
    /// FNV-1a, never std's randomised hasher, so it is stable across runs and
    /// hosts. The station comes after the first robot's electrics, where it
    /// sat when a world held one robot, so a world of one hashes as it did.
    pub fn state_hash(&self) -> u64 {
        let mut h = Fnv1a64::default();
        h.u64(self.seed);
        h.u64(self.substeps);
        for (_, b) in self.physics.bodies.iter() {
            let p = b.position();
            for v in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ] {
                h.f32(v);
            }
            let (lv, av) = (b.linvel(), b.angvel());
            for v in [lv.x, lv.y, lv.z, av.x, av.y, av.z] {
                h.f32(v);
            }
        }
        for (k, r) in self.robots.iter().enumerate() {
            let p = &r.power;
            h.u64(p.battery.charge_ah().to_bits());
            h.u64(p.battery.temperature_c().to_bits());
            h.bool(p.rail_on());
            h.u64(u64::from(p.brownouts));
            for v in [
                p.last.battery_v,
                p.last.battery_current_a,
                p.last.charge_current_a,
                p.mcu_temp_c,
                p.body_rise_k,
            ] {
                h.f32(v);
            }
            if k == 0 {
                self.station.hash_into(&mut h, r.clicks_heard);
            }
            for pin in &r.springs.pins {
                h.f32(pin.compression_m);
                h.f32(pin.force_n);
            }
            h.f32(r.springs.stop_compression_m);
            r.body.hash_into(&mut h);
            for v in [
                r.command.left_duty,
                r.command.right_duty,
                r.command.led_level,
            ] {
                h.f32(v);
            }
            r.sensors.hash_into(&mut h);
        }
        h.finish()
    }
}

/// The air around a robot: the room's, warmer near the dock's warm spot.
fn local_air_c(
    cfg: &WorldConfig,
    dock: &DockGeometry,
    physics: &PhysicsWorld,
    body: &RobotBody,
) -> f32 {
    let p = body.pose(&physics.bodies).translation;
    let l = &cfg.dock.lures;
    sensors::local_air_c(
        cfg.arena.ambient_temp_c,
        l.warmth_c,
        l.warmth_radius_m,
        (p - dock.warm_spot).length(),
    )
}
