//! The dock's analytic contact forces: the spring-loaded pogo pins, the foam
//! soft stop and the holding magnet.
//!
//! Why analytic: a light dynamic plunger against a 0.6 kg robot is a stiff,
//! badly conditioned pair that jitters at 240 Hz. Instead each pin is a ray from
//! its housing along its stroke, cast against the chassis shell; the compression
//! is how far the shell has pushed the tip back. The pin then pushes on the shell
//! at that point with `preload + k·c + d·ċ`, and past full travel it bottoms out
//! on a stiff end stop. Contact and compression are therefore geometric facts of
//! the simulated bodies, not flags. The shell is a cylinder, so the ray is solved
//! in closed form (a quadratic on its side, a plane at each cap): parry's
//! iterative support-map cast was seen to miss, for one substep, a shell that
//! stood 2 mm into the pin's stroke, dropping a seated robot's circuit.
//!
//! Electrical contact needs two things: the tip lands on a conductive pad (an arc
//! band of the nose) and the compression reaches `min_contact_compression_m`.
//! Contact resistance then falls with compression (more spring force, larger
//! contact spot): `R = R_min + (R_max − R_min)·c_min / c`.
//!
//! Why a magnet: springs only push. A seated robot with its motors off is held
//! by nothing but gearbox friction, and the pins' push walks it off the pads
//! (seen in the twin: contact lost after seconds at 120 Hz, after minutes at
//! 240 Hz). Docks that must hold a resting device on pogo pins hold it with a
//! magnet and a steel striker: the pull at the seat exceeds the springs' push,
//! so the seat (the robot's shell against the V-back) is the bottom of a
//! potential well, and the pull falls with the inverse square of the gap, so a
//! robot that drives away is free within millimetres. The pull acts from the
//! nearest point of the striker band (lining the nose, in the bumper shell)
//! towards the magnet, so on a round nose it passes through the chassis centre
//! and holds a yawed robot as firmly as a straight one; it depends
//! on position alone, so it is integrated the same way at any substep rate and
//! keeps no state. Because the striker sits in the bumper shell, the pull relieves
//! the bumper switch rather than pressing it: the shell is pulled forward onto
//! the walls and pins that push it back.
//!
//! What it must not know: the charger, the battery, rapier's solver.
//!
//! Invariants: no contact without compression; a pin's force is never negative
//! (a spring pushes, never pulls); resistance is finite and positive whenever
//! `electrical`; the magnet's pull is `seated_pull_n` at the seated gap, falls
//! monotonically with distance, and is zero from `range_m` on.

use super::detmath as dm;
use rapier3d::prelude::*;

use crate::dock_circuit::{DockContact, DockingPolarity};

use super::config::{DockConfig, MagnetConfig, PadConfig, PinConfig, SoftStopConfig};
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

/// Pins, soft stop and magnet together, with the state the springs' damping
/// needs.
#[derive(Debug, Clone)]
pub struct DockSprings {
    pin_cfg: PinConfig,
    stop_cfg: SoftStopConfig,
    magnet_cfg: MagnetConfig,
    pad_cfg: PadConfig,
    /// Cosine and sine of the striker band's half arc.
    striker_arc: (f32, f32),
    /// Last substep's pin states.
    pub pins: [PinState; 2],
    /// Last substep's soft stop compression, metres.
    pub stop_compression_m: f32,
    /// Last substep's soft stop force, newtons.
    pub stop_force_n: f32,
}

/// Cosine and sine of the striker band's half arc.
fn half_arc_cos_sin(cfg: &MagnetConfig) -> (f32, f32) {
    let a = cfg.striker_half_arc_deg.to_radians();
    (dm::cos(a), dm::sin(a))
}

/// Stiffness multiplier once a pin bottoms out on its housing.
const BOTTOMED_STIFFNESS_GAIN: f32 = 50.0;

