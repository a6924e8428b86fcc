//! The robot body in rapier: a round chassis, two driven wheels, a low-friction
//! caster ball, the front bumper switch and the geometry of the nose pads.
//!
//! What it does: builds the bodies from [`RobotConfig`] at a [`Fidelity`],
//! drives the wheels (with the equal and opposite reaction on the chassis),
//! measures wheel speeds relative to the chassis, sums contact forces on the
//! bumper arc, teleports. At the reference fidelity the wheels are bodies on
//! revolute joints and rapier solves every contact; at the fast one the
//! wheels are colliders of the chassis and the `one_body` module solves all
//! of the robot's contacts.
//!
//! What it must not know: the motor's electrical model (it receives torques), the
//! dock (pin forces arrive as external forces), sensors.
//!
//! Invariants: the robot frame is x forward, y left, z up; wheel angular velocity
//! is positive when the wheel drives the robot forward; user forces are cleared
//! and re-applied every substep, so nothing leaks from one substep into the next.

mod one_body;

use super::detmath as dm;
use super::noise::Fnv1a64;
use rapier3d::prelude::*;

use super::config::{Fidelity, PlanarPose, RobotConfig};
use one_body::OneBody;

/// Collision group of everything fixed: floor, walls, obstacles, dock.
pub const GROUP_STATIC: Group = Group::GROUP_1;
/// Collision group of the chassis shell and caster.
pub const GROUP_CHASSIS: Group = Group::GROUP_2;
/// Collision group of the wheels.
pub const GROUP_WHEEL: Group = Group::GROUP_3;
/// Surfaces a wheel or caster can roll on (floor, ramp, pocket floor). Wheels and
/// caster sit inside the shell, so walls can only ever touch the shell; ball tyres
/// would otherwise poke out sideways and rub on the dock walls.
pub const GROUP_FLOOR: Group = Group::GROUP_4;

/// Interaction groups of a floor-like surface.
pub fn floor_groups() -> InteractionGroups {
    InteractionGroups::new(
        GROUP_STATIC.union(GROUP_FLOOR),
        Group::ALL,
        InteractionTestMode::And,
    )
}

/// Handles and fixed geometry of the robot.
#[derive(Debug, Clone)]
pub struct RobotBody {
    /// The chassis rigid body.
    pub chassis: RigidBodyHandle,
    wheels: Wheels,
    /// The chassis shell collider (the bumper and pads are arcs of it).
    pub shell: ColliderHandle,
    /// Chassis radius, metres.
    pub radius_m: f32,
    /// Height of the chassis body origin above the floor when level, metres.
    pub body_height_m: f32,
    /// Wheel radius, metres.
    pub wheel_radius_m: f32,
    wheel_anchor: [Vector; 2],
    bumper_cos_half_arc: f32,
}

/// How the wheels are modelled, by [`Fidelity`].
#[derive(Debug, Clone)]
enum Wheels {
    /// Left, right wheel bodies on revolute joints.
    Jointed([RigidBodyHandle; 2]),
    /// Tyres on the chassis; the robot's contacts solved as one body.
    OneBody(OneBody),
}

/// Chassis local → world for a planar pose at body height `z_m`.
pub fn planar_to_pose(p: &PlanarPose, z_m: f32) -> Pose {
    Pose::from_parts(
        Vector::new(p.x_m, p.y_m, z_m),
        Rotation::from_rotation_z(p.yaw_deg.to_radians()),
    )
}

/// A cylinder's axis is its local y in parry; ours stand on the floor along z.
pub fn upright() -> Rotation {
    Rotation::from_rotation_x(core::f32::consts::FRAC_PI_2)
}

