//! The robot's contacts solved as one body, for
//! [`Fidelity::Fast`](crate::world::config::Fidelity): the chassis is the only
//! body; its tyres, caster and shell are colliders on it whose contacts rapier
//! detects but does not solve (their solver groups match nothing). Once per
//! substep, before rapier integrates, this module solves them all together.
//!
//! Every contact point gets a normal row, which carries load and undoes
//! penetration, and two friction rows bounded by μ times the normal impulse.
//! A tyre's rolling row carries the motor's torque and the gearbox's dry
//! friction instead of plain friction; its side row is the tyre's grip.
//! Projected Gauss–Seidel sweeps over the rows of the one body find impulses
//! that stop each contact's predicted velocity within its bounds. The forces
//! already on the chassis for the substep (dock springs, magnet) and gravity
//! are in the prediction, so a parked robot holds against the pins instead of
//! creeping. The impulses go on the chassis as forces for the substep.
//!
//! A wheel whose tyre slides (its rolling row at the tyre's bound) or hangs in
//! the air spins on its own inertia, with the motor's damping taken
//! implicitly: a light wheel would otherwise be unstable at any useful substep.
//!
//! What it must not know: the motor's electrical model (torque and damping
//! arrive as numbers), the dock (its forces are already on the chassis).

use rapier3d::prelude::*;

/// Sweeps over the rows, from zero each substep. The count is part of the
/// model: fewer leave jams looser, a converged solve (or a warm start) holds
/// a robot wedged in a funnel more often than the reference does. At 10 the
/// capture envelopes of both shipped docks are within 2 points of the
/// reference's (README, "Fidelity").
const SWEEPS: usize = 10;
/// Total impulse change in one sweep below which the rows have settled, N·s
/// (a micronewton over a substep).
const SETTLED_N_S: f32 = 1.0e-8;

/// One row: a direction at a point and the impulse it holds.
#[derive(Debug, Clone, Copy, Default)]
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
    fn new(dir: Vector, arm: Vector, inv_mass: f32, inv_inertia: &AngularInertia) -> Self {
        let turn = *inv_inertia * arm.cross(dir);
        let k = inv_mass + arm.cross(dir).dot(turn);
        Self {
            dir,
            arm,
            turn,
            inv_k: if k > 0.0 { 1.0 / k } else { 0.0 },
            ..Self::default()
        }
    }

    /// Moves the impulse toward the target within `lo..=hi`; updates the velocity.
    fn settle(&mut self, lo: f32, hi: f32, v: &mut Vector, w: &mut Vector, inv_mass: f32) -> f32 {
        self.settle_soft(1.0, lo, hi, v, w, inv_mass)
    }

    /// As [`Self::settle`], keeping only `keep` of the impulse each sweep: a
    /// compliant row that gives way slowly under a steady load.
    fn settle_soft(
        &mut self,
        keep: f32,
        lo: f32,
        hi: f32,
        v: &mut Vector,
        w: &mut Vector,
        inv_mass: f32,
    ) -> f32 {
        let speed = self.dir.dot(*v + w.cross(self.arm));
        let next =
            (keep * (self.impulse + (self.target - speed) * self.inv_k)).clamp(lo, hi.max(lo));
        self.push(next - self.impulse, v, w, inv_mass)
    }

    /// Adds `delta` to the impulse and its effect to the velocity; returns
    /// how far the impulse moved.
    fn push(&mut self, delta: f32, v: &mut Vector, w: &mut Vector, inv_mass: f32) -> f32 {
        self.impulse += delta;
        *v += self.dir * (delta * inv_mass);
        *w += self.turn * delta;
        delta.abs()
    }
}

/// Rapier's softness of a contact with a fixed body, so the robot's contacts
/// give as the reference's do.
struct PushOut {
    /// Push-out speed per metre of penetration, 1/s.
    per_m: f32,
    max_m_s: f32,
    /// The share of its impulse a driven tyre's side row keeps each sweep: a
    /// tyre creeps sideways under a steady side load while it drives, which
    /// is what lets a V-back centre a robot pushed into it.
    tyre_keep: f32,
}

