//! The `[world]` table: the twin's own configuration, read with the twin's
//! serde types, plus the checks a scenario adds on top.
//!
//! What it must not know: how the twin builds bodies from it.
//!
//! Invariants: a resolved world passes [`WorldConfig::validate`], its
//! physics rate equals `run.physics_hz`, the robot starts and the dock
//! stands inside the arena, and obstacle and light ids are unique (the
//! perturbations name them).

use emergent_twin::world::{ConfigError, WorldConfig};

use super::document::{Document, Seg};
use super::error::{ScenarioError, list};
use super::run::RunSpec;

fn world_path(key: &str) -> Vec<Seg<'_>> {
    core::iter::once(Seg::Key("world"))
        .chain(key.split('.').map(Seg::Key))
        .collect()
}

fn inside(world: &WorldConfig, x_m: f32, y_m: f32, margin_m: f32) -> bool {
    let hx = world.arena.size_x_m / 2.0 - margin_m;
    let hy = world.arena.size_y_m / 2.0 - margin_m;
    x_m.abs() <= hx && y_m.abs() <= hy
}

fn unique<'a>(
    doc: &Document<'_>,
    key: &str,
    ids: impl Iterator<Item = &'a str>,
) -> Result<(), ScenarioError> {
    let mut seen: Vec<&str> = Vec::new();
    for (i, id) in ids.enumerate() {
        if seen.contains(&id) {
            let mut path = world_path(key);
            path.push(Seg::Index(i));
            return Err(doc
                .error(
                    &path,
                    format!("id `{id}` is used twice (ids so far: {})", list(&seen)),
                )
                .with_hint("perturbations find lights and obstacles by id: make each unique"));
        }
        seen.push(id);
    }
    Ok(())
}

/// Applies the run's physics rate and checks the world.
pub(crate) fn resolve(
    doc: &Document<'_>,
    mut world: WorldConfig,
    run: &RunSpec,
) -> Result<WorldConfig, ScenarioError> {
    let stated = world_path("physics.physics_hz");
    #[allow(clippy::float_cmp)]
    if doc.has(&stated) && world.physics.physics_hz != run.physics_hz as f32 {
        return Err(doc
            .error(
                &stated,
                format!(
                    "{} disagrees with run.physics_hz = {}",
                    world.physics.physics_hz, run.physics_hz
                ),
            )
            .with_hint("set the physics rate once, as run.physics_hz, and remove this key"));
    }
    world.physics.physics_hz = run.physics_hz as f32;
    let floor = world.physics.fidelity.min_seated_physics_hz();
    if world.physics.physics_hz < floor {
        return Err(doc
            .error(
                &[Seg::Key("run"), Seg::Key("physics_hz")],
                format!(
                    "{} Hz is below {floor} Hz, the lowest rate at which the {:?} model keeps a \
                     seated robot on the pins (below it they leave their working force band within 0.1 s)",
                    run.physics_hz, world.physics.fidelity
                ),
            )
            .with_hint(format!(
                "use run.physics_hz = {floor} or more (a multiple of tick_hz)"
            )));
    }
    if let Err(e) = world.validate() {
        let path = match &e {
            ConfigError::Invalid { key, .. } => world_path(key),
            ConfigError::DuplicateSensor(_) => world_path("sensors.mounts"),
        };
        let message = e.to_string();
        return Err(doc
            .error(&path, message)
            .with_hint("see the twin's WorldConfig docs for each key's physical range")
            .with_source(Box::new(e)));
    }
    unique(
        doc,
        "arena.obstacles",
        world.arena.obstacles.iter().map(|o| o.id.as_str()),
    )?;
    unique(
        doc,
        "arena.lights",
        world.arena.lights.iter().map(|l| l.id.as_str()),
    )?;
    let r = world.robot.chassis_radius_m;
    let start = world.robot.start;
    if !inside(&world, start.x_m, start.y_m, r) {
        return Err(doc
            .error(
                &world_path("robot.start"),
                format!(
                    "({}, {}) is not inside the arena with the robot's radius",
                    start.x_m, start.y_m
                ),
            )
            .with_hint(format!(
                "the arena spans ±{} m in x and ±{} m in y around the origin",
                world.arena.size_x_m / 2.0,
                world.arena.size_y_m / 2.0
            )));
    }
    let dock = world.dock.pose;
    if !inside(&world, dock.x_m, dock.y_m, 0.0) {
        return Err(doc
            .error(
                &world_path("dock.pose"),
                format!("({}, {}) is outside the arena", dock.x_m, dock.y_m),
            )
            .with_hint("place the dock's docked-centre pose inside the room"));
    }
    Ok(world)
}
