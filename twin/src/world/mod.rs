//! The twin's physical world: a rapier3d arena with the robot, the dock and its
//! electronics, stepped in lockstep and read through synthesised sensors.
//!
//! What it does: [`World`] is built from a [`WorldConfig`] and a seed. [`World::step`]
//! runs physics substeps; in each, the motor model turns duties into wheel torques,
//! the dock's pins and soft stop push on the chassis and its magnet pulls the
//! striker in the nose, rapier integrates, the cell
//! drains, and the station controller steps and, with the circuit closed, charges
//! the cell through the contact resistance. [`World::sense`] synthesises one
//! [`SensorFrame`] in physical units. [`World::ground_truth`] is for observers.
//! Perturbation methods let caretakers and scenarios change the world mid-run.
//!
//! What it must not know: the firmware, channel indices, ADC encodings, the rig's
//! clock. Time advances only by substeps.
//!
//! Invariants: the same config and seed, driven by the same calls, give the same
//! [`World::state_hash`] after any number of steps (rapier runs with
//! `enhanced-determinism`; every random stream is derived by name from the seed);
//! no method panics on bad input; a browned-out robot's motors coast.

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
use dock::DockGeometry;
use noise::Fnv1a64;
use pins::DockSprings;
use power::PowerTrain;
use robot::RobotBody;
use sensors::{SenseContext, SensorSuite};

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
    robot: RobotBody,
    dock: DockGeometry,
    springs: DockSprings,
    power: PowerTrain,
    sensors: SensorSuite,
    frame: SensorFrame,
    command: ActuatorCommand,
    blocker: Option<ColliderHandle>,
    substeps: u64,
    dt_s: f32,
    bumper_now_n: f32,
    bumper_peak_n: f32,
    last_sense_s: Option<f64>,
}

