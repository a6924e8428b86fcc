//! `[[perturbations]]`: timed changes to the world during a run.
//!
//! Each entry is a table with `at_s` (seconds of virtual time) and an
//! `action` naming one of [`PerturbationAction`]'s variants in snake case,
//! with that variant's fields beside it:
//!
//! ```toml
//! [[perturbations]]
//! at_s = 300
//! action = "switch_light"
//! id = "lamp"
//! on = false
//!
//! [[perturbations]]
//! at_s = 600
//! action = "set_soc"
//! soc = 0.1
//! robot = "second"          # of a population; default the first robot
//! ```
//!
//! What it must not know: how the loop applies them to the twin.
//!
//! Invariants: a resolved list is sorted by `at_s` (file order among
//! equal times); every time is finite and `>= 0`; every id names a light,
//! an obstacle present at that moment (counting earlier additions and
//! removals), or a sensor channel of the resolved body; poses lie inside
//! the arena; SoC lies in 0..=1. A perturbation after the run's end is
//! allowed (a `--duration` override may cut it off) and never fires.

use emergent_twin::world::{ObstacleConfig, WorldConfig};
use serde::Deserialize;
use toml::de::{DeValue, ValueDeserializer};

use super::document::{Document, Seg};
use super::error::{ScenarioError, list};

/// One timed change.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbation {
    /// When, seconds of virtual time.
    pub at_s: f64,
    /// The robot a robot's perturbation acts on (`move_robot`, `set_soc`,
    /// `mask_channel`), by id; `None` for the first robot, or the world.
    pub robot: Option<String>,
    /// What.
    pub action: PerturbationAction,
}

impl PerturbationAction {
    /// Whether it acts on one robot rather than on the world.
    pub fn acts_on_a_robot(&self) -> bool {
        matches!(
            self,
            Self::MoveRobot { .. } | Self::SetSoc { .. } | Self::MaskChannel { .. }
        )
    }
}

/// What a perturbation does.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "action", rename_all = "snake_case", deny_unknown_fields)]
pub enum PerturbationAction {
    /// Teleports the robot (someone picks it up).
    MoveRobot {
        /// x, metres.
        x_m: f32,
        /// y, metres.
        y_m: f32,
        /// Heading, degrees.
        yaw_deg: f32,
    },
    /// Sets the battery's state of charge.
    SetSoc {
        /// State of charge, 0..1.
        soc: f32,
    },
    /// Blocks (or clears) the dock mouth.
    BlockDock {
        /// Whether the dock is blocked.
        blocked: bool,
    },
    /// Switches an ambient light.
    SwitchLight {
        /// The light's id in `[[world.arena.lights]]`.
        id: String,
        /// On or off.
        on: bool,
    },
    /// Masks (or unmasks) a sensor channel: it reads its mid-range value.
    MaskChannel {
        /// A sensor channel name of the resolved body.
        channel: String,
        /// Masked or not.
        masked: bool,
    },
    /// Adds an obstacle (the twin's own obstacle table, `id` required).
    AddObstacle(ObstacleConfig),
    /// Moves an obstacle.
    MoveObstacle {
        /// The obstacle's id.
        id: String,
        /// x, metres.
        x_m: f32,
        /// y, metres.
        y_m: f32,
        /// Heading, degrees.
        yaw_deg: f32,
    },
    /// Removes an obstacle.
    RemoveObstacle {
        /// The obstacle's id.
        id: String,
    },
    /// Switches the dock's station supply.
    StationPower {
        /// On or off.
        on: bool,
    },
}

/// A run's perturbations in time order, with a cursor past those already
/// applied; a live run adds to it. The lockstep applies from one, the
/// recorded scene follows the layout with another.
#[derive(Clone, Debug, Default)]
pub struct Schedule {
    list: Vec<Perturbation>,
    applied: usize,
}

impl Schedule {
    /// A resolved scenario's perturbations (sorted by `at_s`).
    pub fn new(resolved: &[Perturbation]) -> Self {
        Self {
            list: resolved.to_vec(),
            applied: 0,
        }
    }

