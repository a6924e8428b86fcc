//! The grid run: one scripted straight approach per grid point, in parallel.
//!
//! What it does: for each speed × yaw × offset, builds the design's world
//! with a seed derived from the design's seed and the point's indices,
//! puts the robot at rest on the approach, drives it straight with
//! [`StraightDriver`] and watches the truth after every substep for
//! continuity with both pins in the force band, held for `hold_s`. A
//! captured robot's motors then stop, and the watch goes on for up to
//! `rest_hold_s`, ending at the first substep out of band.
//!
//! What it must not know: how results are drawn or written.
//!
//! Invariants: results come back in grid order and do not depend on the
//! number of jobs (each approach has its own world and seed, and nothing
//! is shared between them but the work counter).

use core::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};

use emergent_twin::world::scripted::{SUBSTEPS_PER_TICK, StraightDriver, approach_pose};
use emergent_twin::world::{ActuatorCommand, GroundTruth, World, WorldError};
use indicatif::ProgressBar;

use super::design::DockDesign;
use crate::scenario::scenario_stream_seed;

/// Control ticks the robot rests after being placed, so it lands on its
/// wheels before the driver starts.
const SETTLE_TICKS: u32 = 3;

/// One grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Index into `grid.speeds_m_s`.
    pub speed_index: usize,
    /// Index along `grid.yaw_deg`.
    pub yaw_index: u32,
    /// Index along `grid.offset_m`.
    pub offset_index: u32,
    /// Driver speed, m/s.
    pub speed_m_s: f32,
    /// Heading off the dock axis, degrees.
    pub yaw_deg: f32,
    /// Lateral offset at the mouth, metres.
    pub offset_m: f32,
}

/// How an approach ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Continuity with both pins in band, held long enough, in time.
    Captured,
    /// Both pins were in band at some point, but not for long enough.
    Bounced,
    /// The circuit closed, but never with both pins in the force band.
    OutOfBand,
    /// The circuit never closed.
    Missed,
}

impl Outcome {
    /// Every outcome, in legend order.
    pub const ALL: [Outcome; 4] = [
        Outcome::Captured,
        Outcome::Bounced,
        Outcome::OutOfBand,
        Outcome::Missed,
    ];

    /// Its name in CSV rows and legends.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Captured => "captured",
            Outcome::Bounced => "bounced",
            Outcome::OutOfBand => "out_of_band",
            Outcome::Missed => "missed",
        }
    }
}

/// What one approach did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachResult {
    /// The grid point.
    pub approach: Approach,
    /// How it ended.
    pub outcome: Outcome,
    /// When the circuit first closed, seconds after the driver started.
    pub first_contact_s: Option<f32>,
    /// When the hold completed (the capture), seconds after the driver started.
    pub captured_s: Option<f32>,
    /// Longest continuous span with both pins in band, seconds.
    pub longest_hold_s: f32,
    /// Largest pin spring force seen, newtons.
    pub peak_pin_force_n: f32,
    /// Fastest true forward speed: the driver's P controller settles below
    /// its set speed, so this is the speed the approach really had, m/s.
    pub peak_speed_m_s: f32,
    /// After the capture, motors off: how long continuity with both pins in
    /// band lasted, up to `rest_hold_s`, seconds (0 without a capture).
    pub rest_held_s: f32,
    /// Captured, and then in band for the whole `rest_hold_s`.
    pub held: bool,
}

/// Every grid point of `design`, speed-major, then yaw, then offset.
pub fn approaches(design: &DockDesign) -> Vec<Approach> {
    let g = &design.grid;
    let mut out = Vec::with_capacity(g.speeds_m_s.len() * g.cells_per_speed());
    for (speed_index, &speed_m_s) in g.speeds_m_s.iter().enumerate() {
        for yaw_index in 0..g.yaw_deg.count {
            for offset_index in 0..g.offset_m.count {
                out.push(Approach {
                    speed_index,
                    yaw_index,
                    offset_index,
                    speed_m_s,
                    yaw_deg: g.yaw_deg.value(yaw_index),
                    offset_m: g.offset_m.value(offset_index),
                });
            }
        }
    }
    out
}