impl PushOut {
    fn of(p: &IntegrationParameters) -> Self {
        let soft = p.static_contact_softness;
        Self {
            per_m: soft.erp_inv_dt(p.dt),
            max_m_s: p.max_corrective_velocity(),
            tyre_keep: soft.cfm_factor(p.dt),
        }
    }
}

/// The chassis as the rows see it, from its pose (not rapier's cached world
/// frame, which lags a teleport by one substep).
struct Frame {
    pose: Pose,
    com: Vector,
    inv_inertia: AngularInertia,
    inv_mass: f32,
}

impl Frame {
    fn of(body: &RigidBody) -> Self {
        let pose = *body.position();
        let local = body.mass_properties().local_mprops;
        Self {
            pose,
            com: local.world_com(&pose),
            inv_inertia: local.world_inv_inertia(&pose.rotation),
            inv_mass: local.inv_mass,
        }
    }
}

/// One contact point of the robot this substep.
#[derive(Debug, Clone, Copy)]
struct Contact {
    normal: Row,
    /// Along the wheel's rolling direction for a tyre; any tangent otherwise.
    along: Row,
    across: Row,
    friction: f32,
    /// The wheel whose tyre this contact is on.
    wheel: Option<usize>,
    /// Whether it is on the shell (the bumper reads those).
    shell: bool,
    /// The point on the robot, world frame, at the solve.
    at: Vector,
}

/// The wheels' spin and the robot's colliders.
#[derive(Debug, Clone)]
pub struct OneBody {
    /// Left tyre, right tyre.
    tyres: [ColliderHandle; 2],
    /// The tyres' centres in the chassis frame.
    tyre_anchors: [Vector; 2],
    /// Plain friction, like the shell.
    caster: ColliderHandle,
    shell: ColliderHandle,
    radius_m: f32,
    inertia: f32,
    gearbox_friction_nm: f32,
    omega_rad_s: [f32; 2],
    /// Whether each tyre rolled without sliding in the substep just solved:
    /// its speed is then read from the chassis after rapier has moved it.
    rolling: [bool; 2],
    /// This substep's contacts; kept to reuse the allocation.
    contacts: Vec<Contact>,
    /// Set when the robot was put somewhere else: rapier's contacts are
    /// still those of where it was until its next step, so the coming
    /// substep solves none.
    moved: bool,
}

impl OneBody {
    /// The solver for a robot with these colliders; each tyre is given with
    /// its centre in the chassis frame, `inertia` is one wheel's (kg·m²) and
    /// `radius_m` the tyres'.
    pub fn new(
        tyres: [(ColliderHandle, Vector); 2],
        caster: ColliderHandle,
        shell: ColliderHandle,
        radius_m: f32,
        inertia: f32,
        gearbox_friction_nm: f32,
    ) -> Self {
        Self {
            tyres: tyres.map(|(h, _)| h),
            tyre_anchors: tyres.map(|(_, at)| at),
            caster,
            shell,
            radius_m,
            inertia,
            gearbox_friction_nm,
            omega_rad_s: [0.0; 2],
            rolling: [false; 2],
            contacts: Vec::new(),
            moved: false,
        }
    }

    /// Solver groups that keep rapier's own solver off the robot's contacts.
    pub fn unsolved() -> InteractionGroups {
        InteractionGroups::none()
    }

    /// Wheel speeds relative to the chassis, rad/s, positive forward.
    pub fn speeds_rad_s(&self) -> [f32; 2] {
        self.omega_rad_s
    }

    /// Stops the wheels and lets go of what the robot touched (a caretaker
    /// picked it up and put it somewhere else).
    pub fn picked_up(&mut self) {
        self.omega_rad_s = [0.0; 2];
        self.rolling = [false; 2];
        self.moved = true;
    }

