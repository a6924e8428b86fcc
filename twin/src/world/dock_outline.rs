//! The dock's outline in plan: the one place its geometry is worked out.
//!
//! Everything here is in the dock frame (x out of the mouth along the dock
//! axis, y to the dock's left, origin at the docked robot's centre), in
//! metres, as `(x, y)` pairs:
//! - the V-back: two walls from the apex, tangent to a centred chassis at
//!   `v_back_contact_deg` either side of the nose;
//! - the pocket: parallel side walls `throat_width_m` apart up to the throat
//!   at `pocket_length_m`;
//! - the funnel: walls opening at `funnel_half_angle_deg` from the throat to
//!   the mouth, `mouth_width_m` wide, each with a chamfer flared outward;
//! - the pins, the soft stop, the magnet and the mast along or about the axis;
//! - the docked pose: the robot's centre on the dock origin, facing in.
//!
//! The colliders (`dock.rs`), the validation of the dock's footprint
//! (`config`), the scripted approach (`scripted.rs`) and the rig's map of a
//! run all read this outline, so what is drawn is what the robot hits.
//!
//! What it must not know: physics, heights, the world. It holds no state.
//!
//! Invariants: [`DockOutline::new`] is a pure function of its arguments and
//! never panics (unvalidated input gives non-finite points, not a panic);
//! it uses only [`detmath`](super::detmath), so the outline has the same bits
//! on every host.

use super::config::{DockConfig, PlanarPose};
use super::detmath as dm;

/// A point or direction in the dock frame, metres: `(x, y)`.
pub type DockPoint = (f32, f32);

/// One straight wall face in the dock frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DockWall {
    /// Where the inner face begins.
    pub from: DockPoint,
    /// Where the inner face ends.
    pub to: DockPoint,
    /// Unit normal of the inner face, pointing into the dock; the wall is
    /// solid on the other side.
    pub inner: DockPoint,
}

/// One side's walls, from the back of the pocket out to the chamfer's tip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DockSide {
    /// The V-back wall from the apex.
    pub v_back: DockWall,
    /// The pocket's side wall from the V-back to the throat; none when the
    /// V-back already reaches the throat.
    pub pocket: Option<DockWall>,
    /// The funnel wall from the throat to the mouth.
    pub funnel: DockWall,
    /// The flared chamfer at the mouth.
    pub chamfer: DockWall,
}

impl DockSide {
    /// The walls in order from the back outward.
    pub fn walls(&self) -> impl Iterator<Item = DockWall> + '_ {
        [
            Some(self.v_back),
            self.pocket,
            Some(self.funnel),
            Some(self.chamfer),
        ]
        .into_iter()
        .flatten()
    }
}

/// Where one pogo pin sits, in the dock frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinSeat {
    /// The plunger's tip at the working compression against a centred chassis.
    pub tip: DockPoint,
    /// Unit direction of extension, towards the docked robot's centre.
    pub axis: DockPoint,
    /// Where the plunger's stroke begins (inside the housing).
    pub base: DockPoint,
    /// Distance from `base` to the fully extended tip, metres.
    pub reach_m: f32,
}

/// The dock's plan, worked out once from its configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DockOutline {
    /// The V-back's apex, behind the docked centre on the axis.
    pub apex: DockPoint,
    /// The dock's left side (+y), then its right side (−y).
    pub sides: [DockSide; 2],
    /// Distance along the axis from the throat to the mouth, metres.
    pub funnel_length_m: f32,
    /// Where the mouth is along the axis, metres.
    pub mouth_x_m: f32,
    /// The back edge of the raised pocket floor along the axis, metres.
    pub floor_back_x_m: f32,
    /// The mast carrying the emitters, on the axis behind the apex, metres.
    pub mast_x_m: f32,
    /// The soft stop's face along the axis, metres.
    pub stop_face_x_m: f32,
    /// The holding magnet's pole face along the axis, metres.
    pub magnet_x_m: f32,
    /// Positive pin (dock's left) and negative pin (dock's right).
    pub pins: [PinSeat; 2],
    /// Where the docked robot's centre sits and where it faces, in the world.
    pub docked_pose: PlanarPose,
}

/// Clearance kept behind the apex for the back plate and mast, metres: how far
/// the dock's footprint reaches behind it.
const BACK_CLEARANCE_M: f32 = 0.05;

