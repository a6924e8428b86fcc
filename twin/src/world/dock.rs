//! The charging dock's mechanics: funnel, chamfers, pocket with V-back, ramp,
//! lure mast and the optional mouth blocker, all as fixed convex colliders.
//!
//! Geometry, in the dock frame (x out of the mouth along the dock axis, y to the
//! dock's left, origin at the docked robot's centre on the room floor):
//! - the V-back: two walls tangent to a centred chassis at `v_back_contact_deg`
//!   either side of the nose; a round chassis pushed into a V is driven to its
//!   bisector, which is what centres the robot on the axis;
//! - parallel pocket walls `throat_width_m` apart up to `pocket_length_m`;
//! - funnel walls opening at `funnel_half_angle_deg` up to `mouth_width_m`, with
//!   outward-flared chamfers at their tips so a grazing robot is deflected rather
//!   than caught on a corner;
//! - a ramp rising `ramp_height_m` into a raised pocket floor;
//! - a mast behind the V apex carrying the LED beacon, the directional beams and
//!   the RF antenna;
//! - the holding magnet on the axis, level with the pads, `seated_gap_m` behind
//!   the nose of a seated robot.
//!
//! The plan of all this is worked out once, in [`DockOutline`]; this module
//! gives it heights and thickness and turns it into colliders.
//!
//! What it must not know: the robot's dynamics, the station's electronics. Pins,
//! the soft stop and the magnet are analytic forces (see `pins.rs`); this module
//! only says where they are.
//!
//! Invariants: all colliders are fixed cuboids or cylinders in [`GROUP_STATIC`];
//! building never panics for a validated config; a centred robot at the dock
//! origin has its nose `seated_gap_m` from the magnet.

use super::detmath as dm;
use rapier3d::prelude::*;

use super::config::{DockConfig, PlanarPose};
use super::dock_outline::{DockOutline, DockWall, PinSeat};
use super::robot::{GROUP_STATIC, floor_groups, upright};

/// A planar rigid transform from the dock frame to the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DockFrame {
    /// Origin in the world, metres.
    pub origin: Vector,
    /// Unit vector of the dock axis (out of the mouth) in the world.
    pub axis: Vector,
    /// Unit vector of the dock's left in the world.
    pub left: Vector,
    /// Yaw of the axis, radians.
    pub yaw_rad: f32,
}

impl DockFrame {
    /// The frame of a dock placed at `pose`.
    pub fn new(pose: &PlanarPose) -> Self {
        let yaw = pose.yaw_deg.to_radians();
        Self {
            origin: Vector::new(pose.x_m, pose.y_m, 0.0),
            axis: Vector::new(dm::cos(yaw), dm::sin(yaw), 0.0),
            left: Vector::new(-dm::sin(yaw), dm::cos(yaw), 0.0),
            yaw_rad: yaw,
        }
    }
    /// A dock-frame point to the world.
    pub fn point(&self, x: f32, y: f32, z: f32) -> Vector {
        self.origin + self.axis * x + self.left * y + Vector::Z * z
    }
    /// A dock-frame direction to the world.
    pub fn dir(&self, x: f32, y: f32, z: f32) -> Vector {
        self.axis * x + self.left * y + Vector::Z * z
    }
    /// A world point in the dock frame.
    pub fn local(&self, p: Vector) -> Vector {
        let d = p - self.origin;
        Vector::new(d.dot(self.axis), d.dot(self.left), d.z)
    }
    /// A pose whose local x is the dock-frame direction at angle `yaw_local_rad`.
    pub fn pose(&self, centre: Vector, yaw_local_rad: f32) -> Pose {
        Pose::from_parts(
            centre,
            Rotation::from_rotation_z(self.yaw_rad + yaw_local_rad),
        )
    }
}

/// One pogo pin's fixed geometry (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinMount {
    /// Where the plunger's stroke begins (inside the housing), metres.
    pub base: Vector,
    /// Unit direction of extension (towards the docked robot's centre).
    pub axis: Vector,
    /// Distance from `base` to the fully extended tip, metres.
    pub reach_m: f32,
}

/// The dock's fixed geometry that other modules need.
#[derive(Debug, Clone)]
pub struct DockGeometry {
    /// The dock frame.
    pub frame: DockFrame,
    /// Positive pin (dock's left) and negative pin (dock's right).
    pub pins: [PinMount; 2],
    /// Soft stop face position along the axis (dock frame x), metres.
    pub stop_face_x_m: f32,
    /// The holding magnet's pole face (world), metres.
    pub magnet: Vector,
    /// LED beacon, beam emitters and RF antenna position (world), metres.
    pub emitter: Vector,
    /// Hum source (transformer) position (world), metres.
    pub hum_source: Vector,
    /// Warmth centre (world), metres.
    pub warm_spot: Vector,
    /// The plan all of the above was placed from.
    pub outline: DockOutline,
    /// Fixed colliders of the dock.
    pub colliders: Vec<ColliderHandle>,
    /// Where the blocker goes when the dock is blocked.
    blocker_pose: Pose,
    blocker_half: Vector,
}

fn static_groups() -> InteractionGroups {
    InteractionGroups::new(GROUP_STATIC, Group::ALL, InteractionTestMode::And)
}