impl RobotBody {
    /// Builds the robot at `start`.
    #[must_use = "the bodies are in the world, but their handles are only in the returned robot"]
    pub fn build(
        cfg: &RobotConfig,
        start: &PlanarPose,
        fidelity: Fidelity,
        world: &mut PhysicsWorld,
    ) -> Self {
        let radius = cfg.chassis_radius_m;
        let half_h = 0.5 * cfg.chassis_height_m;
        // The chassis body origin sits at the shell's centre.
        let body_z = cfg.ground_clearance_m + half_h;
        let pose = planar_to_pose(start, body_z);

        let chassis_mass = cfg.mass_kg - 2.0 * cfg.wheel_mass_kg;
        // Solid cylinder inertia: the battery and board fill the shell roughly evenly.
        let i_z = 0.5 * chassis_mass * radius * radius;
        let i_xy = chassis_mass
            * (3.0 * radius * radius + cfg.chassis_height_m * cfg.chassis_height_m)
            / 12.0;
        let wheel_z = cfg.wheel_radius_m - body_z;
        let half_track = 0.5 * cfg.wheel_track_m;
        let wheel_anchor = [
            Vector::new(cfg.axle_offset_x_m, half_track, wheel_z),
            Vector::new(cfg.axle_offset_x_m, -half_track, wheel_z),
        ];
        let wheel_i = 0.5 * cfg.wheel_mass_kg * cfg.wheel_radius_m * cfg.wheel_radius_m;
        let wheel_props = |at: Vector| {
            MassProperties::new(
                at,
                cfg.wheel_mass_kg,
                Vector::new(wheel_i, wheel_i, wheel_i),
            )
        };
        let mut mass_props = MassProperties::new(
            Vector::new(cfg.com_offset_x_m, 0.0, -0.3 * half_h),
            chassis_mass,
            Vector::new(i_xy, i_xy, i_z),
        );
        if fidelity == Fidelity::Fast {
            // The wheels ride on the chassis: their mass and inertia join it.
            for anchor in wheel_anchor {
                mass_props += wheel_props(anchor);
            }
        }
        let chassis = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(pose)
                .additional_mass_properties(mass_props)
                .can_sleep(false)
                .ccd_enabled(false),
        );
        // At the fast fidelity rapier detects the robot's contacts but leaves
        // them to the one-body solver.
        let solved = |builder: ColliderBuilder| match fidelity {
            Fidelity::Reference => builder,
            Fidelity::Fast => builder.solver_groups(OneBody::unsolved()),
        };
        // The shell meets fixed things and other robots' shells.
        let chassis_groups = InteractionGroups::new(
            GROUP_CHASSIS,
            GROUP_STATIC.union(GROUP_CHASSIS),
            InteractionTestMode::And,
        );
        let shell = world.insert_collider(
            solved(
                ColliderBuilder::cylinder(half_h, radius)
                    .rotation(upright().to_scaled_axis())
                    .density(0.0)
                    .friction(cfg.shell_friction)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .restitution(0.0)
                    .collision_groups(chassis_groups),
            ),
            Some(chassis),
        );
        // The caster ball hangs from the chassis floor and just touches the ground.
        let caster_groups =
            InteractionGroups::new(GROUP_CHASSIS, GROUP_FLOOR, InteractionTestMode::And);
        let caster = world.insert_collider(
            solved(
                ColliderBuilder::ball(cfg.caster_radius_m)
                    .translation(Vector::new(
                        cfg.caster_offset_x_m,
                        0.0,
                        cfg.caster_radius_m - body_z,
                    ))
                    .density(0.0)
                    .friction(cfg.caster_friction)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .collision_groups(caster_groups),
            ),
            Some(chassis),
        );
        // A ball tyre: a single, smooth contact point on floor and ramp, which a
        // cylinder's rim would turn into edge chatter.
        let wheel_groups =
            InteractionGroups::new(GROUP_WHEEL, GROUP_FLOOR, InteractionTestMode::And);
        let tyre = || {
            solved(
                ColliderBuilder::ball(cfg.wheel_radius_m)
                    .density(0.0)
                    .friction(cfg.wheel_friction)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(wheel_groups),
            )
        };
        let wheels = match fidelity {
            Fidelity::Reference => {
                let mut wheels = [chassis; 2];
                for (slot, anchor) in wheels.iter_mut().zip(wheel_anchor) {
                    let wheel_pose = pose * Pose::from_translation(anchor);
                    let wheel = world.insert_body(
                        RigidBodyBuilder::dynamic()
                            .pose(wheel_pose)
                            .can_sleep(false)
                            .additional_mass_properties(wheel_props(Vector::ZERO)),
                    );
                    world.insert_collider(tyre(), Some(wheel));
                    // The gearbox's dry friction at the wheel, as a joint motor driving to
                    // zero relative speed with a bounded torque: Coulomb friction that also
                    // holds a parked robot against the dock's pin springs.
                    let joint = RevoluteJointBuilder::new(Vector::Y)
                        .local_anchor1(anchor)
                        .local_anchor2(Vector::ZERO)
                        .contacts_enabled(false)
                        .motor_model(MotorModel::ForceBased)
                        .motor_velocity(0.0, 10.0)
                        .motor_max_force(cfg.gearbox_friction_nm);
                    world.insert_impulse_joint(chassis, wheel, joint);
                    *slot = wheel;
                }
                Wheels::Jointed(wheels)
            }
            Fidelity::Fast => {
                let tyres = wheel_anchor.map(|anchor| {
                    let tyre = world.insert_collider(tyre().translation(anchor), Some(chassis));
                    (tyre, anchor)
                });
                Wheels::OneBody(OneBody::new(
                    tyres,
                    caster,
                    shell,
                    cfg.wheel_radius_m,
                    wheel_i,
                    cfg.gearbox_friction_nm,
                ))
            }
        };

