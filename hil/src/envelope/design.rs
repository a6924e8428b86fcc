//! Dock design files: the dock, the approach grid and what counts as a
//! capture.
//!
//! ```toml
//! [design]
//! name = "narrow-mouth"      # default: the file stem
//! seed = 1                   # each approach's twin seed derives from it
//!
//! [dock]                     # the twin's DockConfig; defaults for the rest
//! mouth_width_m = 0.30
//!
//! [grid]                     # defaults as shown
//! offset_m = { from = -0.30, to = 0.30, count = 13 }  # lateral offset at the mouth
//! yaw_deg = { from = -60, to = 60, count = 13 }        # heading off the dock axis
//! speeds_m_s = [0.1, 0.2, 0.3]                         # one heat map each
//! start_back_m = 0.3          # start this far before the mouth, along the path
//!
//! [success]
//! time_limit_s = 30.0         # the capture must complete within this
//! hold_s = 0.5                # continuity, driving in, that makes a capture
//! rest_hold_s = 30.0          # continuity after it, motors off, that makes a hold
//! pin_force_min_n = 0.348     # default: the force at the minimum contact compression
//! pin_force_max_n = 0.66      # default: the force at full travel
//! ```
//!
//! What it must not know: how approaches are run or drawn.
//!
//! Invariants: [`DockDesign::parse`] never panics; every refusal is a
//! [`ScenarioError`] naming the file, line, column and key at fault, with a
//! hint; an accepted design builds a valid world and every approach starts
//! inside the arena.

use emergent_twin::world::config::{DockConfig, PhysicsConfig, PinConfig};
use emergent_twin::world::scripted::approach_pose;
use emergent_twin::world::{ConfigError, WorldConfig};
use serde::Deserialize;

use crate::scenario::ScenarioError;
use crate::scenario::document::{Document, Seg};

/// Most cells along one grid axis: past this the maps stop being readable.
pub const MAX_AXIS_COUNT: u32 = 101;
/// Fastest approach the grid accepts, m/s (the motors top out near 0.5).
pub const MAX_SPEED_M_S: f32 = 1.0;
/// Longest time limit per approach, simulated seconds.
pub const MAX_TIME_LIMIT_S: f32 = 600.0;

/// Evenly spaced values from `from` to `to`, both included.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// First value.
    pub from: f32,
    /// Last value.
    pub to: f32,
    /// How many values (1 means `from` alone, and then `to` must equal it).
    pub count: u32,
}

impl Axis {
    /// The values, in order.
    pub fn values(&self) -> Vec<f32> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// The `i`-th value.
    pub fn value(&self, i: u32) -> f32 {
        self.from + self.step() * i as f32
    }

    /// Spacing between neighbouring values (zero with one value).
    pub fn step(&self) -> f32 {
        if self.count > 1 {
            (self.to - self.from) / (self.count - 1) as f32
        } else {
            0.0
        }
    }
}

/// The approaches: every offset × yaw at every speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Where the straight path crosses the mouth, across the dock axis
    /// (positive to the dock's left), metres.
    pub offset_m: Axis,
    /// Heading off the dock axis (positive counter-clockwise), degrees.
    pub yaw_deg: Axis,
    /// Driver speeds, m/s, one heat map each.
    pub speeds_m_s: Vec<f32>,
    /// How far before the mouth each approach starts, along its path, metres.
    pub start_back_m: f32,
}

impl Default for Grid {
    fn default() -> Self {
        Self {
            // The default mouth spans ±0.23 m; ±0.30 m shows where capture ends.
            offset_m: Axis {
                from: -0.30,
                to: 0.30,
                count: 13,
            },
            // The default funnel's walls stand at 30° to its axis and its
            // chamfers flare 30° more; ±60° reaches past both.
            yaw_deg: Axis {
                from: -60.0,
                to: 60.0,
                count: 13,
            },
            speeds_m_s: vec![0.1, 0.2, 0.3],
            start_back_m: 0.3,
        }
    }
}

impl Grid {
    /// Offset × yaw cells of one heat map.
    pub fn cells_per_speed(&self) -> usize {
        self.offset_m.count as usize * self.yaw_deg.count as usize
    }
}