impl DockOutline {
    /// The outline of `dock` built for a round chassis of `chassis_radius_m`.
    #[must_use]
    pub fn new(dock: &DockConfig, chassis_radius_m: f32) -> Self {
        let r = chassis_radius_m;
        let phi = dock.v_back_contact_deg.to_radians();
        let alpha = dock.funnel_half_angle_deg.to_radians();
        let beta = alpha + dock.chamfer_flare_deg.to_radians();
        let half_throat = 0.5 * dock.throat_width_m;
        let half_mouth = 0.5 * dock.mouth_width_m;
        let pocket = dock.pocket_length_m;
        let apex = (-r / dm::cos(phi), 0.0);
        let funnel_length_m = (half_mouth - half_throat) / dm::tan(alpha);

        let side = |side: f32| {
            let tangent = (-r * dm::cos(phi), side * r * dm::sin(phi));
            let along = (dm::sin(phi), side * dm::cos(phi));
            let s_out = (half_throat - r * dm::sin(phi)) / dm::cos(phi);
            let end = (tangent.0 + along.0 * s_out, tangent.1 + along.1 * s_out);
            let throat = (pocket, side * half_throat);
            let mouth = (throat.0 + funnel_length_m, side * half_mouth);
            let tip = (
                mouth.0 + dm::cos(beta) * dock.chamfer_length_m,
                mouth.1 + side * dm::sin(beta) * dock.chamfer_length_m,
            );
            DockSide {
                v_back: DockWall {
                    from: apex,
                    to: end,
                    inner: (dm::cos(phi), -side * dm::sin(phi)),
                },
                pocket: (end.0 < pocket).then_some(DockWall {
                    from: end,
                    to: throat,
                    inner: (0.0, -side),
                }),
                funnel: DockWall {
                    from: throat,
                    to: mouth,
                    inner: (dm::sin(alpha), -side * dm::cos(alpha)),
                },
                chamfer: DockWall {
                    from: mouth,
                    to: tip,
                    inner: (dm::sin(beta), -side * dm::cos(beta)),
                },
            }
        };

        // Pins point at the docked centre from ±angle off the nose, with a
        // little reach beyond their travel so a seated chassis never bottoms
        // them out.
        let theta = dock.pins.angle_from_axis_deg.to_radians();
        let reach_m = dock.pins.travel_m + 0.004;
        let pin = |side: f32| {
            let surface = (-r * dm::cos(theta), side * r * dm::sin(theta));
            let axis = (dm::cos(theta), -side * dm::sin(theta));
            let compression = dock.pins.nominal_compression_m;
            let tip = (
                surface.0 + axis.0 * compression,
                surface.1 + axis.1 * compression,
            );
            PinSeat {
                tip,
                axis,
                base: (tip.0 - axis.0 * reach_m, tip.1 - axis.1 * reach_m),
                reach_m,
            }
        };

        Self {
            apex,
            sides: [side(1.0), side(-1.0)],
            funnel_length_m,
            mouth_x_m: pocket + funnel_length_m,
            floor_back_x_m: apex.0 - 0.03,
            mast_x_m: apex.0 - 0.02,
            stop_face_x_m: -r + dock.soft_stop.rest_compression_m,
            magnet_x_m: -r - dock.magnet.seated_gap_m,
            pins: [pin(1.0), pin(-1.0)],
            docked_pose: docked_pose(&dock.pose),
        }
    }

    /// Every wall face, the left side's from the back outward, then the right's.
    pub fn walls(&self) -> impl Iterator<Item = DockWall> + '_ {
        self.sides.iter().flat_map(DockSide::walls)
    }

    /// The corners of the rectangle, in the dock frame, that holds the whole
    /// dock: from behind the mast to the chamfers' reach ahead of the mouth,
    /// and as wide as the mouth with its chamfers.
    #[must_use]
    pub fn footprint(&self, dock: &DockConfig) -> [DockPoint; 4] {
        let back = self.apex.0 - BACK_CLEARANCE_M;
        let front = self.mouth_x_m + dock.chamfer_length_m;
        let side = 0.5 * dock.mouth_width_m + dock.chamfer_length_m;
        [(back, side), (back, -side), (front, side), (front, -side)]
    }
}