        Self {
            chassis,
            wheels,
            shell,
            radius_m: radius,
            body_height_m: body_z,
            wheel_radius_m: cfg.wheel_radius_m,
            wheel_anchor,
            bumper_cos_half_arc: dm::cos(cfg.bumper.half_arc_deg.to_radians()),
        }
    }

    /// Chassis pose.
    pub fn pose(&self, bodies: &RigidBodySet) -> Pose {
        bodies
            .get(self.chassis)
            .map_or(Pose::IDENTITY, |b| *b.position())
    }

    /// Planar pose of the chassis (x, y, yaw).
    pub fn planar(&self, bodies: &RigidBodySet) -> PlanarPose {
        let p = self.pose(bodies);
        let fwd = p.rotation * Vector::X;
        PlanarPose::new(
            p.translation.x,
            p.translation.y,
            dm::atan2(fwd.y, fwd.x).to_degrees(),
        )
    }

    /// Wheel angular velocities relative to the chassis, rad/s, positive forward.
    pub fn wheel_speeds_rad_s(&self, bodies: &RigidBodySet) -> [f32; 2] {
        let wheels = match &self.wheels {
            Wheels::Jointed(wheels) => wheels,
            Wheels::OneBody(one_body) => return one_body.speeds_rad_s(),
        };
        let Some(c) = bodies.get(self.chassis) else {
            return [0.0; 2];
        };
        let axis = c.rotation() * Vector::Y;
        let wc = c.angvel();
        wheels.map(|w| bodies.get(w).map_or(0.0, |b| (b.angvel() - wc).dot(axis)))
    }

    /// Clears last substep's user forces on all robot bodies.
    pub fn clear_forces(&self, bodies: &mut RigidBodySet) {
        let wheels = match &self.wheels {
            Wheels::Jointed(wheels) => wheels.as_slice(),
            Wheels::OneBody(_) => &[],
        };
        for h in core::iter::once(&self.chassis).chain(wheels) {
            if let Some(b) = bodies.get_mut(*h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
    }

    /// Drives the wheels with this substep's motor torques; the gearbox housing
    /// pushes back on the chassis. `damping` is each motor's torque slope
    /// against wheel speed. Call it after every other force of the substep is
    /// on the chassis: the fast wheels' grip holds against them.
    pub fn drive_wheels(
        &mut self,
        world: &mut PhysicsWorld,
        torque_nm: [f32; 2],
        damping: [f32; 2],
        dt_s: f32,
    ) {
        let wheels = match &mut self.wheels {
            Wheels::Jointed(wheels) => wheels,
            Wheels::OneBody(one_body) => {
                return one_body.drive(world, self.chassis, torque_nm, damping, dt_s);
            }
        };
        let bodies = &mut world.bodies;
        let axis = bodies
            .get(self.chassis)
            .map_or(Vector::Y, |c| c.rotation() * Vector::Y);
        let mut reaction = Vector::ZERO;
        for (w, t) in wheels.iter().zip(torque_nm) {
            if let Some(b) = bodies.get_mut(*w) {
                b.add_torque(axis * t, true);
                reaction -= axis * t;
            }
        }
        if let Some(c) = bodies.get_mut(self.chassis) {
            c.add_torque(reaction, true);
        }
    }

    /// Updates what the wheels read from the step rapier has just taken.
    pub fn after_step(&mut self, bodies: &RigidBodySet) {
        if let Wheels::OneBody(one_body) = &mut self.wheels {
            one_body.after_step(bodies, self.chassis);
        }
    }

    /// Mixes the state that lives outside rapier's bodies into a digest.
    pub fn hash_into(&self, h: &mut Fnv1a64) {
        if let Wheels::OneBody(one_body) = &self.wheels {
            for omega in one_body.speeds_rad_s() {
                h.f32(omega);
            }
        }
    }

    /// Adds an external force on the chassis at a world point (pins, soft stop).
    pub fn add_chassis_force(&self, bodies: &mut RigidBodySet, force: Vector, point: Vector) {
        if let Some(c) = bodies.get_mut(self.chassis) {
            c.add_force_at_point(force, point, true);
        }
    }

    /// Puts the robot, at rest, at a planar pose on a surface at `floor_z_m`.
    pub fn teleport(&mut self, bodies: &mut RigidBodySet, p: &PlanarPose, floor_z_m: f32) {
        let pose = planar_to_pose(p, floor_z_m + self.body_height_m);
        if let Some(c) = bodies.get_mut(self.chassis) {
            c.set_position(pose, true);
            c.set_linvel(Vector::ZERO, true);
            c.set_angvel(Vector::ZERO, true);
        }
        let wheels = match &mut self.wheels {
            Wheels::Jointed(wheels) => wheels,
            Wheels::OneBody(one_body) => return one_body.picked_up(),
        };
        for (w, anchor) in wheels.iter().zip(self.wheel_anchor) {
            if let Some(b) = bodies.get_mut(*w) {
                b.set_position(pose * Pose::from_translation(anchor), true);
                b.set_linvel(Vector::ZERO, true);
                b.set_angvel(Vector::ZERO, true);
            }
        }
    }

    /// The part of an external force at `point` that pushes the bumper back, newtons.
    pub fn bumper_share_n(&self, chassis_pose: &Pose, force: Vector, point: Vector) -> f32 {
        if self.on_bumper_arc(chassis_pose, point) {
            (-force.dot(chassis_pose.rotation * Vector::X)).max(0.0)
        } else {
            0.0
        }
    }

    /// Whether a world point on the shell lies within the bumper's front arc.
    pub fn on_bumper_arc(&self, chassis_pose: &Pose, world_point: Vector) -> bool {
        let local = chassis_pose.inverse_transform_point(world_point);
        let planar = Vector::new(local.x, local.y, 0.0);
        let len = planar.length();
        len > 1.0e-6 && planar.x / len >= self.bumper_cos_half_arc
    }

    /// Force pushing the bumper shell back along the robot's axis (the switch's
    /// travel) from rapier contacts on the front arc in the last substep, newtons.
    /// Contact forces are repulsive, so each contributes its normal impulse times
    /// the normal's share along the axis. Analytic dock forces are added by the
    /// caller through [`Self::bumper_share_n`].
    pub fn bumper_contact_force_n(&self, world: &PhysicsWorld, dt_s: f32) -> f32 {
        let chassis_pose = self.pose(&world.bodies);
        let fwd = chassis_pose.rotation * Vector::X;
        let mut impulse = 0.0;
        if let Wheels::OneBody(one_body) = &self.wheels {
            for (j, p) in one_body.shell_impulses() {
                if self.on_bumper_arc(&chassis_pose, p) {
                    impulse += j.dot(fwd).abs();
                }
            }
            return impulse / dt_s;
        }
        for pair in world.contact_pairs_with(self.shell) {
            let shell_is_first = pair.collider1 == self.shell;
            for m in pair.solver_manifolds() {
                let along = m.data.normal.dot(fwd).abs();
                for c in &m.points {
                    let local = if shell_is_first {
                        c.local_p1
                    } else {
                        c.local_p2
                    };
                    let Some(shell) = world.colliders.get(self.shell) else {
                        continue;
                    };
                    let p = shell.position().transform_point(local);
                    if self.on_bumper_arc(&chassis_pose, p) {
                        impulse += c.data.impulse.abs() * along;
                    }
                }
            }
        }
        impulse / dt_s
    }
}
