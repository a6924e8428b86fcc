//! The run in Foxglove's well-known schemas, so its 3D, log and plot panels
//! work with no set-up, in a recording and live alike.
//!
//! - `/scene` (`foxglove.SceneUpdate`): the arena's floor and walls, the
//!   obstacles, the dock's walls and pins, the room's lights (yellow when
//!   on) and the dock's beacon, all in frame `world`; the robot's chassis
//!   and nose in frame `robot`. Sent at the start and again whenever a
//!   perturbation changes the layout (a light switched, an obstacle added,
//!   moved or removed).
//! - `/tf` (`foxglove.FrameTransforms`): `world` → `robot` every tick, from
//!   the twin's ground truth; in a population, also `world` → `robot/<id>`
//!   for each other robot, drawn in grey in its own frame.
//! - `/truth/trail` (`foxglove.SceneUpdate`): the path driven, one line
//!   entity per simulated second (every tick's position in it), so the
//!   trajectory builds up in the 3D view without re-sending it.
//! - `/log` (`foxglove.Log`): every event, as one line of text.
//!
//! What it must not know: the loop, the file or the socket the messages go
//! to. It turns the world's layout, tick records and events into messages.
//!
//! Invariants: every entity's frame is `world`, `robot` or another robot's,
//! and every tick's `/tf` carries `world` to each of them, so each has a
//! transform path to the root; messages are a pure function of the run
//! (virtual time only).

use emergent_twin::world::config::{LightConfig, ObstacleShape, PlanarPose, WorldConfig};
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, LinePrimitive, Log,
    Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
    line_primitive, log,
};

use crate::scenario::perturbation::Schedule;
use crate::scenario::{Perturbation, PerturbationAction};
use crate::signals::{Event, EventKind, TickRecord};

/// The root frame: the arena, x east, y north, z up, origin at its centre.
pub const WORLD_FRAME: &str = "world";
/// The robot's frame: origin at its centre on the floor, x forward.
pub const ROBOT_FRAME: &str = "robot";

/// Builds the well-known messages of one run.
pub struct Scene {
    world: WorldConfig,
    /// What changes the layout, and when.
    schedule: Schedule,
    tick_hz: u32,
    /// This second's positions, for `/truth/trail`.
    trail: Vec<Point3>,
    trail_second: u64,
    /// The other robots of a population, by id, and where they are now.
    others: Vec<(String, PlanarPose)>,
}

impl Scene {
    /// A scene of `world` at the start of a run whose layout `perturbations`
    /// (sorted by time, as a resolved scenario holds them) change.
    pub fn new(world: &WorldConfig, perturbations: &[Perturbation], tick_hz: u32) -> Self {
        Self {
            world: world.clone(),
            schedule: Schedule::new(perturbations),
            tick_hz: tick_hz.max(1),
            trail: Vec::new(),
            trail_second: 0,
            others: Vec::new(),
        }
    }

    /// The same scene with the other robots of a population, `ids`, drawn
    /// beside this one.
    pub fn with_others(mut self, ids: &[String]) -> Self {
        self.others = ids
            .iter()
            .map(|id| (id.clone(), PlanarPose::default()))
            .collect();
        self
    }

    /// Where the other robots are this tick, in [`Scene::with_others`] order.
    pub fn place_others(&mut self, poses: impl IntoIterator<Item = PlanarPose>) {
        for ((_, at), pose) in self.others.iter_mut().zip(poses) {
            *at = pose;
        }
    }

