//! The dock's spring-loaded pogo pins and the foam soft stop, as analytic springs.
//!
//! Why analytic: a light dynamic plunger against a 0.6 kg robot is a stiff,
//! badly conditioned pair that jitters at 240 Hz. Instead each pin is a ray from
//! its housing along its stroke, cast against the chassis shell's real collider
//! shape; the compression is how far the shell has pushed the tip back. The pin
//! then pushes on the shell at that point with `preload + k·c + d·ċ`, and past
//! full travel it bottoms out on a stiff end stop. Contact and compression are
//! therefore geometric facts of the simulated bodies, not flags.
//!
//! Electrical contact needs two things: the tip lands on a conductive pad (an arc
//! band of the nose) and the compression reaches `min_contact_compression_m`.
//! Contact resistance then falls with compression (more spring force, larger
//! contact spot): `R = R_min + (R_max − R_min)·c_min / c`.
//!
//! What it must not know: the charger, the battery, rapier's solver.
//!
//! Invariants: no contact without compression; force is never negative (a spring
//! pushes, never pulls); resistance is finite and positive whenever `electrical`.

use super::detmath as dm;
use rapier3d::prelude::*;

use crate::charger::{ContactPolarity, DockContact};

use super::config::{PadConfig, PinConfig, SoftStopConfig};
use super::dock::{DockGeometry, PinMount};
use super::robot::RobotBody;

/// Which nose pad a point is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pad {
    /// The robot's left pad (negative terminal).
    Left,
    /// The robot's right pad (positive terminal).
    Right,
}

/// One pin's state after a substep (ground truth).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PinState {
    /// Plunger compression, metres (0 when not touching).
    pub compression_m: f32,
    /// Spring force on the robot, newtons.
    pub force_n: f32,
    /// Whether the tip touches the chassis at all.
    pub touching: bool,
    /// Whether the tip touches a pad with at least the minimum compression.
    pub electrical: bool,
    /// Pad touched, if any.
    pub pad: Option<Pad>,
    /// Contact resistance when electrical, ohms (infinite otherwise).
    pub resistance_ohm: f32,
}

/// Pins and soft stop together, with the state their damping needs.
#[derive(Debug, Clone)]
pub struct DockSprings {
    pin_cfg: PinConfig,
    stop_cfg: SoftStopConfig,
    pad_cfg: PadConfig,
    /// Last substep's pin states.
    pub pins: [PinState; 2],
    /// Last substep's soft stop compression, metres.
    pub stop_compression_m: f32,
    /// Last substep's soft stop force, newtons.
    pub stop_force_n: f32,
}

/// Stiffness multiplier once a pin bottoms out on its housing.
const BOTTOMED_STIFFNESS_GAIN: f32 = 50.0;

impl DockSprings {
    /// Springs at rest.
    pub fn new(pin_cfg: &PinConfig, stop_cfg: &SoftStopConfig, pad_cfg: &PadConfig) -> Self {
        Self {
            pin_cfg: pin_cfg.clone(),
            stop_cfg: stop_cfg.clone(),
            pad_cfg: pad_cfg.clone(),
            pins: [PinState::default(); 2],
            stop_compression_m: 0.0,
            stop_force_n: 0.0,
        }
    }

    /// Which pad (if any) a world point on the shell lies on.
    fn pad_at(&self, chassis: &Pose, body_height_m: f32, world_point: Vector) -> Option<Pad> {
        let local = chassis.inverse_transform_point(world_point);
        let angle_deg = dm::atan2(local.y, local.x).to_degrees();
        // Pad band height is measured from the surface the robot stands on, i.e. in
        // the chassis frame, so a robot on the raised pocket floor still lines up.
        let height = local.z + body_height_m;
        let band =
            (height - self.pad_cfg.centre_height_m).abs() <= 0.5 * self.pad_cfg.band_height_m;
        let in_arc = |a: f32| a >= self.pad_cfg.arc_min_deg && a <= self.pad_cfg.arc_max_deg;
        if !band {
            None
        } else if in_arc(angle_deg) {
            Some(Pad::Left)
        } else if in_arc(-angle_deg) {
            Some(Pad::Right)
        } else {
            None
        }
    }

    fn resistance_ohm(&self, compression_m: f32) -> f32 {
        let c = &self.pin_cfg;
        c.resistance_min_ohm
            + (c.resistance_max_ohm - c.resistance_min_ohm) * c.min_contact_compression_m
                / compression_m
    }