impl DockSprings {
    /// Springs at rest for a dock and the robot's nose pads.
    pub fn new(dock_cfg: &DockConfig, pad_cfg: &PadConfig) -> Self {
        Self {
            pin_cfg: dock_cfg.pins.clone(),
            stop_cfg: dock_cfg.soft_stop.clone(),
            magnet_cfg: dock_cfg.magnet.clone(),
            pad_cfg: pad_cfg.clone(),
            striker_arc: half_arc_cos_sin(&dock_cfg.magnet),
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

    /// Measures pin and stop compression and the striker's distance from the
    /// magnet, applies their forces to the chassis, and returns the net force
    /// with which they push the bumper back, newtons (negative when the magnet
    /// pulls the shell forward harder than the springs push it back).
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
        let Some(cylinder) = shell.shape().as_cylinder() else {
            return 0.0;
        };
        let (radius_m, half_height_m) = (cylinder.radius, cylinder.half_height);
        let mut bumper_n = 0.0;
        let mut forces: [(Vector, Vector); 4] = [(Vector::ZERO, Vector::ZERO); 4];

        for (i, mount) in dock.pins.iter().enumerate() {
            let PinMount {
                base,
                axis,
                reach_m,
            } = *mount;
            let prev = self.pins[i];
            let hit = ray_cylinder_m(
                shell_pose.inverse_transform_point(base),
                shell_pose.inverse_transform_vector(axis),
                radius_m,
                half_height_m,
                reach_m,
            );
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

        // Magnet: it pulls the point of the striker band nearest to it, which on
        // a round nose lies towards the magnet, or at the band's nearer end.
        let magnet_local = chassis_pose.inverse_transform_point(dock.magnet);
        let planar_m = magnet_local.x.hypot(magnet_local.y);
        let m = &self.magnet_cfg;
        if m.seated_pull_n > 0.0 && planar_m > 0.0 && planar_m < robot.radius_m + m.range_m {
            let (cos_arc, sin_arc) = self.striker_arc;
            let (mut ux, mut uy) = (magnet_local.x / planar_m, magnet_local.y / planar_m);
            if ux < cos_arc {
                (ux, uy) = (cos_arc, sin_arc.copysign(uy));
            }
            let striker = chassis_pose.transform_point(Vector::new(
                robot.radius_m * ux,
                robot.radius_m * uy,
                self.pad_cfg.centre_height_m - robot.body_height_m,
            ));
            let to_magnet = dock.magnet - striker;
            let distance_m = to_magnet.length();
            let pull_n = magnet_pull_n(&self.magnet_cfg, distance_m);
            if pull_n > 0.0 {
                let force = to_magnet * (pull_n / distance_m);
                forces[3] = (force, striker);
                bumper_n -= force.dot(chassis_pose.rotation * Vector::X);
            }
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
            (Some(Pad::Right), Some(Pad::Left)) => DockingPolarity::Normal,
            (Some(Pad::Left), Some(Pad::Right)) => DockingPolarity::Reversed,
            _ => return None,
        };
        Some(DockContact {
            resistance_ohm: f64::from(plus.resistance_ohm + minus.resistance_ohm),
            polarity,
        })
    }
}

/// The holding magnet's pull on the striker at a magnet–striker distance,
/// newtons: `F_seat·((g/D)² − (g/R)²) / (1 − (g/R)²)`, with `D` no closer than
/// the seated gap `g` (the plates between them keep it there) and zero from the
/// range `R` on; zero for a dock without a magnet.
pub fn magnet_pull_n(cfg: &MagnetConfig, distance_m: f32) -> f32 {
    let (g, r) = (cfg.seated_gap_m, cfg.range_m);
    // NaN distances fall through to no pull as well.
    if cfg.seated_pull_n <= 0.0 || distance_m.is_nan() || distance_m >= r || g >= r {
        return 0.0;
    }
    let d = distance_m.max(g);
    let at_range = (g / r) * (g / r);
    cfg.seated_pull_n * ((g / d) * (g / d) - at_range) / (1.0 - at_range)
}

/// Where a ray from `origin` along the unit vector `dir` first meets a solid
/// cylinder of `radius_m` and `half_height_m` about the local y axis (both given
/// in the cylinder's frame), if within `max_m`; 0 from inside.
fn ray_cylinder_m(
    origin: Vector,
    dir: Vector,
    radius_m: f32,
    half_height_m: f32,
    max_m: f32,
) -> Option<f32> {
    let radial_sq = |p: Vector| p.x * p.x + p.z * p.z;
    let r_sq = radius_m * radius_m;
    if radial_sq(origin) <= r_sq && origin.y.abs() <= half_height_m {
        return Some(0.0);
    }
    let mut best: Option<f32> = None;
    let mut consider = |t: f32| {
        if (0.0..=max_m).contains(&t) && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    // Side: |(o + t·d)_xz|² = r², entering from outside.
    let a = dir.x * dir.x + dir.z * dir.z;
    let c = radial_sq(origin) - r_sq;
    if a > 0.0 && c > 0.0 {
        let b = origin.x * dir.x + origin.z * dir.z;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            if (origin.y + t * dir.y).abs() <= half_height_m {
                consider(t);
            }
        }
    }
    // Caps: the plane y = ±h on the side the origin lies beyond.
    if dir.y != 0.0 && origin.y.abs() > half_height_m {
        let t = (half_height_m.copysign(origin.y) - origin.y) / dir.y;
        if radial_sq(origin + dir * t) <= r_sq {
            consider(t);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_meets_the_cylinder_side_where_the_quadratic_says() {
        // Law: a ray from x = 0.1 towards the axis meets a radius-0.08 side at 0.02.
        let hit = ray_cylinder_m(Vector::new(0.1, 0.0, 0.0), -Vector::X, 0.08, 0.03, 0.05);
        assert!(hit.is_some_and(|t| (t - 0.02).abs() < 1e-6), "{hit:?}");
        // Out of reach, pointing away, or passing above: no hit.
        assert_eq!(
            ray_cylinder_m(Vector::new(0.1, 0.0, 0.0), -Vector::X, 0.08, 0.03, 0.01),
            None
        );
        assert_eq!(
            ray_cylinder_m(Vector::new(0.1, 0.0, 0.0), Vector::X, 0.08, 0.03, 0.05),
            None
        );
        assert_eq!(
            ray_cylinder_m(Vector::new(0.1, 0.04, 0.0), -Vector::X, 0.08, 0.03, 0.05),
            None
        );
        // A slanted ray through the cap, and one starting inside.
        let down = Vector::new(0.0, -1.0, 0.0);
        let hit = ray_cylinder_m(Vector::new(0.01, 0.05, 0.0), down, 0.08, 0.03, 0.05);
        assert!(hit.is_some_and(|t| (t - 0.02).abs() < 1e-6), "{hit:?}");
        assert_eq!(
            ray_cylinder_m(Vector::new(0.07, 0.0, 0.0), -Vector::X, 0.08, 0.03, 0.05),
            Some(0.0)
        );
    }

    #[test]
    fn the_magnet_pulls_its_seated_force_at_the_seat_and_nothing_from_its_range_on() {
        // Law: a holding magnet's pull falls monotonically with the gap (inverse
        // square here), tapered to zero at the range so the force has no step.
        let cfg = MagnetConfig::default();
        let seat = magnet_pull_n(&cfg, cfg.seated_gap_m);
        assert!((seat - cfg.seated_pull_n).abs() < 1e-6, "{seat}");
        assert_eq!(magnet_pull_n(&cfg, 0.5 * cfg.seated_gap_m), seat);
        assert_eq!(magnet_pull_n(&cfg, cfg.range_m), 0.0);
        assert_eq!(magnet_pull_n(&cfg, f32::NAN), 0.0);
        let mut last = seat;
        for i in 1..=100 {
            let d = cfg.seated_gap_m + (cfg.range_m - cfg.seated_gap_m) * i as f32 / 100.0;
            let f = magnet_pull_n(&cfg, d);
            assert!(f <= last && f >= 0.0, "{f} N at {d} m after {last} N");
            last = f;
        }
        let off = MagnetConfig {
            seated_pull_n: 0.0,
            ..cfg
        };
        assert_eq!(magnet_pull_n(&off, off.seated_gap_m), 0.0);
    }
}
