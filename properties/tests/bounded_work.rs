//! Invariant: a tick's work is bounded by a constant, not by the size of
//! memory, on any machine and for any input.
//!
//! What is measured, from outside the core: the memory a tick *writes*.
//! The state is compared slot by slot before and after each tick, over
//! hostile frames (extremes, alternation, noise) into a full
//! contingency memory. A tick may write at most one set of the contingency
//! memory (learning stores or strengthens one entry; WAYS bounds a set) and
//! the entries its eligibility traces point at (crediting), and at most a
//! few place cells (the current one and the TD update of the previous
//! one). A core that decayed, pruned or scanned-and-rewrote the whole table
//! each tick, as an eager design would, writes hundreds of slots and fails.
//!
//! What it does not see: reads. How many instructions a tick costs is
//! measured on the real instruction set by `hil/tests/qemu_board.rs`
//! (`benches/baselines/rv32-instructions.toml`, about 17,000 worst-case at
//! full memory against a budget of 100,000); this property is why that
//! figure cannot grow with the inputs: the work it measures touches a
//! bounded part of memory whatever the frames.

use std::sync::OnceLock;

use emergent_firmware::organism::contingency_memory::WAYS;
use emergent_firmware::organism::eligibility_traces::TRACE_LEN;
use emergent_firmware::organism::{DEFAULT_CAPACITY as C, Organism};
use emergent_properties::{A, S, config, frames, hostile_frames, organism, restless_frame};
use proptest::prelude::*;

/// Contingency slots a tick may write: one set, and every traced entry.
const CONTINGENCY_WRITES: usize = WAYS + TRACE_LEN;
/// Place cells a tick may write: the current cell and the previous one.
const PLACE_CELL_WRITES: usize = 2;

/// Restless ticks that fill every entry (the assertion below checks it).
const FILLING_TICKS: u32 = 40_000;

/// An organism whose memory a long restless life has filled, made once.
fn full_organism() -> &'static Organism<S, A, C> {
    static FULL: OnceLock<Box<Organism<S, A, C>>> = OnceLock::new();
    FULL.get_or_init(|| {
        let cfg = config(1);
        let mut o = Box::new(organism::<C>(1));
        for t in 0..FILLING_TICKS {
            o.tick(&restless_frame(&cfg, t));
        }
        o
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn a_tick_writes_a_bounded_part_of_a_full_memory(raw in hostile_frames()) {
        let mut o = Box::new(full_organism().clone());
        prop_assert_eq!(o.life().memory.occupied(), C, "the memory is full");
        let mut before = Box::new(o.life().clone());
        for mut f in frames(&raw) {
            f.tick += FILLING_TICKS;
            o.tick(&f);
            let after = o.life();
            let contingencies = before
                .memory
                .slots()
                .iter()
                .zip(after.memory.slots())
                .filter(|(a, b)| a != b)
                .count();
            let places = before
                .spatial
                .cells
                .iter()
                .zip(&after.spatial.cells)
                .filter(|(a, b)| a != b)
                .count();
            prop_assert!(contingencies <= CONTINGENCY_WRITES, "tick {}: {contingencies} contingencies written", f.tick);
            prop_assert!(places <= PLACE_CELL_WRITES, "tick {}: {places} place cells written", f.tick);
            (*before).clone_from(after);
        }
    }
}