/// What counts as a capture.
///
/// The pin force band: a pin below the force at its minimum contact
/// compression is not a reliable electrical contact (the twin's pins
/// conduct only from that compression on), and a pin past its full travel
/// has bottomed out on its housing, where the load goes into the end stop
/// and the housing rather than the spring. So by default the band is
/// `preload + k·c_min ..= preload + k·travel` of the design's own pins.
///
/// Two criteria: a capture (continuity for `hold_s` while the driver still
/// pushes, complete within `time_limit_s`), and a hold (the captured robot's
/// motors then stop, and continuity lasts `rest_hold_s` more): whether the
/// dock keeps a resting robot on its pins long enough to feed. An approach
/// therefore runs for at most `time_limit_s + rest_hold_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Success {
    /// The capture must complete within this, simulated seconds.
    pub time_limit_s: f32,
    /// Continuity with both pins in band, driving in, that makes a capture, seconds.
    pub hold_s: f32,
    /// Continuity with both pins in band after the capture, motors off, that
    /// makes a hold, seconds.
    pub rest_hold_s: f32,
    /// Lowest spring force of each pin that counts, newtons.
    pub pin_force_min_n: f32,
    /// Highest spring force of each pin that counts, newtons.
    pub pin_force_max_n: f32,
}

impl Success {
    /// The default criteria for a dock with these pins.
    pub fn for_pins(pins: &PinConfig) -> Self {
        Self {
            // Five times a 0.1 m/s robot's straight 0.6 m run: time enough
            // to slide along a funnel wall, not to wander.
            time_limit_s: 30.0,
            hold_s: 0.5,
            // Long enough to see a robot stay that would drift off the pins
            // in seconds; a real feed lasts an hour.
            rest_hold_s: 30.0,
            pin_force_min_n: pins.preload_n
                + pins.stiffness_n_per_m * pins.min_contact_compression_m,
            pin_force_max_n: pins.preload_n + pins.stiffness_n_per_m * pins.travel_m,
        }
    }

    /// Whether a pin's force is in the band.
    pub fn in_band(&self, force_n: f32) -> bool {
        (self.pin_force_min_n..=self.pin_force_max_n).contains(&force_n)
    }
}