    /// Collects the contact points rapier found for the robot's colliders,
    /// with their rows, at the bodies' present poses.
    fn gather(&mut self, world: &PhysicsWorld, frame: &Frame, push_out: &PushOut, dt_s: f32) {
        self.contacts.clear();
        let Frame {
            pose,
            com,
            inv_inertia,
            inv_mass,
        } = *frame;
        let fwd = pose.rotation * Vector::X;
        let colliders = [
            (self.tyres[0], Some(0)),
            (self.tyres[1], Some(1)),
            (self.caster, None),
            (self.shell, None),
        ];
        for (collider, wheel) in colliders {
            for pair in world.contact_pairs_with(collider) {
                let (Some(c1), Some(c2)) = (
                    world.colliders.get(pair.collider1),
                    world.colliders.get(pair.collider2),
                ) else {
                    continue;
                };
                let robot_first = pair.collider1 == collider;
                // The robot's collider from the chassis pose (see [`Frame`]).
                let place = |c: &Collider, robot: bool| match (robot, c.position_wrt_parent()) {
                    (true, Some(rel)) => pose * *rel,
                    _ => *c.position(),
                };
                let (base1, base2) = (place(c1, robot_first), place(c2, !robot_first));
                for m in pair.manifolds() {
                    let (pose1, pose2) = (
                        m.subshape_pos1().map_or(base1, |p| base1 * *p),
                        m.subshape_pos2().map_or(base2, |p| base2 * *p),
                    );
                    // Collider 1's outward normal, turned to point into the robot.
                    let out1 = pose1.rotation * m.local_n1;
                    let up = if robot_first { -out1 } else { out1 };
                    for point in &m.points {
                        let p1 = pose1.transform_point(point.local_p1);
                        let p2 = pose2.transform_point(point.local_p2);
                        let gap = (p2 - p1).dot(out1);
                        let on_robot = if robot_first { p1 } else { p2 };
                        let arm = on_robot - com;
                        let row = |dir| Row::new(dir, arm, inv_mass, &inv_inertia);
                        let along = (fwd - up * fwd.dot(up))
                            .try_normalize()
                            .unwrap_or_else(|| up.any_orthonormal_vector());
                        let mut normal = row(up);
                        // Across a gap, close it this substep at most (a
                        // speculative contact); in penetration, push out.
                        normal.target = if gap > 0.0 {
                            -gap / dt_s
                        } else {
                            (-gap * push_out.per_m).min(push_out.max_m_s)
                        };
                        self.contacts.push(Contact {
                            normal,
                            along: row(along),
                            across: row(up.cross(along)),
                            friction: m.data.friction,
                            wheel,
                            shell: collider == self.shell,
                            at: on_robot,
                        });
                    }
                }
            }
        }
    }

    /// Solves the robot's contacts for the coming substep and puts them on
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
        let frame = Frame::of(body);
        let push_out = PushOut::of(&world.integration_parameters);
        if std::mem::take(&mut self.moved) {
            self.contacts.clear();
        } else {
            self.gather(world, &frame, &push_out, dt_s);
        }
        let Frame {
            com,
            inv_inertia,
            inv_mass,
            ..
        } = frame;
        // The chassis's velocity at the end of the substep if nothing touched it.
        let mut v = body.linvel() + (body.user_force() * inv_mass + world.gravity) * dt_s;
        let mut w = body.angvel() + inv_inertia * body.user_torque() * dt_s;

