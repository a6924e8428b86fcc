//! The robot on the floor without rapier contacts, for
//! [`Fidelity::Fast`](crate::world::config::Fidelity): the chassis is one
//! body; its two tyres and its caster are solved here once per substep,
//! before rapier integrates. Rapier still resolves the shell against walls,
//! obstacles and the dock.
//!
//! Each support (tyre or caster) finds the floor under it with a ray and gets
//! rows at its contact point: a normal row that carries the load and undoes
//! penetration, and friction rows bounded by μ times the normal impulse. A
//! tyre's rolling row carries the motor's torque and the gearbox's dry
//! friction, its side row the tyre's grip; the caster rubs in both directions.
//! Projected Gauss–Seidel sweeps over the rows of the one body find impulses
//! that stop each contact's predicted velocity within its bounds. The forces
//! already known for the substep (dock springs, magnet, gravity) are in the
//! prediction, so a parked robot holds against the pins instead of creeping;
//! the impulses go on the chassis as forces for the substep.
//!
//! A wheel that slips (its rolling row at the tyre's bound) or hangs in the air
//! spins on its own inertia, with the motor's damping taken implicitly: a light
//! wheel would otherwise be unstable at any useful substep.
//!
//! What it must not know: the motor's electrical model (torque and damping
//! arrive as numbers), the dock (its forces are already on the chassis).

use rapier3d::prelude::*;

use super::GROUP_FLOOR;

/// Sweeps over the rows; they couple only through the one body.
const SWEEPS: usize = 6;
/// Penetration left uncorrected, metres: resting contact does not jitter.
const SLOP_M: f32 = 2.0e-4;
/// Share of the penetration beyond the slop undone per substep.
const BAUMGARTE: f32 = 0.2;
/// How far below a support the floor is looked for, in support radii.
const REACH_RADII: f32 = 3.0;

/// The fixed data of one support: where it hangs and how it meets the floor.
#[derive(Debug, Clone, Copy)]
pub struct Support {
    /// Ball centre in the chassis frame.
    pub anchor: Vector,
    /// Ball radius, metres.
    pub radius_m: f32,
    /// Its friction coefficient.
    pub friction: f32,
    /// Whether its friction combines with the floor's by the larger (a tyre)
    /// or the smaller (a low-friction caster), as rapier's combine rules do.
    pub grips: bool,
}

/// One row: a direction at a point and the impulse it holds.
#[derive(Clone, Copy, Default)]
struct Row {
    dir: Vector,
    arm: Vector,
    /// Angular velocity change per unit impulse.
    turn: Vector,
    inv_k: f32,
    /// The contact speed along `dir` the row drives toward.
    target: f32,
    impulse: f32,
}

impl Row {
    fn new(dir: Vector, arm: Vector, inv_mass: f32, inv_inertia: &AngularInertia) -> Option<Self> {
        let turn = *inv_inertia * arm.cross(dir);
        let k = inv_mass + arm.cross(dir).dot(turn);
        (k > 0.0).then(|| Self {
            dir,
            arm,
            turn,
            inv_k: 1.0 / k,
            ..Self::default()
        })
    }

    /// Moves the impulse toward the target within `lo..=hi`; updates the velocity.
    fn settle(&mut self, lo: f32, hi: f32, v: &mut Vector, w: &mut Vector, inv_mass: f32) {
        let speed = self.dir.dot(*v + w.cross(self.arm));
        let next = (self.impulse + (self.target - speed) * self.inv_k).clamp(lo, hi.max(lo));
        let delta = next - self.impulse;
        self.impulse = next;
        *v += self.dir * (delta * inv_mass);
        *w += self.turn * delta;
    }
}

/// A support standing on the floor this substep.
#[derive(Clone, Copy)]
struct Footing {
    normal: Row,
    along: Row,
    across: Row,
    friction: f32,
}

/// The wheels' spin and the supports' fixed data.
#[derive(Debug, Clone)]
pub struct RollingWheels {
    /// Left tyre, right tyre, caster.
    supports: [Support; 3],
    omega_rad_s: [f32; 2],
    inertia: f32,
    gearbox_friction_nm: f32,
}

impl RollingWheels {
    /// Two tyres and a caster; `inertia` is one wheel's, kg·m².
    pub fn new(supports: [Support; 3], inertia: f32, gearbox_friction_nm: f32) -> Self {
        Self {
            supports,
            omega_rad_s: [0.0; 2],
            inertia,
            gearbox_friction_nm,
        }
    }

    /// Wheel speeds relative to the chassis, rad/s, positive forward.
    pub fn speeds_rad_s(&self) -> [f32; 2] {
        self.omega_rad_s
    }

    /// Stops the wheels (a caretaker picked the robot up).
    pub fn stop(&mut self) {
        self.omega_rad_s = [0.0; 2];
    }