    /// The layout as it stands: the world, its obstacles and lights.
    pub fn layout(&self, tick: u32) -> SceneUpdate {
        let stamp = self.stamp(tick);
        let w = &self.world;
        let mut entities = vec![
            self.arena(stamp),
            self.dock(stamp),
            self.robot(stamp, ROBOT_FRAME, ROBOT),
        ];
        entities.extend(
            self.others
                .iter()
                .map(|(id, _)| self.robot(stamp, &other_frame(id), OTHER)),
        );
        entities.extend(w.arena.obstacles.iter().map(|o| {
            let mut e = entity(stamp, WORLD_FRAME, &format!("obstacle/{}", o.id));
            match o.shape {
                ObstacleShape::Box {
                    size_x_m,
                    size_y_m,
                    height_m,
                } => e.cubes.push(CubePrimitive {
                    pose: Some(planar(&o.pose, height_m / 2.0)),
                    size: Some(vector(size_x_m, size_y_m, height_m)),
                    color: Some(GREY),
                }),
                ObstacleShape::Cylinder { radius_m, height_m } => {
                    e.cylinders.push(CylinderPrimitive {
                        pose: Some(planar(&o.pose, height_m / 2.0)),
                        size: Some(vector(2.0 * radius_m, 2.0 * radius_m, height_m)),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: Some(GREY),
                    });
                }
            }
            e
        }));
        entities.extend(w.arena.lights.iter().map(|l| light(stamp, l)));
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    /// Takes `p`, added during the run, into account like the scenario's own.
    pub fn schedule(&mut self, p: Perturbation) {
        self.schedule.add(p);
    }

    /// The layout again, if a perturbation due by `tick` changed it.
    pub fn changed_layout(&mut self, tick: u32) -> Option<SceneUpdate> {
        let now_s = f64::from(tick) / f64::from(self.tick_hz);
        let mut changed = false;
        while let Some(p) = self.schedule.due(now_s) {
            changed |= apply(&mut self.world, &p.action);
        }
        changed.then(|| self.layout(tick))
    }

    /// `world` → `robot` at this tick, and to each other robot's frame.
    pub fn transforms(&self, r: &TickRecord) -> FrameTransforms {
        let own = PlanarPose {
            x_m: r.truth.x_m,
            y_m: r.truth.y_m,
            yaw_deg: r.truth.yaw_deg,
        };
        let stamp = self.stamp(r.tick);
        let transform = |frame: String, pose: &PlanarPose| {
            let Pose {
                position,
                orientation,
            } = planar(pose, 0.0);
            FrameTransform {
                timestamp: Some(stamp),
                parent_frame_id: WORLD_FRAME.into(),
                child_frame_id: frame,
                translation: position,
                rotation: orientation,
            }
        };
        FrameTransforms {
            transforms: core::iter::once(transform(ROBOT_FRAME.into(), &own))
                .chain(
                    self.others
                        .iter()
                        .map(|(id, pose)| transform(other_frame(id), pose)),
                )
                .collect(),
        }
    }

    /// Adds this tick's position to the trail; once a simulated second is
    /// complete, returns its line (joined to the second before, so the
    /// trail has no gaps).
    pub fn trail(&mut self, r: &TickRecord) -> Option<SceneUpdate> {
        let second = u64::from(r.tick) / u64::from(self.tick_hz);
        let point = Point3 {
            x: f64::from(r.truth.x_m),
            y: f64::from(r.truth.y_m),
            z: 0.005,
        };
        let done = (second != self.trail_second && !self.trail.is_empty()).then(|| {
            let mut e = entity(
                self.stamp(r.tick),
                WORLD_FRAME,
                &format!("trail/{}", self.trail_second),
            );
            let mut points = std::mem::take(&mut self.trail);
            points.push(point);
            e.lines.push(LinePrimitive {
                r#type: line_primitive::Type::LineStrip as i32,
                pose: Some(identity()),
                thickness: 2.0,
                scale_invariant: true,
                points,
                color: Some(TRAIL),
                colors: Vec::new(),
                indices: Vec::new(),
            });
            SceneUpdate {
                deletions: Vec::new(),
                entities: vec![e],
            }
        });
        self.trail_second = second;
        self.trail.push(point);
        done
    }

    /// An event as a log line.
    pub fn log(&self, e: &Event) -> Log {
        let (level, message) = match &e.kind {
            EventKind::Brownout => (log::Level::Warning, "brownout".to_owned()),
            EventKind::Boot { restored } => (
                log::Level::Info,
                format!("boot ({})", if *restored { "restored" } else { "newborn" }),
            ),
            EventKind::Rescue { how } => (log::Level::Warning, format!("rescue: {how}")),
            EventKind::Perturbation { what } => (log::Level::Info, format!("perturbation: {what}")),
            EventKind::DockContact => (log::Level::Info, "dock contact".to_owned()),
            EventKind::DockRelease => (log::Level::Info, "dock release".to_owned()),
            EventKind::Collision => (log::Level::Debug, "collision".to_owned()),
            EventKind::BoardLog(b) => (
                match b.level {
                    crate::signals::BoardLogLevel::Error => log::Level::Error,
                    crate::signals::BoardLogLevel::Warn => log::Level::Warning,
                    crate::signals::BoardLogLevel::Info => log::Level::Info,
                    _ => log::Level::Debug,
                },
                format!("board: {}", b.text),
            ),
        };
        Log {
            timestamp: Some(self.stamp(e.tick)),
            level: level as i32,
            message,
            name: "rig".into(),
            file: String::new(),
            line: 0,
        }
    }

    fn stamp(&self, tick: u32) -> Timestamp {
        let hz = self.tick_hz;
        let nanos = u64::from(tick % hz) * 1_000_000_000 / u64::from(hz);
        Timestamp::new(tick / hz, nanos as u32)
    }

    fn arena(&self, stamp: Timestamp) -> SceneEntity {
        let a = &self.world.arena;
        let (x, y, h, t) = (a.size_x_m, a.size_y_m, a.wall_height_m, 0.02);
        let mut e = entity(stamp, WORLD_FRAME, "arena");
        let cube = |cx: f32, cy: f32, cz: f32, sx: f32, sy: f32, sz: f32, color| CubePrimitive {
            pose: Some(at(cx, cy, cz, 0.0)),
            size: Some(vector(sx, sy, sz)),
            color: Some(color),
        };
        e.cubes.push(cube(0.0, 0.0, -0.005, x, y, 0.01, FLOOR));
        e.cubes
            .push(cube(0.0, (y + t) / 2.0, h / 2.0, x + 2.0 * t, t, h, WALL));
        e.cubes
            .push(cube(0.0, -(y + t) / 2.0, h / 2.0, x + 2.0 * t, t, h, WALL));
        e.cubes
            .push(cube((x + t) / 2.0, 0.0, h / 2.0, t, y, h, WALL));
        e.cubes
            .push(cube(-(x + t) / 2.0, 0.0, h / 2.0, t, y, h, WALL));
        e
    }

    fn dock(&self, stamp: Timestamp) -> SceneEntity {
        let d = &self.world.dock;
        let outline = self.world.dock_outline();
        let mut e = entity(stamp, WORLD_FRAME, "dock");
        let place = |(x, y): (f32, f32)| {
            let (s, c) = d.pose.yaw_deg.to_radians().sin_cos();
            (d.pose.x_m + c * x - s * y, d.pose.y_m + s * x + c * y)
        };
        for w in outline.walls() {
            let (a, b) = (place(w.from), place(w.to));
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let length = dx.hypot(dy);
            if !length.is_finite() || length <= 0.0 {
                continue;
            }
            e.cubes.push(CubePrimitive {
                pose: Some(at(
                    (a.0 + b.0) / 2.0,
                    (a.1 + b.1) / 2.0,
                    d.wall_height_m / 2.0,
                    dy.atan2(dx),
                )),
                size: Some(vector(length, d.wall_thickness_m, d.wall_height_m)),
                color: Some(DOCK),
            });
        }
        for pin in &outline.pins {
            let (x, y) = place(pin.tip);
            e.spheres.push(SpherePrimitive {
                pose: Some(at(x, y, 0.03, 0.0)),
                size: Some(vector(0.012, 0.012, 0.012)),
                color: Some(PIN),
            });
        }
        let (x, y) = place((outline.mast_x_m, 0.0));
        e.spheres.push(SpherePrimitive {
            pose: Some(at(x, y, d.lures.led_height_m, 0.0)),
            size: Some(vector(0.03, 0.03, 0.03)),
            color: Some(BEACON),
        });
        e
    }

    fn robot(&self, stamp: Timestamp, frame: &str, colour: Color) -> SceneEntity {
        let r = &self.world.robot;
        let mut e = entity(stamp, frame, frame);
        let (radius, height) = (r.chassis_radius_m, r.chassis_height_m);
        let bottom = r.ground_clearance_m;
        e.cylinders.push(CylinderPrimitive {
            pose: Some(at(0.0, 0.0, bottom + height / 2.0, 0.0)),
            size: Some(vector(2.0 * radius, 2.0 * radius, height)),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(colour),
        });
        e.cubes.push(CubePrimitive {
            pose: Some(at(radius * 0.7, 0.0, bottom + height + 0.005, 0.0)),
            size: Some(vector(radius * 0.6, 0.02, 0.01)),
            color: Some(NOSE),
        });
        e
    }
}

/// The frame another robot of a population is drawn in.
fn other_frame(id: &str) -> String {
    format!("{ROBOT_FRAME}/{id}")
}

/// Applies a layout change to `world`; whether the layout changed.
fn apply(world: &mut WorldConfig, action: &PerturbationAction) -> bool {
    let obstacles = &mut world.arena.obstacles;
    match action {
        PerturbationAction::SwitchLight { id, on } => {
            for l in world.arena.lights.iter_mut().filter(|l| &l.id == id) {
                l.on = *on;
            }
        }
        PerturbationAction::AddObstacle(o) => obstacles.push(o.clone()),
        PerturbationAction::MoveObstacle {
            id,
            x_m,
            y_m,
            yaw_deg,
        } => {
            for o in obstacles.iter_mut().filter(|o| &o.id == id) {
                o.pose = PlanarPose {
                    x_m: *x_m,
                    y_m: *y_m,
                    yaw_deg: *yaw_deg,
                };
            }
        }
        PerturbationAction::RemoveObstacle { id } => obstacles.retain(|o| &o.id != id),
        _ => return false,
    }
    true
}

fn light(stamp: Timestamp, l: &LightConfig) -> SceneEntity {
    let mut e = entity(stamp, WORLD_FRAME, &format!("light/{}", l.id));
    e.spheres.push(SpherePrimitive {
        pose: Some(at(l.x_m, l.y_m, l.z_m, 0.0)),
        size: Some(vector(0.08, 0.08, 0.08)),
        color: Some(if l.on { LIGHT_ON } else { LIGHT_OFF }),
    });
    e
}

fn entity(stamp: Timestamp, frame: &str, id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: frame.into(),
        id: id.into(),
        frame_locked: true,
        ..SceneEntity::default()
    }
}