/// The pose of a robot seated in a dock placed at `dock_pose`: its centre on
/// the dock's origin, facing into the pocket (against the mouth's direction).
#[must_use]
pub fn docked_pose(dock_pose: &PlanarPose) -> PlanarPose {
    PlanarPose::new(dock_pose.x_m, dock_pose.y_m, dock_pose.yaw_deg + 180.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f32 = 0.08;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1.0e-5
    }

    #[test]
    fn the_funnel_spans_from_the_throat_to_the_mouth_at_its_half_angle() {
        let d = DockConfig::default();
        let o = DockOutline::new(&d, R);
        for (s, sign) in o.sides.iter().zip([1.0f32, -1.0]) {
            let f = s.funnel;
            assert!(close(f.from.0, d.pocket_length_m));
            assert!(close(f.from.1, sign * 0.5 * d.throat_width_m));
            assert!(close(f.to.1, sign * 0.5 * d.mouth_width_m));
            let angle = ((f.to.1 - f.from.1).abs() / (f.to.0 - f.from.0)).atan();
            assert!(close(angle.to_degrees(), d.funnel_half_angle_deg));
            assert!(close(f.to.0, o.mouth_x_m));
        }
    }

    #[test]
    fn the_v_back_touches_a_centred_chassis_at_its_contact_angle() {
        let d = DockConfig::default();
        let o = DockOutline::new(&d, R);
        let phi = d.v_back_contact_deg.to_radians();
        for (s, sign) in o.sides.iter().zip([1.0f32, -1.0]) {
            let w = s.v_back;
            assert_eq!(w.from, o.apex);
            // The face's distance from the docked centre is the chassis radius,
            // reached at the contact angle from the nose.
            let dist = -(w.from.0 * w.inner.0 + w.from.1 * w.inner.1);
            assert!(close(dist, R));
            assert!(close(w.inner.0, phi.cos()) && close(w.inner.1, -sign * phi.sin()));
        }
    }

    #[test]
    fn walls_join_end_to_end_on_each_side() {
        let o = DockOutline::new(&DockConfig::default(), R);
        for s in &o.sides {
            let walls: Vec<_> = s.walls().collect();
            for pair in walls.windows(2) {
                assert_eq!(pair[0].to, pair[1].from);
            }
        }
    }

    #[test]
    fn a_v_back_reaching_past_the_throat_leaves_no_pocket_wall() {
        // A small chassis sits deep in the V, so its V-back ends ahead of a
        // zero-length pocket's throat.
        let d = DockConfig {
            pocket_length_m: 0.0,
            ..DockConfig::default()
        };
        let o = DockOutline::new(&d, 0.05);
        assert!(
            o.sides
                .iter()
                .all(|s| s.v_back.to.0 > 0.0 && s.pocket.is_none())
        );
        let o = DockOutline::new(&DockConfig::default(), R);
        assert!(o.sides.iter().all(|s| s.pocket.is_some()));
    }

    #[test]
    fn pins_point_at_the_docked_centre_and_reach_past_their_tips() {
        let d = DockConfig::default();
        let o = DockOutline::new(&d, R);
        for p in &o.pins {
            // The axis is parallel to the tip's direction from the centre.
            let cross = p.tip.0 * p.axis.1 - p.tip.1 * p.axis.0;
            assert!(cross.abs() < 1.0e-6);
            assert!(p.tip.0 * p.axis.0 + p.tip.1 * p.axis.1 < 0.0);
            let gap = ((p.tip.0 - p.base.0).powi(2) + (p.tip.1 - p.base.1).powi(2)).sqrt();
            assert!(close(gap, p.reach_m) && p.reach_m > d.pins.travel_m);
            // Compressed by the working compression against the chassis.
            let from_centre = (p.tip.0.powi(2) + p.tip.1.powi(2)).sqrt();
            assert!(close(from_centre, R - d.pins.nominal_compression_m));
        }
        assert!(close(o.pins[0].tip.1, -o.pins[1].tip.1));
    }

    #[test]
    fn the_docked_robot_faces_into_the_pocket() {
        let pose = PlanarPose::new(-1.2, 0.3, 30.0);
        let d = DockConfig {
            pose,
            ..DockConfig::default()
        };
        let o = DockOutline::new(&d, R);
        assert_eq!(o.docked_pose, PlanarPose::new(-1.2, 0.3, 210.0));
        assert_eq!(o.docked_pose, docked_pose(&pose));
    }

    #[test]
    fn the_footprint_holds_every_wall() {
        let d = DockConfig::default();
        let o = DockOutline::new(&d, R);
        let fp = o.footprint(&d);
        let (min_x, max_x) = (fp[0].0, fp[2].0);
        let max_y = fp[0].1;
        for w in o.walls() {
            for p in [w.from, w.to] {
                assert!(p.0 >= min_x && p.0 <= max_x && p.1.abs() <= max_y, "{p:?}");
            }
        }
        assert!(o.mast_x_m > min_x && o.floor_back_x_m > min_x);
    }

    #[test]
    fn a_nonsense_config_gives_non_finite_points_not_a_panic() {
        let d = DockConfig {
            funnel_half_angle_deg: 0.0,
            ..DockConfig::default()
        };
        let o = DockOutline::new(&d, R);
        assert!(!o.mouth_x_m.is_finite());
    }
}