/// Runs one approach of `design`.
///
/// # Errors
/// The twin refusing the world or a command (a design that passed
/// [`DockDesign::parse`] does not).
pub fn run_approach(design: &DockDesign, a: &Approach) -> Result<ApproachResult, WorldError> {
    let cfg = design.world();
    let start = approach_pose(&cfg, a.offset_m, a.yaw_deg, design.grid.start_back_m);
    let seed = scenario_stream_seed(
        design.seed,
        &format!(
            "dock-envelope/{}/{}/{}",
            a.speed_index, a.yaw_index, a.offset_index
        ),
    );
    let mut world = World::new(cfg, seed)?;
    world.teleport_robot(start)?;
    let _ = world.step(SUBSTEPS_PER_TICK * SETTLE_TICKS);
    let substep_s = world.substep_s();
    let start_s = world.time_s();
    let success = &design.success;
    let hold_substeps = (success.hold_s / substep_s).ceil() as u32;

    let mut first_contact_s = None;
    let mut captured_s = None;
    let mut run_substeps = 0u32;
    let mut longest_substeps = 0u32;
    let mut peak_pin_force_n = 0.0f32;
    let mut peak_speed_m_s = 0.0f32;
    let mut observe = |t: &GroundTruth| {
        let since_s = (t.time_s - start_s) as f32;
        peak_pin_force_n = t
            .pins
            .iter()
            .fold(peak_pin_force_n, |m, p| m.max(p.force_n));
        peak_speed_m_s = peak_speed_m_s.max(t.forward_speed_m_s);
        if t.circuit_closed && first_contact_s.is_none() {
            first_contact_s = Some(since_s);
        }
        let in_band = t.circuit_closed && t.pins.iter().all(|p| success.in_band(p.force_n));
        run_substeps = if in_band { run_substeps + 1 } else { 0 };
        longest_substeps = longest_substeps.max(run_substeps);
        if run_substeps >= hold_substeps {
            captured_s = Some(since_s);
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let driver = StraightDriver {
        speed_m_s: a.speed_m_s,
        max_duty: 1.0,
    };
    driver.drive(&mut world, success.time_limit_s, &mut observe)?;

    // The captured robot rests: does the dock keep it on the pins?
    let mut rest_substeps = 0u32;
    let rest_hold_substeps = (success.rest_hold_s / substep_s).ceil() as u32;
    if captured_s.is_some() {
        world.set_actuators(ActuatorCommand::default())?;
        while rest_substeps < rest_hold_substeps {
            let _ = world.step(1);
            let t = world.ground_truth();
            if !(t.circuit_closed && t.pins.iter().all(|p| success.in_band(p.force_n))) {
                break;
            }
            rest_substeps += 1;
        }
    }

    let outcome = if captured_s.is_some() {
        Outcome::Captured
    } else if longest_substeps > 0 {
        Outcome::Bounced
    } else if first_contact_s.is_some() {
        Outcome::OutOfBand
    } else {
        Outcome::Missed
    };
    Ok(ApproachResult {
        approach: *a,
        outcome,
        first_contact_s,
        captured_s,
        longest_hold_s: longest_substeps as f32 * substep_s,
        peak_pin_force_n,
        peak_speed_m_s,
        rest_held_s: rest_substeps as f32 * substep_s,
        held: captured_s.is_some() && rest_substeps >= rest_hold_substeps,
    })
}

/// Runs every approach of every design on `jobs` threads; one result list
/// per design, each in grid order. `progress` advances once per approach.
///
/// # Errors
/// The first failing approach, in grid order.
pub fn run_grid(
    designs: &[&DockDesign],
    jobs: usize,
    progress: &ProgressBar,
) -> Result<Vec<Vec<ApproachResult>>, WorldError> {
    let work: Vec<(usize, Approach)> = designs
        .iter()
        .enumerate()
        .flat_map(|(d, design)| approaches(design).into_iter().map(move |a| (d, a)))
        .collect();
    let next = AtomicUsize::new(0);
    let worker = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some((d, a)) = work.get(i) else {
                return done;
            };
            done.push((i, run_approach(designs[*d], a)));
            progress.inc(1);
        }
    };
    let mut done: Vec<(usize, Result<ApproachResult, WorldError>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..jobs.clamp(1, work.len().max(1)))
            .map(|_| scope.spawn(worker))
            .collect();
        workers
            .into_iter()
            .flat_map(|w| {
                w.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });
    done.sort_by_key(|(i, _)| *i);
    let mut out: Vec<Vec<ApproachResult>> = designs.iter().map(|_| Vec::new()).collect();
    for ((d, _), (_, result)) in work.iter().zip(done) {
        out[*d].push(result?);
    }
    Ok(out)
}