/// A checked dock design.
#[derive(Debug, Clone, PartialEq)]
pub struct DockDesign {
    /// `[design].name`, default the file stem; names outputs.
    pub name: String,
    /// Seed each approach's twin seed derives from.
    pub seed: u64,
    /// The dock, in an otherwise default world.
    pub dock: DockConfig,
    /// The twin's integration settings, `[physics]` (the twin's PhysicsConfig):
    /// a design is checked at the fidelity the lives run at.
    pub physics: PhysicsConfig,
    /// The approaches.
    pub grid: Grid,
    /// What counts as a capture.
    pub success: Success,
    /// Where it came from, for messages.
    pub origin: String,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    #[serde(default)]
    design: RawMeta,
    #[serde(default)]
    dock: DockConfig,
    #[serde(default)]
    physics: PhysicsConfig,
    #[serde(default)]
    grid: RawGrid,
    #[serde(default)]
    success: RawSuccess,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMeta {
    name: Option<String>,
    seed: Option<u64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    offset_m: Option<Axis>,
    yaw_deg: Option<Axis>,
    speeds_m_s: Option<Vec<f32>>,
    start_back_m: Option<f32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuccess {
    time_limit_s: Option<f32>,
    hold_s: Option<f32>,
    rest_hold_s: Option<f32>,
    pin_force_min_n: Option<f32>,
    pin_force_max_n: Option<f32>,
}

const GRID_HINT: &str = "write an axis as { from = -0.3, to = 0.3, count = 13 }";

/// The world every approach runs in: the default room without its
/// obstacles (the envelope is the dock's alone), with this dock and physics.
pub fn world_for(dock: &DockConfig, physics: &PhysicsConfig) -> WorldConfig {
    let mut world = WorldConfig::default();
    world.arena.obstacles.clear();
    world.dock = dock.clone();
    world.physics = physics.clone();
    world
}

fn path(key: &str) -> Vec<Seg<'_>> {
    key.split('.').map(Seg::Key).collect()
}

fn check_name(doc: &Document<'_>, name: &str) -> Result<(), ScenarioError> {
    let usable = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !name.starts_with('.');
    if usable {
        Ok(())
    } else {
        Err(doc
            .error(
                &path("design.name"),
                format!("{name:?} is not a usable name"),
            )
            .with_hint(
                "the name is part of file names and CSV rows: use letters, digits, `-`, `_`, `.`",
            ))
    }
}

fn check_axis(doc: &Document<'_>, key: &str, axis: &Axis) -> Result<(), ScenarioError> {
    let fail = |message: String| Err(doc.error(&path(key), message).with_hint(GRID_HINT));
    if !(axis.from.is_finite() && axis.to.is_finite()) {
        return fail("from and to must be finite".into());
    }
    if !(1..=MAX_AXIS_COUNT).contains(&axis.count) {
        return fail(format!(
            "count {} is not between 1 and {MAX_AXIS_COUNT}",
            axis.count
        ));
    }
    if axis.count == 1 && axis.from != axis.to {
        return fail("with count = 1, from and to must be equal".into());
    }
    if axis.count > 1 && axis.from >= axis.to {
        return fail(format!(
            "from ({}) must be below to ({})",
            axis.from, axis.to
        ));
    }
    Ok(())
}

fn resolve_grid(doc: &Document<'_>, raw: RawGrid) -> Result<Grid, ScenarioError> {
    let default = Grid::default();
    let grid = Grid {
        offset_m: raw.offset_m.unwrap_or(default.offset_m),
        yaw_deg: raw.yaw_deg.unwrap_or(default.yaw_deg),
        speeds_m_s: raw.speeds_m_s.unwrap_or(default.speeds_m_s),
        start_back_m: raw.start_back_m.unwrap_or(default.start_back_m),
    };
    check_axis(doc, "grid.offset_m", &grid.offset_m)?;
    check_axis(doc, "grid.yaw_deg", &grid.yaw_deg)?;
    if grid.yaw_deg.from < -90.0 || grid.yaw_deg.to > 90.0 {
        return Err(doc
            .error(
                &path("grid.yaw_deg"),
                "headings must stay within ±90° of the dock axis",
            )
            .with_hint("beyond 90° the robot drives away from the dock"));
    }
    let speeds = path("grid.speeds_m_s");
    if grid.speeds_m_s.is_empty() {
        return Err(doc
            .error(&speeds, "needs at least one speed")
            .with_hint("e.g. speeds_m_s = [0.1, 0.2, 0.3]"));
    }
    for (i, &v) in grid.speeds_m_s.iter().enumerate() {
        let mut at = speeds.clone();
        at.push(Seg::Index(i));
        if !(v.is_finite() && v > 0.0 && v <= MAX_SPEED_M_S) {
            return Err(doc
                .error(
                    &at,
                    format!("{v} m/s is not above 0 and at most {MAX_SPEED_M_S}"),
                )
                .with_hint("the driver drives forward only, at walking-pace speeds"));
        }
        if grid.speeds_m_s[..i].contains(&v) {
            return Err(doc
                .error(&at, format!("{v} m/s is listed twice"))
                .with_hint("each speed gets one heat map: list each once"));
        }
    }
    let back = grid.start_back_m;
    if !(back.is_finite() && (0.0..=2.0).contains(&back)) {
        return Err(doc
            .error(
                &path("grid.start_back_m"),
                format!("{back} m is not between 0 and 2"),
            )
            .with_hint("start the robot a little before the mouth, e.g. 0.3"));
    }
    Ok(grid)
}

fn resolve_success(
    doc: &Document<'_>,
    raw: RawSuccess,
    pins: &PinConfig,
) -> Result<Success, ScenarioError> {
    let default = Success::for_pins(pins);
    let s = Success {
        time_limit_s: raw.time_limit_s.unwrap_or(default.time_limit_s),
        hold_s: raw.hold_s.unwrap_or(default.hold_s),
        rest_hold_s: raw.rest_hold_s.unwrap_or(default.rest_hold_s),
        pin_force_min_n: raw.pin_force_min_n.unwrap_or(default.pin_force_min_n),
        pin_force_max_n: raw.pin_force_max_n.unwrap_or(default.pin_force_max_n),
    };
    if !(s.time_limit_s.is_finite() && s.time_limit_s > 0.0 && s.time_limit_s <= MAX_TIME_LIMIT_S) {
        return Err(doc
            .error(
                &path("success.time_limit_s"),
                format!(
                    "{} s is not above 0 and at most {MAX_TIME_LIMIT_S}",
                    s.time_limit_s
                ),
            )
            .with_hint("a straight approach takes seconds: e.g. 12"));
    }
    if !(s.hold_s.is_finite() && s.hold_s > 0.0 && s.hold_s < s.time_limit_s) {
        return Err(doc
            .error(
                &path("success.hold_s"),
                format!(
                    "{} s is not above 0 and below the time limit ({} s)",
                    s.hold_s, s.time_limit_s
                ),
            )
            .with_hint("the issue's criterion is 0.5 s of continuity"));
    }
    if !(s.rest_hold_s.is_finite() && s.rest_hold_s > 0.0 && s.rest_hold_s <= MAX_TIME_LIMIT_S) {
        return Err(doc
            .error(
                &path("success.rest_hold_s"),
                format!(
                    "{} s is not above 0 and at most {MAX_TIME_LIMIT_S}",
                    s.rest_hold_s
                ),
            )
            .with_hint(
                "how long a captured robot must stay on the pins with its motors off: e.g. 30",
            ));
    }
    if !(s.pin_force_min_n.is_finite() && s.pin_force_min_n >= 0.0) {
        return Err(doc
            .error(
                &path("success.pin_force_min_n"),
                format!("{} N is not a force, zero or more", s.pin_force_min_n),
            )
            .with_hint("leave it out for the force at the pins' minimum contact compression"));
    }
    if !(s.pin_force_max_n.is_finite() && s.pin_force_max_n > s.pin_force_min_n) {
        return Err(doc
            .error(
                &path("success.pin_force_max_n"),
                format!(
                    "{} N is not above pin_force_min_n ({} N)",
                    s.pin_force_max_n, s.pin_force_min_n
                ),
            )
            .with_hint("leave it out for the force at the pins' full travel"));
    }
    Ok(s)
}

/// Refuses a dock the twin cannot build, naming the dock key.
fn check_world(doc: &Document<'_>, world: &WorldConfig) -> Result<(), ScenarioError> {
    world.validate().map_err(|e| {
        let at = match &e {
            ConfigError::Invalid { key, .. } => path(key),
            ConfigError::DuplicateSensor(_) => path("dock"),
        };
        doc.error(&at, e.to_string())
            .with_hint("see the twin's DockConfig docs for each key's physical range")
            .with_source(Box::new(e))
    })
}

/// Refuses a grid whose starts leave the room: its corners are its extremes.
fn check_starts(doc: &Document<'_>, world: &WorldConfig, grid: &Grid) -> Result<(), ScenarioError> {
    let margin_m = world.robot.chassis_radius_m;
    let half_x = 0.5 * world.arena.size_x_m - margin_m;
    let half_y = 0.5 * world.arena.size_y_m - margin_m;
    let o = &grid.offset_m;
    let y = &grid.yaw_deg;
    for offset_m in [o.from, o.to] {
        for yaw_deg in [y.from, y.to] {
            let p = approach_pose(world, offset_m, yaw_deg, grid.start_back_m);
            if p.x_m.abs() > half_x || p.y_m.abs() > half_y {
                return Err(doc
                    .error(
                        &path("grid"),
                        format!(
                            "the approach at offset {offset_m} m, yaw {yaw_deg}° starts at ({:.2}, {:.2}) m, outside the {} × {} m room",
                            p.x_m, p.y_m, world.arena.size_x_m, world.arena.size_y_m
                        ),
                    )
                    .with_hint("shrink grid.offset_m, grid.yaw_deg or grid.start_back_m, or move dock.pose"));
            }
        }
    }
    Ok(())
}

impl DockDesign {
    /// Checks a design given as text; `origin` names it in messages (a file
    /// name; its stem is the default name).
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] naming the first value at fault.
    pub fn parse(text: &str, origin: &str) -> Result<DockDesign, ScenarioError> {
        let doc = Document::parse(text, origin)?;
        let raw = RawDesign::deserialize(toml::de::Deserializer::from(doc.root.clone()))
            .map_err(|e| {
                let hint = if e.message().contains("unknown field") {
                    "a dock design has [design] name and seed, [dock] (the twin's DockConfig), [physics], [grid] and [success]; check the spelling against the valid names listed"
                } else {
                    "write the value as the type named (numbers unquoted, names in quotes)"
                };
                doc.serde_error(&[], e).with_hint(hint)
            })?;
        let name = raw.design.name.clone().unwrap_or_else(|| {
            std::path::Path::new(origin)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("dock")
                .to_owned()
        });
        check_name(&doc, &name)?;
        let world = world_for(&raw.dock, &raw.physics);
        check_world(&doc, &world)?;
        let grid = resolve_grid(&doc, raw.grid)?;
        check_starts(&doc, &world, &grid)?;
        let success = resolve_success(&doc, raw.success, &raw.dock.pins)?;
        Ok(DockDesign {
            name,
            seed: raw.design.seed.unwrap_or(1),
            dock: raw.dock,
            physics: raw.physics,
            grid,
            success,
            origin: origin.to_owned(),
        })
    }

