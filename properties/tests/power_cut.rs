//! Invariant: a power cut at any point of a snapshot write never loses the
//! previous snapshot. After the cut, boot restores either the previous
//! snapshot or the new one, exactly as each was taken — never a mix, never
//! nothing.
//!
//! Exhaustive at a small capacity (every byte, every operation, clean and
//! torn edges), random offsets at the full shipped capacity.

use emergent_firmware::organism::{DEFAULT_CAPACITY as C, Life, Organism};
use emergent_firmware::snapshot::{Progress, SnapshotLayout, SnapshotWriter, restore_latest};
use emergent_properties::{A, S, config, organism, plausible_frame};
use emergent_twin::flash::{PowerCut, RobotFlash};
use proptest::prelude::*;

/// A flash with snapshot 1 committed and the organism lived on since, so
/// snapshot 2 differs from it.
struct Scene<const C: usize> {
    organism: Organism<S, A, C>,
    flash: RobotFlash,
    writer: SnapshotWriter,
    layout: SnapshotLayout,
    first: Life<S, A, C>,
    second: Life<S, A, C>,
}

fn run_to_end<const C: usize>(
    w: &mut SnapshotWriter,
    o: &Organism<S, A, C>,
    f: &mut RobotFlash,
) -> bool {
    for _ in 0..100_000 {
        match w.step(o, f) {
            Ok(Progress::Committed(_)) => return true,
            Ok(_) => {}
            Err(_) => return false,
        }
    }
    false
}

fn scene<const C: usize>(slot_len: u32) -> Scene<C> {
    let cfg = config(5);
    let mut organism = organism::<C>(5);
    for t in 0..400 {
        organism.tick(&plausible_frame(&cfg, t));
    }
    let layout = SnapshotLayout { base: 0, slot_len };
    let mut flash = RobotFlash::new(2 * slot_len as usize).expect("flash");
    let mut writer = SnapshotWriter::new(layout, None);
    writer.begin();
    assert!(
        run_to_end(&mut writer, &organism, &mut flash),
        "first snapshot commits"
    );
    let first = organism.life().clone();
    for t in 400..600 {
        organism.tick(&plausible_frame(&cfg, t));
    }
    let second = organism.life().clone();
    assert_ne!(first, second);
    Scene {
        organism,
        flash,
        writer,
        layout,
        first,
        second,
    }
}

/// Writes snapshot 2 under `cut`, powers back on, restores, and checks.
fn cut_and_restore<const C: usize>(s: &Scene<C>, cut: PowerCut) -> u32 {
    let mut flash = s.flash.clone();
    let mut writer = s.writer.clone();
    flash.arm_power_cut(cut);
    writer.begin();
    let _ = run_to_end(&mut writer, &s.organism, &mut flash);
    flash.power_on();
    let mut booted = organism::<C>(5);
    let restored =
        restore_latest(&mut booted, &mut flash, &s.layout).expect("a snapshot survives every cut");
    let seq = restored.report.header.sequence;
    match seq {
        1 => assert_eq!(booted.life(), &s.first, "snapshot 1 restores exactly"),
        2 => assert_eq!(booted.life(), &s.second, "snapshot 2 restores exactly"),
        other => panic!("unexpected sequence {other}"),
    }
    seq
}

#[test]
fn a_cut_at_every_byte_and_operation_leaves_a_restorable_snapshot() {
    let s = scene::<64>(8192);
    let mut probe = s.flash.clone();
    let mut w = s.writer.clone();
    let before = probe.counters();
    w.begin();
    assert!(run_to_end(&mut w, &s.organism, &mut probe));
    let bytes = probe.counters().bytes_mutated() - before.bytes_mutated();
    let ops = probe.counters().mutating_ops - before.mutating_ops;
    let mut seen = [0usize; 3];
    for k in 0..=bytes {
        seen[cut_and_restore(&s, PowerCut::after_bytes(k)) as usize] += 1;
        if k % 7 == 0 {
            cut_and_restore(&s, PowerCut::after_bytes(k).torn());
        }
    }
    for op in 0..=ops {
        for after in [0, 1, 2, 3, 5, 28, 255] {
            cut_and_restore(&s, PowerCut::at_operation(op, after));
            cut_and_restore(&s, PowerCut::at_operation(op, after).torn());
        }
    }
    // Both outcomes really occur: old snapshot before the commit, new after.
    assert!(
        seen[1] > 0 && seen[2] > 0,
        "{seen:?} over {bytes} bytes, {ops} operations"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn a_cut_at_a_random_byte_of_a_full_size_snapshot_loses_nothing(fraction in 0.0f64..1.0, torn in any::<bool>()) {
        let s = full_scene();
        let k = (fraction * FULL_BYTES.with(|b| *b) as f64) as u64;
        let cut = if torn { PowerCut::after_bytes(k).torn() } else { PowerCut::after_bytes(k) };
        let seq = cut_and_restore(s, cut);
        prop_assert!(seq == 1 || seq == 2);
    }
}

thread_local! {
    static FULL: &'static Scene<C> = Box::leak(Box::new(scene::<C>(40960)));
    static FULL_BYTES: u64 = {
        let s = full_scene();
        let mut probe = s.flash.clone();
        let mut w = s.writer.clone();
        let before = probe.counters().bytes_mutated();
        w.begin();
        assert!(run_to_end(&mut w, &s.organism, &mut probe));
        probe.counters().bytes_mutated() - before
    };
}

fn full_scene() -> &'static Scene<C> {
    FULL.with(|s| *s)
}