impl DockGeometry {
    /// Builds the dock's colliders from its outline; `robot_radius_m` is the
    /// chassis it is made for.
    #[must_use = "the colliders are in the world, but the pins, magnet and emitters are placed only in the returned geometry"]
    pub fn build(
        cfg: &DockConfig,
        robot_radius_m: f32,
        pad_height_m: f32,
        ground: RigidBodyHandle,
        world: &mut PhysicsWorld,
    ) -> Self {
        let f = DockFrame::new(&cfg.pose);
        let outline = DockOutline::new(cfg, robot_radius_m);
        let t = cfg.wall_thickness_m;
        let hw = cfg.wall_height_m;
        let h_floor = cfg.ramp_height_m;
        let half_throat = 0.5 * cfg.throat_width_m;
        let mut colliders = Vec::new();

        // Each wall is solid on the side opposite its inner normal. Faces end
        // exactly at their corners: extending them would poke a ledge into the
        // pocket at the throat, where the inner surface turns outward.
        for DockWall {
            from: a,
            to: b,
            inner,
        } in outline.walls()
        {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 1.0e-4 {
                continue;
            }
            let mid = (
                0.5 * (a.0 + b.0) - inner.0 * 0.5 * t,
                0.5 * (a.1 + b.1) - inner.1 * 0.5 * t,
            );
            let centre = f.point(mid.0, mid.1, 0.5 * hw);
            let pose = f.pose(centre, dm::atan2(dy, dx));
            colliders.push(
                world.insert_collider(
                    ColliderBuilder::cuboid(0.5 * len, 0.5 * t, 0.5 * hw)
                        .position(pose)
                        .friction(cfg.wall_friction)
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .collision_groups(static_groups()),
                    Some(ground),
                ),
            );
        }

        let back_x = outline.floor_back_x_m;
        // Raised pocket floor and ramp.
        if h_floor > 0.0 {
            let len = cfg.pocket_length_m - back_x;
            let c = f.point(back_x + 0.5 * len, 0.0, 0.5 * h_floor);
            colliders.push(
                world.insert_collider(
                    ColliderBuilder::cuboid(0.5 * len, half_throat + t, 0.5 * h_floor)
                        .position(f.pose(c, 0.0))
                        .friction(0.8)
                        .collision_groups(floor_groups()),
                    Some(ground),
                ),
            );
            let slope = dm::atan(h_floor / cfg.ramp_length_m);
            let th = 0.004;
            let half_len = 0.5 * (cfg.ramp_length_m * cfg.ramp_length_m + h_floor * h_floor).sqrt();
            // Top face centre, then half a thickness down along the face normal.
            let normal = f.dir(dm::sin(slope), 0.0, dm::cos(slope));
            let top = f.point(
                cfg.pocket_length_m + 0.5 * cfg.ramp_length_m,
                0.0,
                0.5 * h_floor,
            );
            let centre = top - normal * (0.5 * th);
            let rot = Rotation::from_rotation_z(f.yaw_rad) * Rotation::from_rotation_y(slope);
            colliders.push(
                world.insert_collider(
                    ColliderBuilder::cuboid(half_len, 0.5 * cfg.mouth_width_m, 0.5 * th)
                        .position(Pose::from_parts(centre, rot))
                        .friction(0.8)
                        .collision_groups(floor_groups()),
                    Some(ground),
                ),
            );
        }

        // Mast behind the apex, a little shorter than the LED it carries so the
        // LED itself is never occluded by its own mast.
        let mast_r = 0.01;
        let mast_x = outline.mast_x_m;
        let mast_h = (cfg.lures.led_height_m - 0.005).max(0.01);
        colliders.push(
            world.insert_collider(
                ColliderBuilder::cylinder(0.5 * mast_h, mast_r)
                    .position(Pose::from_parts(
                        f.point(mast_x, 0.0, 0.5 * mast_h),
                        upright(),
                    ))
                    .collision_groups(static_groups()),
                Some(ground),
            ),
        );

        let z_pin = h_floor + pad_height_m;
        let pin = |seat: &PinSeat| PinMount {
            base: f.point(seat.base.0, seat.base.1, z_pin),
            axis: f.dir(seat.axis.0, seat.axis.1, 0.0),
            reach_m: seat.reach_m,
        };

        let blocker_half = Vector::new(0.03, half_throat + t, 0.05);
        let blocker_pose = f.pose(f.point(cfg.pocket_length_m + 0.06, 0.0, 0.05), 0.0);
        Self {
            frame: f,
            pins: outline.pins.each_ref().map(pin),
            stop_face_x_m: outline.stop_face_x_m,
            magnet: f.point(outline.magnet_x_m, 0.0, z_pin),
            emitter: f.point(mast_x, 0.0, cfg.lures.led_height_m),
            hum_source: f.point(mast_x, 0.0, 0.03),
            warm_spot: f.point(0.0, 0.0, 0.03),
            outline,
            colliders,
            blocker_pose,
            blocker_half,
        }
    }

    /// Inserts the mouth blocker (a caretaker's box across the pocket entrance).
    pub fn insert_blocker(
        &self,
        ground: RigidBodyHandle,
        world: &mut PhysicsWorld,
    ) -> ColliderHandle {
        world.insert_collider(
            ColliderBuilder::cuboid(
                self.blocker_half.x,
                self.blocker_half.y,
                self.blocker_half.z,
            )
            .position(self.blocker_pose)
            .collision_groups(static_groups()),
            Some(ground),
        )
    }
}