    /// The floor under a support: its normal, the support's penetration
    /// (negative for a gap) and the surface's friction.
    fn floor_under(world: &PhysicsWorld, centre: Vector, radius_m: f32) -> Option<(Vector, f32, f32)> {
        let lift = radius_m;
        let ray = Ray::new(centre + Vector::Z * lift, -Vector::Z);
        let filter = QueryFilter::default().groups(InteractionGroups::new(
            Group::ALL,
            GROUP_FLOOR,
            InteractionTestMode::And,
        ));
        let (floor, hit) =
            world.cast_ray_and_get_normal(&ray, lift + REACH_RADII * radius_m, true, filter)?;
        let normal = hit.normal.try_normalize()?;
        if normal.z <= 0.0 {
            return None;
        }
        // Distance from the ball's centre to the surface plane, along its normal.
        let depth = radius_m - (hit.time_of_impact - lift) * normal.z;
        let friction = world.colliders.get(floor).map_or(0.0, |c| c.friction());
        Some((normal, depth, friction))
    }

    /// Solves the supports for the coming substep and puts their impulses on
    /// the chassis as forces; `torque_nm` is each motor's torque at the wheel
    /// and `damping` its slope against wheel speed (N·m·s/rad).
    pub fn drive(
        &mut self,
        world: &mut PhysicsWorld,
        chassis: RigidBodyHandle,
        torque_nm: [f32; 2],
        damping: [f32; 2],
        dt_s: f32,
    ) {
        let Some(body) = world.bodies.get(chassis) else {
            return;
        };
        // From the pose, not rapier's cached world frame: that lags a teleport.
        let pose = *body.position();
        let local = body.mass_properties().local_mprops;
        let com = local.world_com(&pose);
        let inv_inertia = local.world_inv_inertia(&pose.rotation);
        let inv_mass = local.inv_mass;
        let fwd = pose.rotation * Vector::X;
        // The chassis's velocity at the end of the substep if nothing held it.
        let mut v = body.linvel() + (body.user_force() * inv_mass + world.gravity) * dt_s;
        let mut w = body.angvel() + inv_inertia * body.user_torque() * dt_s;

        let mut feet: [Option<Footing>; 3] = [None; 3];
        for (foot, s) in feet.iter_mut().zip(&self.supports) {
            let centre = pose * s.anchor;
            let Some((up, depth, floor_mu)) = Self::floor_under(world, centre, s.radius_m) else {
                continue;
            };
            let arm = centre - up * s.radius_m - com;
            let Some(along) = (fwd - up * fwd.dot(up)).try_normalize() else {
                continue;
            };
            let across = up.cross(along);
            let row = |dir| Row::new(dir, arm, inv_mass, &inv_inertia);
            let (Some(mut normal), Some(along), Some(across)) = (row(up), row(along), row(across))
            else {
                continue;
            };
            // Push out what is beyond the slop; across a gap, close it this
            // substep at most (a speculative contact).
            normal.target = if depth > SLOP_M {
                BAUMGARTE * (depth - SLOP_M) / dt_s
            } else {
                depth.min(0.0) / dt_s
            };
            let friction = if s.grips {
                s.friction.max(floor_mu)
            } else {
                s.friction.min(floor_mu)
            };
            *foot = Some(Footing {
                normal,
                along,
                across,
                friction,
            });
        }

        let motor = torque_nm.map(|t| t * dt_s);
        let hold = self.gearbox_friction_nm * dt_s;
        for _ in 0..SWEEPS {
            for (i, foot) in feet.iter_mut().enumerate() {
                let Some(f) = foot else { continue };
                f.normal.settle(0.0, f32::INFINITY, &mut v, &mut w, inv_mass);
                let slip = f.friction * f.normal.impulse;
                let radius = self.supports[i].radius_m;
                // A tyre's rolling row: the motor's push with the gearbox's
                // friction around it, within the tyre's grip. The caster rubs.
                let (lo, hi) = match motor.get(i) {
                    Some(m) => ((m - hold) / radius, (m + hold) / radius),
                    None => (-slip, slip),
                };
                f.along.settle(lo.max(-slip), hi.min(slip), &mut v, &mut w, inv_mass);
                f.across.settle(-slip, slip, &mut v, &mut w, inv_mass);
            }
        }

        let Some(body) = world.bodies.get_mut(chassis) else {
            return;
        };
        for f in feet.iter().flatten() {
            for row in [f.normal, f.along, f.across] {
                body.add_force_at_point(row.dir * (row.impulse / dt_s), com + row.arm, true);
            }
        }
        for (i, omega) in self.omega_rad_s.iter_mut().enumerate() {
            let radius = self.supports[i].radius_m;
            let rolling = feet[i].filter(|f| {
                f.along.impulse.abs() < f.friction * f.normal.impulse * (1.0 - 1.0e-4)
            });
            *omega = match (rolling, feet[i]) {
                (Some(f), _) => f.along.dir.dot(v + w.cross(f.along.arm)) / radius,
                (None, foot) => {
                    // Slipping or in the air: the wheel's own balance, implicit in
                    // the motor's damping and in the gearbox's dry friction.
                    let ground = foot.map_or(0.0, |f| f.along.impulse / dt_s * radius);
                    let gain = dt_s / (self.inertia + dt_s * damping[i]);
                    let free = *omega + (torque_nm[i] - ground) * gain;
                    free.signum() * (free.abs() - self.gearbox_friction_nm * gain).max(0.0)
                }
            };
        }
    }
}
