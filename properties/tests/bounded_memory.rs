//! Invariant: memory is bounded. For any sensor stream, the contingency
//! memory never holds more than its capacity, spatial memory never more
//! than its cells, the trace ring never more than its length, and every
//! physiology variable stays in [0, 1].

use emergent_firmware::fixed_point::{ONE, ZERO};
use emergent_firmware::organism::eligibility_traces::TRACE_LEN;
use emergent_firmware::organism::spatial_memory::PLACE_CELLS;
use emergent_properties::{any_frames, frames, organism};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn tables_never_exceed_their_capacity(raw in any_frames(600), seed in any::<u64>()) {
        let mut o = organism::<64>(seed);
        for f in frames(&raw) {
            o.tick(&f);
            let life = o.life();
            prop_assert!(life.memory.occupied() <= 64);
            prop_assert!(life.spatial.occupied() <= PLACE_CELLS);
            prop_assert!(life.traces.len() <= TRACE_LEN);
            for v in life.physiology.values {
                prop_assert!((ZERO..=ONE).contains(&v));
            }
        }
        // A long random stream really does exercise a full table.
        if raw.len() > 400 {
            prop_assert!(o.life().memory.occupied() > 16);
        }
    }
}

#[test]
fn the_organism_state_with_1024_contingencies_fits_48_kib() {
    use std::io::Write;
    let bytes = core::mem::size_of::<emergent_firmware::organism::Organism<16, 5, 1024>>();
    let _ = writeln!(
        std::io::stderr(),
        "organism state (host, S = 16, A = 5, C = 1024): {bytes} bytes"
    );
    assert!(bytes <= 48 * 1024, "{bytes} bytes");
}
