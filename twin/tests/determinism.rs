//! Bit-exact reproducibility of the world.

mod common;

use common::{SUBSTEPS_PER_TICK, drive, world};
use emergent_twin::world::{ObstacleConfig, PlanarPose, World, WorldConfig};

/// A scripted run with sensing every tick and perturbations along the way.
fn run(seed: u64, ticks: u32) -> (Vec<u64>, Vec<Vec<f32>>) {
    let mut w: World = world(WorldConfig::default(), seed);
    let mut hashes = Vec::new();
    let mut frames = Vec::new();
    for tick in 0..ticks {
        let phase = tick as f32 * 0.05;
        drive(&mut w, 0.6 + 0.3 * phase.sin(), 0.6 - 0.3 * phase.cos());
        let _ = w.step(SUBSTEPS_PER_TICK);
        frames.push(w.sense().values.clone());
        if tick == 40 {
            let added = w.add_obstacle(ObstacleConfig {
                id: "dropped".into(),
                pose: PlanarPose::new(0.9, 0.4, 10.0),
                ..ObstacleConfig::default()
            });
            assert!(added.is_ok());
            assert!(w.set_light("lamp", false).is_ok());
        }
        if tick == 80 {
            assert!(w.teleport_robot(PlanarPose::new(0.2, -0.2, 45.0)).is_ok());
            assert!(w.set_soc(0.3).is_ok());
            w.block_dock(true);
        }
        if tick % 10 == 0 {
            hashes.push(w.state_hash());
        }
    }
    (hashes, frames)
}

#[test]
fn the_same_seed_gives_the_same_state_hash_and_readings() {
    // Law: determinism: with enhanced-determinism rapier, seeded named streams and
    // no clock, identical inputs give identical states bit for bit.
    let a = run(42, 150);
    let b = run(42, 150);
    assert_eq!(a.0, b.0, "state hashes diverged");
    let bits = |f: &Vec<Vec<f32>>| f.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.1), bits(&b.1), "readings diverged");
}

#[test]
fn a_different_seed_gives_different_noise_but_the_same_mechanics() {
    // Law: the seed drives only the phenomena's noise streams; the mechanics have
    // no randomness, so poses agree while noisy readings differ.
    let mut a = world(WorldConfig::default(), 1);
    let mut b = world(WorldConfig::default(), 2);
    assert_ne!(a.state_hash(), b.state_hash());
    for w in [&mut a, &mut b] {
        drive(w, 0.5, 0.5);
        let _ = w.step(SUBSTEPS_PER_TICK * 20);
    }
    assert_eq!(a.ground_truth().pose, b.ground_truth().pose);
    let fa = a.sense().values.clone();
    let fb = b.sense().values.clone();
    let differing = fa
        .iter()
        .zip(&fb)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    assert!(
        differing >= fa.len() / 2,
        "only {differing} of {} channels differ",
        fa.len()
    );
    assert_ne!(a.state_hash(), b.state_hash());
}

#[test]
fn the_hash_changes_as_the_world_moves() {
    // Law: the hash covers body poses: a moving robot changes it every step.
    let mut w = world(WorldConfig::default(), 3);
    drive(&mut w, 0.5, 0.5);
    let h0 = w.state_hash();
    let _ = w.step(1);
    let h1 = w.state_hash();
    let _ = w.step(1);
    assert_ne!(h0, h1);
    assert_ne!(h1, w.state_hash());
}