        let creep = push_out.tyre_keep;
        let motor = torque_nm.map(|t| t / self.radius_m * dt_s);
        let hold = self.gearbox_friction_nm / self.radius_m * dt_s;
        // A tyre touching at several points (floor and a ramp's edge) shares
        // its motor among them: evenly at first, then by load.
        let touches = self.contacts.iter().fold([0u8; 2], |mut n, c| {
            if let Some(i) = c.wheel {
                n[i] += 1;
            }
            n
        });
        for sweep in 0..SWEEPS {
            let mut load = [0.0f32; 2];
            for c in &self.contacts {
                if let Some(i) = c.wheel {
                    load[i] += c.normal.impulse;
                }
            }
            let mut moved = 0.0;
            for c in &mut self.contacts {
                moved += c
                    .normal
                    .settle(0.0, f32::INFINITY, &mut v, &mut w, inv_mass);
                let slip = c.friction * c.normal.impulse;
                let grip = |j: f32| j.clamp(-slip, slip);
                // A tyre's rolling row: the motor's push with the gearbox's
                // friction around it, within the tyre's grip.
                let (lo, hi) = match c.wheel {
                    Some(i) => {
                        let share = if sweep == 0 || load[i] <= 0.0 {
                            1.0 / f32::from(touches[i].max(1))
                        } else {
                            c.normal.impulse / load[i]
                        };
                        (
                            grip((motor[i] - hold) * share),
                            grip((motor[i] + hold) * share),
                        )
                    }
                    None => (-slip, slip),
                };
                moved += c.along.settle(lo, hi, &mut v, &mut w, inv_mass);
                // A tyre under drive creeps sideways (its grip is busy
                // transmitting torque); a parked one holds.
                let keep = match c.wheel {
                    Some(i) if motor[i].abs() > hold => creep,
                    _ => 1.0,
                };
                moved += c
                    .across
                    .settle_soft(keep, -slip, slip, &mut v, &mut w, inv_mass);
                // Coulomb's cone, not a box: the tyre's grip is one budget for
                // both directions.
                let total = (c.along.impulse * c.along.impulse
                    + c.across.impulse * c.across.impulse)
                    .sqrt();
                if total > slip {
                    let scale = slip / total;
                    for row in [&mut c.along, &mut c.across] {
                        let next = row.impulse * scale;
                        moved += row.push(next - row.impulse, &mut v, &mut w, inv_mass);
                    }
                }
            }
            // Settled: further sweeps would change nothing.
            if moved < SETTLED_N_S {
                break;
            }
        }

        let Some(body) = world.bodies.get_mut(chassis) else {
            return;
        };
        // Per wheel: the floor's push along its rolling rows, whether it
        // touches at all, and whether any touch slides.
        let mut push = [0.0f32; 2];
        let mut touching = [false; 2];
        let mut sliding = [false; 2];
        for c in &self.contacts {
            for row in [c.normal, c.along, c.across] {
                body.add_force_at_point(row.dir * (row.impulse / dt_s), com + row.arm, true);
            }
            // A speculative contact carries nothing: it neither holds nor slides.
            if let Some(i) = c.wheel.filter(|_| c.normal.impulse > 0.0) {
                push[i] += c.along.impulse;
                touching[i] = true;
                sliding[i] |=
                    c.along.impulse.abs() >= c.friction * c.normal.impulse * (1.0 - 1.0e-4);
            }
        }
        for (i, omega) in self.omega_rad_s.iter_mut().enumerate() {
            self.rolling[i] = touching[i] && !sliding[i];
            if !self.rolling[i] {
                // Sliding or in the air: the wheel's own balance, implicit in
                // the motor's damping and in the gearbox's dry friction.
                let push = push[i] / dt_s * self.radius_m;
                let gain = dt_s / (self.inertia + dt_s * damping[i]);
                let free = *omega + (torque_nm[i] - push) * gain;
                *omega = free.signum() * (free.abs() - self.gearbox_friction_nm * gain).max(0.0);
            }
        }
    }

    /// The normal impulses the last solve put on the shell, each with its
    /// point on the shell (world frame, at the solve).
    pub fn shell_impulses(&self) -> impl Iterator<Item = (Vector, Vector)> + '_ {
        self.contacts
            .iter()
            .filter(|c| c.shell)
            .map(|c| (c.normal.dir * c.normal.impulse, c.at))
    }

    /// Reads the rolling wheels' speeds from the chassis rapier has just moved.
    pub fn after_step(&mut self, bodies: &RigidBodySet, chassis: RigidBodyHandle) {
        let Some(body) = bodies.get(chassis) else {
            return;
        };
        let pose = *body.position();
        let fwd = pose.rotation * Vector::X;
        for (i, anchor) in self.tyre_anchors.iter().enumerate() {
            if self.rolling[i] {
                let contact = pose * *anchor - Vector::Z * self.radius_m;
                self.omega_rad_s[i] = body.velocity_at_point(contact).dot(fwd) / self.radius_m;
            }
        }
    }
}