    fn pin_force_n(&self, compression_m: f32, rate_m_s: f32) -> f32 {
        let c = &self.pin_cfg;
        let elastic = c.preload_n
            + c.stiffness_n_per_m * compression_m.min(c.travel_m)
            + BOTTOMED_STIFFNESS_GAIN * c.stiffness_n_per_m * (compression_m - c.travel_m).max(0.0);
        (elastic + c.damping_n_s_per_m * rate_m_s).max(0.0)
    }

    /// Measures pin and stop compression against the chassis, applies their forces
    /// to it, and returns the force with which they push the bumper back, newtons.
    pub fn apply(
        &mut self,
        dock: &DockGeometry,
        robot: &RobotBody,
        world: &mut PhysicsWorld,
        dt_s: f32,
    ) -> f32 {
        let chassis_pose = robot.pose(&world.bodies);
        let Some(shell) = world.colliders.get(robot.shell) else {
            return 0.0;
        };
        // From the body, not the collider: a collider's cached pose is only
        // refreshed inside the physics step, so it is stale right after a teleport.
        let shell_pose = shell
            .position_wrt_parent()
            .map_or(*shell.position(), |rel| chassis_pose * *rel);
        let shape = shell.shared_shape().clone();
        let mut bumper_n = 0.0;
        let mut forces: [(Vector, Vector); 3] = [(Vector::ZERO, Vector::ZERO); 3];

        for (i, mount) in dock.pins.iter().enumerate() {
            let PinMount {
                base,
                axis,
                reach_m,
            } = *mount;
            let prev = self.pins[i];
            let ray = Ray::new(base, axis);
            let hit = shape.cast_ray(&shell_pose, &ray, reach_m, true);
            let state = match hit {
                Some(toi) => {
                    let compression = reach_m - toi;
                    let rate = if prev.touching {
                        (compression - prev.compression_m) / dt_s
                    } else {
                        0.0
                    };
                    let force = self.pin_force_n(compression, rate);
                    let point = base + axis * toi;
                    forces[i] = (axis * force, point);
                    let pad = self.pad_at(&chassis_pose, robot.body_height_m, point);
                    let electrical =
                        pad.is_some() && compression >= self.pin_cfg.min_contact_compression_m;
                    bumper_n += robot.bumper_share_n(&chassis_pose, axis * force, point);
                    PinState {
                        compression_m: compression,
                        force_n: force,
                        touching: true,
                        electrical,
                        pad,
                        resistance_ohm: if electrical {
                            self.resistance_ohm(compression)
                        } else {
                            f32::INFINITY
                        },
                    }
                }
                None => PinState {
                    resistance_ohm: f32::INFINITY,
                    ..PinState::default()
                },
            };
            self.pins[i] = state;
        }

        // Soft stop: a foam pad across the apex; a round chassis meets it at the
        // point of its outline furthest along -axis.
        let c_local = dock.frame.local(chassis_pose.translation);
        let nose_x = c_local.x - robot.radius_m;
        let depth = dock.stop_face_x_m - nose_x;
        let s = &self.stop_cfg;
        if depth > 0.0 && c_local.y.abs() <= s.half_width_m {
            let rate = if self.stop_compression_m > 0.0 {
                (depth - self.stop_compression_m) / dt_s
            } else {
                0.0
            };
            let force = (s.stiffness_n_per_m * depth + s.damping_n_s_per_m * rate).max(0.0);
            let point = dock
                .frame
                .point(nose_x, c_local.y, chassis_pose.translation.z);
            forces[2] = (dock.frame.axis * force, point);
            self.stop_compression_m = depth;
            self.stop_force_n = force;
            bumper_n += robot.bumper_share_n(&chassis_pose, dock.frame.axis * force, point);
        } else {
            self.stop_compression_m = 0.0;
            self.stop_force_n = 0.0;
        }

        for (force, point) in forces {
            if force != Vector::ZERO {
                robot.add_chassis_force(&mut world.bodies, force, point);
            }
        }
        bumper_n
    }

    /// The charging circuit: closed when each dock pin is electrically on a
    /// different pad. Normal polarity puts the dock's positive pin (its left) on
    /// the robot's positive pad (its right, when facing the dock).
    pub fn circuit(&self) -> Option<DockContact> {
        let [plus, minus] = &self.pins;
        if !(plus.electrical && minus.electrical) {
            return None;
        }
        let polarity = match (plus.pad, minus.pad) {
            (Some(Pad::Right), Some(Pad::Left)) => ContactPolarity::Normal,
            (Some(Pad::Left), Some(Pad::Right)) => ContactPolarity::Reversed,
            _ => return None,
        };
        Some(DockContact {
            resistance_ohm: f64::from(plus.resistance_ohm + minus.resistance_ohm),
            polarity,
        })
    }
}