fn planar(p: &PlanarPose, z: f32) -> Pose {
    at(p.x_m, p.y_m, z, p.yaw_deg.to_radians())
}

/// A pose at `(x, y, z)` turned `yaw` radians about z.
fn at(x: f32, y: f32, z: f32, yaw: f32) -> Pose {
    let (s, c) = (f64::from(yaw) / 2.0).sin_cos();
    Pose {
        position: Some(vector(x, y, z)),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }),
    }
}

fn identity() -> Pose {
    at(0.0, 0.0, 0.0, 0.0)
}

fn vector(x: f32, y: f32, z: f32) -> Vector3 {
    Vector3 {
        x: f64::from(x),
        y: f64::from(y),
        z: f64::from(z),
    }
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const FLOOR: Color = rgba(0.85, 0.85, 0.82, 1.0);
const WALL: Color = rgba(0.55, 0.55, 0.55, 0.6);
const GREY: Color = rgba(0.45, 0.45, 0.45, 1.0);
const DOCK: Color = rgba(0.0, 0.35, 0.8, 0.9);
const PIN: Color = rgba(0.85, 0.65, 0.1, 1.0);
const BEACON: Color = rgba(1.0, 0.1, 0.1, 1.0);
const ROBOT: Color = rgba(0.2, 0.6, 0.3, 1.0);
const NOSE: Color = rgba(0.95, 0.95, 0.95, 1.0);
const OTHER: Color = rgba(0.5, 0.5, 0.55, 1.0);
const TRAIL: Color = rgba(0.9, 0.3, 0.1, 0.8);
const LIGHT_ON: Color = rgba(1.0, 0.9, 0.3, 1.0);
const LIGHT_OFF: Color = rgba(0.3, 0.3, 0.3, 1.0);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::Truth;

    fn world() -> WorldConfig {
        crate::scenario::Scenario::parse(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../scenarios/first-life.toml"
            ))
            .expect("first-life"),
            "first-life",
        )
        .expect("parses")
        .world
    }

    fn record(tick: u32, x_m: f32) -> TickRecord {
        TickRecord::at(tick, Truth::at(x_m, 0.0, 0.5))
    }

    #[test]
    fn every_entity_hangs_off_a_frame_with_a_transform_to_the_root() {
        let scene = Scene::new(&world(), &[], 20);
        let layout = scene.layout(0);
        let tf = scene.transforms(&record(0, 0.5));
        let reachable = |frame: &str| {
            frame == WORLD_FRAME
                || tf
                    .transforms
                    .iter()
                    .any(|t| t.child_frame_id == frame && t.parent_frame_id == WORLD_FRAME)
        };
        assert!(layout.entities.len() > 4, "{:?}", layout.entities.len());
        for e in &layout.entities {
            assert!(reachable(&e.frame_id), "{} in {}", e.id, e.frame_id);
        }
        let dock = layout
            .entities
            .iter()
            .find(|e| e.id == "dock")
            .expect("dock");
        assert!(dock.cubes.len() >= 6, "walls: {}", dock.cubes.len());
        assert_eq!(dock.spheres.len(), 3, "two pins and the beacon");
    }

    #[test]
    fn the_other_robots_of_a_population_are_drawn_where_they_are() {
        let mut scene = Scene::new(&world(), &[], 20).with_others(&["b".into(), "c".into()]);
        scene.place_others([
            PlanarPose::new(0.5, 0.2, 90.0),
            PlanarPose::new(-0.3, 0.0, 0.0),
        ]);
        let layout = scene.layout(0);
        let tf = scene.transforms(&record(0, 0.1));
        for (id, x) in [("robot/b", 0.5), ("robot/c", -0.3)] {
            let drawn = layout.entities.iter().find(|e| e.id == id).expect(id);
            assert_eq!(drawn.frame_id, id);
            let t = tf
                .transforms
                .iter()
                .find(|t| t.child_frame_id == id)
                .expect("a transform to it");
            assert_eq!(t.parent_frame_id, WORLD_FRAME);
            let at = t.translation.as_ref().expect("translation");
            assert!((at.x - x).abs() < 1e-6, "{id} at {at:?}");
        }
        assert_eq!(tf.transforms.len(), 3);
    }

    #[test]
    fn a_switched_light_changes_the_layout_once_it_is_due() {
        let world = world();
        let lamp = world.arena.lights[0].id.clone();
        let switch = Perturbation {
            robot: None,
            at_s: 2.0,
            action: PerturbationAction::SwitchLight {
                id: lamp.clone(),
                on: false,
            },
        };
        let mut scene = Scene::new(&world, &[switch], 20);
        let colour = |u: &SceneUpdate| {
            u.entities
                .iter()
                .find(|e| e.id == format!("light/{lamp}"))
                .and_then(|e| e.spheres[0].color)
        };
        assert_eq!(colour(&scene.layout(0)), Some(LIGHT_ON));
        assert!(scene.changed_layout(39).is_none(), "not due yet");
        let after = scene.changed_layout(40).expect("due at 2 s");
        assert_eq!(colour(&after), Some(LIGHT_OFF));
        assert!(scene.changed_layout(41).is_none(), "applied once");
    }

    #[test]
    fn the_trail_holds_every_tick_of_each_second_without_gaps() {
        let mut scene = Scene::new(&world(), &[], 4);
        let lines: Vec<SceneUpdate> = (0..9)
            .filter_map(|t| scene.trail(&record(t, t as f32 * 0.1)))
            .collect();
        assert_eq!(lines.len(), 2, "seconds 0 and 1 complete");
        let points = |u: &SceneUpdate| u.entities[0].lines[0].points.clone();
        // Four ticks of the second, then the next second's first point.
        assert_eq!(points(&lines[0]).len(), 5);
        assert_eq!(points(&lines[0])[4], points(&lines[1])[0]);
        assert_eq!(lines[1].entities[0].id, "trail/1");
    }
}