impl core::fmt::Debug for World {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("World")
            .field("seed", &self.seed)
            .field("substeps", &self.substeps)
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
        let robot = RobotBody::build(&cfg.robot, cfg.physics.fidelity, &mut physics);
        let dock = DockGeometry::build(
            &cfg.dock,
            cfg.robot.chassis_radius_m,
            cfg.robot.pads.centre_height_m,
            arena.ground,
            &mut physics,
        );
        let springs = DockSprings::new(&cfg.dock, &cfg.robot.pads);
        let power = PowerTrain::new(&cfg.power, &cfg.robot, cfg.arena.ambient_temp_c)?;
        let sensors = SensorSuite::new(&cfg.sensors.mounts, &cfg.dock.lures.beam_names(), seed);
        Ok(Self {
            cfg,
            seed,
            physics,
            arena,
            robot,
            dock,
            springs,
            power,
            sensors,
            frame: SensorFrame::default(),
            command: ActuatorCommand::default(),
            blocker: None,
            substeps: 0,
            dt_s,
            bumper_now_n: 0.0,
            bumper_peak_n: 0.0,
            last_sense_s: None,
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

    /// Applies actuator commands; they hold until the next call.
    ///
    /// # Errors
    /// [`WorldError::NonFiniteCommand`] for NaN or infinite values (nothing changes).
    pub fn set_actuators(&mut self, cmd: ActuatorCommand) -> Result<(), WorldError> {
        finite("left_duty", cmd.left_duty)?;
        finite("right_duty", cmd.right_duty)?;
        finite("led_level", cmd.led_level)?;
        self.command = ActuatorCommand {
            left_duty: cmd.left_duty.clamp(-1.0, 1.0),
            right_duty: cmd.right_duty.clamp(-1.0, 1.0),
            led_level: cmd.led_level.clamp(0.0, 1.0),
        };
        Ok(())
    }

    /// Runs `substeps` physics substeps (the station controller steps with each).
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
        report.rail_on = self.power.rail_on();
        report
    }

    fn local_air_c(&self) -> f32 {
        let p = self.robot.pose(&self.physics.bodies).translation;
        let l = &self.cfg.dock.lures;
        sensors::local_air_c(
            self.cfg.arena.ambient_temp_c,
            l.warmth_c,
            l.warmth_radius_m,
            (p - self.dock.warm_spot).length(),
        )
    }

    fn substep(&mut self) -> Option<RailEvent> {
        let dt = self.dt_s;
        self.robot.clear_forces(&mut self.physics.bodies);
        let spring_bumper_n = self
            .springs
            .apply(&self.dock, &self.robot, &mut self.physics, dt);
        let speeds = self.robot.wheel_speeds_rad_s(&self.physics.bodies);
        let torques = self
            .power
            .motor_torques([self.command.left_duty, self.command.right_duty], speeds);
        let damping = self.power.motor_damping();
        self.robot
            .drive_wheels(&mut self.physics, torques, damping, dt);
        self.physics.step();
        self.robot.after_step(&self.physics.bodies);
        // The magnet's pull may outweigh the push on the shell: the switch then
        // rests open, it does not read a negative force.
        self.bumper_now_n =
            (self.robot.bumper_contact_force_n(&self.physics, dt) + spring_bumper_n).max(0.0);
        self.bumper_peak_n = self.bumper_peak_n.max(self.bumper_now_n);
        self.substeps += 1;
        let contact = self.springs.circuit();
        let air = self.local_air_c();
        // The contact block sits in the dock's own warm air.
        let block = self.cfg.arena.ambient_temp_c + self.cfg.dock.lures.warmth_c;
        let now = self.now_ms();
        self.power
            .step(dt, self.command.led_level, contact, now, air, block)
    }

    /// Channel names and units of a sensor frame, in order.
    pub fn channels(&self) -> &[ChannelInfo] {
        self.sensors.channels()
    }

    /// Synthesises one reading of every channel (advances the sensors' noise streams).
    pub fn sense(&mut self) -> &SensorFrame {
        let t = self.time_s();
        let since = self.last_sense_s.map_or(0.0, |l| (t - l) as f32);
        self.last_sense_s = Some(t);
        let (linvel, angvel) = self
            .physics
            .bodies
            .get(self.robot.chassis)
            .map_or((Vector::ZERO, Vector::ZERO), |b| (b.linvel(), b.angvel()));
        let clicks = self.power.station.take_clicks();
        let emission = self.power.station.emission(self.now_ms());
        let ctx = SenseContext {
            physics: &self.physics,
            chassis: self.robot.pose(&self.physics.bodies),
            linvel,
            angvel,
            body_height_m: self.robot.body_height_m,
            since_last_s: since,
            time_s: t,
            arena: &self.arena,
            dock: &self.dock,
            lures: &self.cfg.dock.lures,
            emission,
            clicks,
            power: self.power.last,
            mcu_temp_c: self.power.mcu_temp_c,
            body_rise_k: self.power.body_rise_k,
            ambient_c: self.cfg.arena.ambient_temp_c,
            background_db_spl: self.cfg.arena.background_noise_db_spl,
            diffuse_lux: self.cfg.arena.diffuse_light_lux,
            bumper_peak_n: self.bumper_peak_n,
            bumper_threshold_n: self.cfg.robot.bumper.threshold_n,
            gravity_m_s2: self.cfg.physics.gravity_m_s2,
            noise_on: self.cfg.sensors.noise_enabled,
        };
        let mut values = core::mem::take(&mut self.frame.values);
        self.sensors.read(&ctx, &mut values);
        self.frame = SensorFrame { time_s: t, values };
        self.bumper_peak_n = self.bumper_now_n;
        &self.frame
    }

    /// The last synthesised frame.
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// A channel's value in the last frame, by name.
    pub fn reading(&self, channel: &str) -> Option<f32> {
        let i = self.channels().iter().position(|c| c.name == channel)?;
        self.frame.values.get(i).copied()
    }

    /// The truth, for observers only.
    pub fn ground_truth(&self) -> GroundTruth {
        let bodies = &self.physics.bodies;
        let pose = self.robot.planar(bodies);
        let chassis = self.robot.pose(bodies);
        let (fwd, yaw_rate) = bodies.get(self.robot.chassis).map_or((0.0, 0.0), |b| {
            (b.linvel().dot(chassis.rotation * Vector::X), b.angvel().z)
        });
        let local = self.dock.frame.local(chassis.translation);
        let facing_dock_deg = self.dock.outline.docked_pose.yaw_deg;
        let rel = (pose.yaw_deg - facing_dock_deg + 180.0).rem_euclid(360.0) - 180.0;
        let p = &self.power;
        let contact = self.springs.circuit();
        GroundTruth {
            time_s: self.time_s(),
            pose,
            height_m: chassis.translation.z,
            forward_speed_m_s: fwd,
            yaw_rate_rad_s: yaw_rate,
            wheel_speed_rad_s: self.robot.wheel_speeds_rad_s(bodies),
            soc: p.battery.soc() as f32,
            battery_v: p.last.battery_v,
            battery_current_a: p.last.battery_current_a,
            charge_current_a: p.last.charge_current_a,
            rail_on: p.rail_on(),
            brownouts: p.brownouts,
            recoveries: p.recoveries,
            pins: self.springs.pins,
            circuit_closed: contact.is_some(),
            contact_resistance_ohm: contact.map(|c| c.resistance_ohm as f32),
            soft_stop_compression_m: self.springs.stop_compression_m,
            soft_stop_force_n: self.springs.stop_force_n,
            bumper_force_n: self.bumper_now_n,
            station: p.station_state(),
            dock_frame_position_m: [local.x, local.y],
            dock_relative_yaw_deg: rel,
            mcu_temp_c: p.mcu_temp_c,
        }
    }

    // ---- perturbations ----

    /// Puts the robot, at rest, at a pose (a caretaker picks it up).
    ///
    /// # Errors
    /// [`WorldError::BadPerturbation`] for a non-finite pose.
    pub fn teleport_robot(&mut self, pose: PlanarPose) -> Result<(), WorldError> {
        if !(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.yaw_deg.is_finite()) {
            return Err(WorldError::BadPerturbation {
                what: "teleport_robot",
                reason: "pose must be finite",
            });
        }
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
        self.robot
            .teleport(&mut self.physics.bodies, &pose, floor_z);
        Ok(())
    }

    /// Sets the cell's state of charge.
    ///
    /// # Errors
    /// [`WorldError::BadPerturbation`] unless `0 <= soc <= 1`.
    pub fn set_soc(&mut self, soc: f32) -> Result<(), WorldError> {
        if !(soc.is_finite() && (0.0..=1.0).contains(&soc)) {
            return Err(WorldError::BadPerturbation {
                what: "set_soc",
                reason: "soc must be between 0 and 1",
            });
        }
        let ambient = self.cfg.arena.ambient_temp_c;
        self.power.set_soc(soc, ambient)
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
        self.power.station.set_powered(powered);
    }

    /// Deterministic digest of the dynamic state: body poses and velocities (f32
    /// bits), cell, electrics, station, springs, sensor streams and time. FNV-1a,
    /// never std's randomised hasher, so it is stable across runs and hosts.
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
        let p = &self.power;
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
        p.station.hash_into(&mut h);
        for pin in &self.springs.pins {
            h.f32(pin.compression_m);
            h.f32(pin.force_n);
        }
        h.f32(self.springs.stop_compression_m);
        self.robot.hash_into(&mut h);
        for v in [
            self.command.left_duty,
            self.command.right_duty,
            self.command.led_level,
        ] {
            h.f32(v);
        }
        self.sensors.hash_into(&mut h);
        h.finish()
    }
}