    /// The next perturbation due by `sim_s`, taken off the schedule.
    pub fn due(&mut self, sim_s: f64) -> Option<Perturbation> {
        let next = self.list.get(self.applied).filter(|p| p.at_s <= sim_s)?;
        self.applied += 1;
        Some(next.clone())
    }

    /// Adds `p` after every entry due at or before it: where a resolved
    /// scenario would have it, had it been written last in the file.
    pub fn add(&mut self, p: Perturbation) {
        let at = self.list.partition_point(|q| q.at_s <= p.at_s);
        self.list.insert(at.max(self.applied), p);
    }
}

/// Action names, for messages.
const ACTIONS: [&str; 9] = [
    "move_robot",
    "set_soc",
    "block_dock",
    "switch_light",
    "mask_channel",
    "add_obstacle",
    "move_obstacle",
    "remove_obstacle",
    "station_power",
];

fn inside_arena(world: &WorldConfig, x_m: f32, y_m: f32) -> bool {
    let (hx, hy) = (world.arena.size_x_m / 2.0, world.arena.size_y_m / 2.0);
    x_m.is_finite() && y_m.is_finite() && x_m.abs() <= hx && y_m.abs() <= hy
}

/// Reads and checks every `[[perturbations]]` entry.
pub(crate) fn resolve(
    doc: &Document<'_>,
    world: &WorldConfig,
    sensors: &[String],
) -> Result<Vec<Perturbation>, ScenarioError> {
    let base = [Seg::Key("perturbations")];
    let Some(v) = doc.get(&base) else {
        return Ok(Vec::new());
    };
    let DeValue::Array(items) = v.get_ref() else {
        return Err(doc
            .error(&base, "expected an array of tables")
            .with_hint("write each perturbation as a `[[perturbations]]` table"));
    };
    let mut read: Vec<(usize, Perturbation)> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let path = [base[0], Seg::Index(i)];
        let DeValue::Table(t) = item.get_ref() else {
            return Err(doc.error(&path, "expected a table with `at_s` and `action`"));
        };
        let at_path = [base[0], Seg::Index(i), Seg::Key("at_s")];
        let Some(at) = t
            .iter()
            .find(|(k, _)| k.get_ref() == "at_s")
            .map(|(_, v)| v)
        else {
            return Err(doc
                .error(&at_path, "missing")
                .with_hint("give each perturbation its time, e.g. `at_s = 300`"));
        };
        let at_s = f64::deserialize(ValueDeserializer::from(at.clone()))
            .map_err(|e| doc.serde_error(&at_path, e))?;
        if !at_s.is_finite() || at_s < 0.0 {
            return Err(doc
                .error(&at_path, format!("{at_s} must be zero or more seconds"))
                .with_hint("perturbation times are seconds of virtual time from the start"));
        }
        let robot_path = [base[0], Seg::Index(i), Seg::Key("robot")];
        let robot = t
            .iter()
            .find(|(k, _)| k.get_ref() == "robot")
            .map(|(_, v)| {
                String::deserialize(ValueDeserializer::from(v.clone()))
                    .map_err(|e| doc.serde_error(&robot_path, e))
            })
            .transpose()?;
        let mut rest = toml::de::DeTable::new();
        for (k, v) in t
            .iter()
            .filter(|(k, _)| k.get_ref() != "at_s" && k.get_ref() != "robot")
        {
            rest.insert(k.clone(), v.clone());
        }
        let value = toml::Spanned::new(item.span(), DeValue::Table(rest));
        let action =
            PerturbationAction::deserialize(ValueDeserializer::from(value)).map_err(|e| {
                doc.serde_error(&path, e).with_hint(format!(
                    "`action` is one of: {}, each with its own fields",
                    list(&ACTIONS)
                ))
            })?;
        if let Some(id) = &robot {
            if !action.acts_on_a_robot() {
                return Err(doc
                    .error(
                        &robot_path,
                        "names a robot, but this perturbation acts on the world".to_owned(),
                    )
                    .with_hint("only move_robot, set_soc and mask_channel act on one robot"));
            }
            let robots = world.robot_ids();
            if !robots.contains(id) {
                return Err(doc
                    .error(
                        &robot_path,
                        format!("no robot `{id}`; robots: {}", list(&robots)),
                    )
                    .with_hint(
                        "robots are named by [[world.robots]] ids (r1, r2… for world.population)",
                    ));
            }
        }
        read.push((
            i,
            Perturbation {
                at_s,
                robot,
                action,
            },
        ));
    }
    // Stable: equal times keep file order, which is the order they apply in.
    read.sort_by(|a, b| a.1.at_s.total_cmp(&b.1.at_s));

    let lights: Vec<&str> = world.arena.lights.iter().map(|l| l.id.as_str()).collect();
    let mut obstacles: Vec<String> = world.arena.obstacles.iter().map(|o| o.id.clone()).collect();
    for (i, p) in &read {
        let at = |key: &'static str| [base[0], Seg::Index(*i), Seg::Key(key)];
        let known_obstacle = |id: &str, obstacles: &[String], key| {
            if obstacles.iter().any(|o| o == id) {
                Ok(())
            } else {
                Err(doc
                    .error(
                        &at(key),
                        format!(
                            "no obstacle `{id}` at {} s; present then: {}",
                            p.at_s,
                            if obstacles.is_empty() { "none".into() } else { list(obstacles) }
                        ),
                    )
                    .with_hint("name an obstacle from [[world.arena.obstacles]] or an earlier add_obstacle"))
            }
        };
        match &p.action {
            PerturbationAction::MoveRobot { x_m, y_m, yaw_deg } => {
                if !inside_arena(world, *x_m, *y_m) || !yaw_deg.is_finite() {
                    return Err(doc
                        .error(&at("x_m"), format!("({x_m}, {y_m}) is outside the arena"))
                        .with_hint(format!(
                            "the arena spans ±{} m in x and ±{} m in y around the origin",
                            world.arena.size_x_m / 2.0,
                            world.arena.size_y_m / 2.0
                        )));
                }
            }
            PerturbationAction::SetSoc { soc } => {
                if !(0.0..=1.0).contains(soc) {
                    return Err(doc
                        .error(&at("soc"), format!("{soc} is outside 0..=1"))
                        .with_hint("state of charge is a fraction, e.g. soc = 0.2"));
                }
            }
            PerturbationAction::SwitchLight { id, .. } => {
                if !lights.contains(&id.as_str()) {
                    return Err(doc
                        .error(
                            &at("id"),
                            format!("no light `{id}`; valid: {}", list(&lights)),
                        )
                        .with_hint("name a light from [[world.arena.lights]]"));
                }
            }
            PerturbationAction::MaskChannel { channel, .. } => {
                if !sensors.contains(channel) {
                    return Err(doc
                        .error(
                            &at("channel"),
                            format!(
                                "`{channel}` is not a sensor channel of this body; valid: {}",
                                list(sensors)
                            ),
                        )
                        .with_hint("use a name from [body].sensors"));
                }
            }
            PerturbationAction::AddObstacle(o) => {
                o.validate()
                    .map_err(|e| doc.error(&at("id"), format!("invalid obstacle: {e}")))?;
                if obstacles.contains(&o.id) {
                    return Err(doc
                        .error(
                            &at("id"),
                            format!("an obstacle `{}` already exists at {} s", o.id, p.at_s),
                        )
                        .with_hint("give the new obstacle its own id"));
                }
                if !inside_arena(world, o.pose.x_m, o.pose.y_m) {
                    return Err(doc.error(&at("pose"), "the obstacle stands outside the arena"));
                }
                obstacles.push(o.id.clone());
            }
            PerturbationAction::MoveObstacle {
                id,
                x_m,
                y_m,
                yaw_deg,
            } => {
                known_obstacle(id, &obstacles, "id")?;
                if !inside_arena(world, *x_m, *y_m) || !yaw_deg.is_finite() {
                    return Err(
                        doc.error(&at("x_m"), format!("({x_m}, {y_m}) is outside the arena"))
                    );
                }
            }
            PerturbationAction::RemoveObstacle { id } => {
                known_obstacle(id, &obstacles, "id")?;
                obstacles.retain(|o| o != id);
            }
            PerturbationAction::BlockDock { .. } | PerturbationAction::StationPower { .. } => {}
        }
    }
    Ok(read.into_iter().map(|(_, p)| p).collect())
}