    /// The world this design's approaches run in.
    pub fn world(&self) -> WorldConfig {
        world_for(&self.dock, &self.physics)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(text: &str) -> ScenarioError {
        match DockDesign::parse(text, "d.toml") {
            Ok(d) => panic!("accepted: {d:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn an_empty_file_is_the_default_dock_on_the_default_grid() {
        let d = DockDesign::parse("", "docks/plain.toml").expect("valid");
        assert_eq!(d.name, "plain");
        assert_eq!(d.dock, DockConfig::default());
        assert_eq!(d.grid, Grid::default());
        let pins = PinConfig::default();
        assert!((d.success.pin_force_min_n - 0.348).abs() < 1e-6);
        assert!((d.success.pin_force_max_n - 0.66).abs() < 1e-6);
        assert_eq!((d.success.hold_s, d.success.rest_hold_s), (0.5, 30.0));
        assert!(
            d.success
                .in_band(pins.preload_n + pins.stiffness_n_per_m * pins.nominal_compression_m)
        );
        assert_eq!(d.grid.offset_m.values().len(), 13);
        assert!((d.grid.offset_m.value(12) - 0.30).abs() < 1e-6);
    }

    #[test]
    fn a_misspelt_dock_key_names_itself_and_its_line() {
        let e = refusal("[design]\nseed = 3\n[dock]\nmouth_widht_m = 0.3\n");
        assert_eq!(e.key(), Some("dock.mouth_widht_m"), "{e}");
        assert!(e.to_string().starts_with("d.toml:4:"), "{e}");
        assert!(
            e.to_string().contains("mouth_width_m"),
            "lists valid names: {e}"
        );
        assert!(e.hint().is_some());
    }

    #[test]
    fn an_unknown_table_is_refused_naming_it() {
        let e = refusal("[grids]\ncount = 3\n");
        assert!(e.to_string().contains("grids"), "{e}");
    }

    #[test]
    fn a_misspelt_grid_key_names_itself() {
        let e = refusal("[grid]\noffset_m = { from = -0.1, to = 0.1, cuont = 3 }\n");
        assert!(e.to_string().contains("cuont"), "{e}");
        assert!(
            e.key().is_some_and(|k| k.starts_with("grid.offset_m")),
            "{e}"
        );
    }

    #[test]
    fn a_value_of_the_wrong_type_names_its_key() {
        let e = refusal("[success]\nhold_s = \"half a second\"\n");
        assert_eq!(e.key(), Some("success.hold_s"), "{e}");
    }

    #[test]
    fn values_out_of_range_name_their_key() {
        for (text, key) in [
            ("[dock]\nmouth_width_m = -1\n", "dock.mouth_width_m"),
            ("[dock.pins]\ntravel_m = 0\n", "dock.pins.travel_m"),
            (
                "[grid]\noffset_m = { from = 0.1, to = -0.1, count = 3 }\n",
                "grid.offset_m",
            ),
            (
                "[grid]\nyaw_deg = { from = -10, to = 10, count = 0 }\n",
                "grid.yaw_deg",
            ),
            (
                "[grid]\nyaw_deg = { from = -100, to = 10, count = 3 }\n",
                "grid.yaw_deg",
            ),
            ("[grid]\nspeeds_m_s = []\n", "grid.speeds_m_s"),
            ("[grid]\nspeeds_m_s = [0.1, -0.2]\n", "grid.speeds_m_s[1]"),
            ("[grid]\nspeeds_m_s = [0.2, 0.2]\n", "grid.speeds_m_s[1]"),
            ("[grid]\nstart_back_m = 1.9\n", "grid"),
            ("[success]\nhold_s = 40\n", "success.hold_s"),
            ("[success]\ntime_limit_s = nan\n", "success.time_limit_s"),
            ("[success]\nrest_hold_s = 0\n", "success.rest_hold_s"),
            (
                "[success]\npin_force_max_n = 0.01\n",
                "success.pin_force_max_n",
            ),
            ("[design]\nname = \"a/b\"\n", "design.name"),
        ] {
            let e = refusal(text);
            assert_eq!(e.key(), Some(key), "{text}: {e}");
            assert!(e.hint().is_some(), "{text}: no hint");
            assert!(
                e.location().and_then(|l| l.line_col).is_some(),
                "{text}: {e}"
            );
        }
    }

    #[test]
    fn a_syntax_error_names_its_line() {
        let e = refusal("[dock]\nmouth_width_m = = 1\n");
        assert!(e.to_string().starts_with("d.toml:2:"), "{e}");
    }

    #[test]
    fn garbage_is_refused_not_panicked_on() {
        for text in [
            "\u{0}",
            "dock = 3\n",
            "[grid]\noffset_m = 3\n",
            "design = []",
        ] {
            assert!(DockDesign::parse(text, "g.toml").is_err(), "{text:?}");
        }
    }
}
