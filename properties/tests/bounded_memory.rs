//! Invariant: memory is bounded and its policy holds, as a bug would break it.
//! - The contingency memory fills to its capacity (every set is used) and
//!   never beyond it.
//! - A new key in a full set evicts that set's weakest entry, the oldest
//!   among equally weak ones, and no stronger entry.
//! - Strength stays in [0, 1] and the drive record in [−1, 1] under any
//!   sequence of observations, credits (with any weight, target and rate)
//!   and ages.
//! - After a million ticks the organism's tables, traces and life-state
//!   blob are still within their bounds.

use emergent_firmware::fixed_point::{Fx, ONE, ZERO};
use emergent_firmware::life_state;
use emergent_firmware::organism::contingency_memory::{
    ContingencyKey, ContingencyMemory, DecayTable, WAYS,
};
use emergent_firmware::organism::eligibility_traces::TRACE_LEN;
use emergent_firmware::organism::spatial_memory::PLACE_CELLS;
use emergent_firmware::organism::{DEFAULT_CAPACITY, Organism};
use emergent_properties::{A, S, any_frames, config, frames, organism, restless_frame};
use proptest::prelude::*;

/// The design's learning rate and decay per tick.
fn learn() -> Fx {
    Fx::from_num(0.1)
}

fn decay() -> DecayTable {
    DecayTable::new(Fx::from_num(0.005), 4)
}

fn key(context: u16, action: u16, sensor: u32) -> ContingencyKey {
    ContingencyKey {
        action,
        context,
        sensor,
    }
}

/// One operation on a memory.
#[derive(Clone, Debug)]
enum Op {
    Observe {
        context: u16,
        action: u16,
        sensor: u32,
    },
    Credit {
        slot: u16,
        weight: i32,
        target: i32,
        rate: i32,
    },
    Age {
        ticks: u32,
    },
}

fn any_op() -> impl Strategy<Value = Op> {
    // Few contexts and sensors, so keys meet again and sets fill up.
    prop_oneof![
        4 => (0u16..12, 0u16..9, 0u32..6).prop_map(|(context, action, sensor)| Op::Observe { context, action, sensor }),
        // Trace weights and rates in 0..1 as the core gives them; targets
        // anywhere (the memory clamps them); slots past the end too.
        2 => (0u16..80, 0..=ONE.to_bits(), any::<i32>(), 0..=ONE.to_bits()).prop_map(|(slot, weight, target, rate)| Op::Credit { slot, weight, target, rate }),
        1 => (0u32..20_000).prop_map(|ticks| Op::Age { ticks }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn strength_and_credit_stay_in_their_ranges_under_any_operations(
        ops in prop::collection::vec(any_op(), 1..600),
    ) {
        let decay = decay();
        let mut memory = ContingencyMemory::<64>::new();
        let mut now = 0u32;
        for op in &ops {
            match *op {
                Op::Observe { context, action, sensor } => {
                    let seen = memory.observe(key(context, action, sensor), 1, now, learn(), &decay, false);
                    prop_assert!((ZERO..=ONE).contains(&seen.novelty), "novelty {}", seen.novelty);
                    prop_assert!(seen.slot.is_some(), "an unfrozen memory always stores");
                    now = now.wrapping_add(1);
                }
                Op::Credit { slot, weight, target, rate } => {
                    let held = memory.slots().get(usize::from(slot)).map(|e| e.key).unwrap_or_default();
                    memory.credit(slot, held, Fx::from_bits(weight), Fx::from_bits(target), Fx::from_bits(rate));
                }
                Op::Age { ticks } => now = now.wrapping_add(ticks),
            }
            for (i, e) in memory.slots().iter().enumerate() {
                let s = Fx::from_bits(i32::from(memory.strength_at(i, now, &decay)));
                prop_assert!((ZERO..=ONE).contains(&s), "slot {i}: strength {s}");
                prop_assert!((-ONE..=ONE).contains(&e.credit()), "slot {i}: credit {}", e.credit());
            }
            prop_assert!(memory.occupied() <= memory.capacity());
        }
    }

    #[test]
    fn a_new_key_in_a_full_set_evicts_its_weakest_oldest_entry_only(
        // How often each of the set's WAYS keys is seen, and when.
        visits in prop::collection::vec(1u32..6, WAYS),
        // Short enough that no entry decays to nothing (a decayed entry is
        // a free slot, and rightly the first to go).
        gaps in prop::collection::vec(0u32..50, WAYS),
        context in any::<u16>(),
    ) {
        let decay = decay();
        let mut memory = ContingencyMemory::<64>::new();
        let mut now = 0u32;
        for (way, (n, gap)) in visits.iter().zip(&gaps).enumerate() {
            now += gap;
            for _ in 0..*n {
                memory.observe(key(context, way as u16, 0), 1, now, learn(), &decay, false);
                now += 1;
            }
        }
        // The set is the slots holding this context: exactly WAYS of them.
        let set: Vec<usize> = (0..memory.capacity())
            .filter(|i| memory.slots()[*i].strength > 0 && memory.slots()[*i].key.context == context)
            .collect();
        prop_assert_eq!(set.len(), WAYS);
        now += 50;
        let before: Vec<(usize, u16, u32)> = set
            .iter()
            .map(|i| (*i, memory.strength_at(*i, now, &decay), memory.slots()[*i].touched))
            .collect();
        let weakest = before
            .iter()
            .min_by_key(|(_, s, touched)| (*s, *touched))
            .map(|(i, _, _)| *i);
        let newcomer = key(context, 999, 7);
        let seen = memory.observe(newcomer, 1, now, learn(), &decay, false);
        prop_assert_eq!(seen.slot.map(usize::from), weakest);
        for (i, s, _) in &before {
            if Some(*i) != weakest {
                prop_assert!(memory.slots()[*i].key != newcomer);
                prop_assert_eq!(memory.strength_at(*i, now, &decay), *s, "slot {} changed", i);
            }
        }
    }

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
    }
}

#[test]
fn the_contingency_memory_fills_to_capacity_across_every_set() {
    let decay = decay();
    let mut memory = ContingencyMemory::<256>::new();
    // Far more distinct keys than slots, spread over many contexts.
    for n in 0..4096u32 {
        memory.observe(
            key((n % 97) as u16, (n / 97) as u16, n),
            1,
            n,
            learn(),
            &decay,
            false,
        );
    }
    assert_eq!(memory.occupied(), memory.capacity());
}

#[test]
fn a_living_organism_fills_its_whole_memory() {
    let cfg = config(5);
    let mut o = organism::<64>(5);
    for t in 0..20_000 {
        o.tick(&restless_frame(&cfg, t));
    }
    assert_eq!(o.life().memory.occupied(), 64);
}

#[test]
fn nothing_grows_over_a_million_ticks() {
    let cfg = config(9);
    let mut o = Box::new(organism::<64>(9));
    let mut blob = vec![0u8; life_state::max_blob_len(S, A, 64)];
    let mut longest = 0;
    for t in 0..1_000_000u32 {
        o.tick(&restless_frame(&cfg, t));
        if t % 100_000 == 99_999 {
            let life = o.life();
            assert!(life.memory.occupied() <= 64, "tick {t}");
            assert!(life.spatial.occupied() <= PLACE_CELLS, "tick {t}");
            assert!(life.traces.len() <= TRACE_LEN, "tick {t}");
            // The whole life still encodes into the blob its bounds give.
            let n = life_state::encode(&*o, 0, &mut blob).expect("the life fits its blob");
            longest = longest.max(n);
        }
    }
    assert_eq!(o.age(), 1_000_000);
    assert!(longest <= life_state::max_blob_len(S, A, 64));
}

#[test]
fn the_organism_state_at_the_shipped_capacity_fits_32_kib() {
    use std::io::Write;
    let bytes = core::mem::size_of::<Organism<S, A, DEFAULT_CAPACITY>>();
    let _ = writeln!(
        std::io::stderr(),
        "organism state (host, S = {S}, A = {A}, C = {DEFAULT_CAPACITY}): {bytes} bytes"
    );
    assert!(bytes <= 32 * 1024, "{bytes} bytes");
}

#[test]
fn a_full_memory_saves_to_a_life_state_blob_of_at_most_16_kib() {
    use std::io::Write;
    let cfg = config(3);
    let mut o = Box::new(organism::<DEFAULT_CAPACITY>(3));
    let mut t = 0;
    while o.life().memory.occupied() < DEFAULT_CAPACITY {
        assert!(t < 1_000_000, "restless ticks did not fill the memory");
        o.tick(&restless_frame(&cfg, t));
        t += 1;
    }
    let mut blob = vec![0u8; life_state::max_blob_len(S, A, DEFAULT_CAPACITY)];
    let bytes = life_state::encode(&*o, 1, &mut blob).expect("a full memory encodes");
    let _ = writeln!(
        std::io::stderr(),
        "life-state blob, full memory of {DEFAULT_CAPACITY} after {t} ticks: {bytes} bytes"
    );
    assert!(bytes <= 16 * 1024, "{bytes} bytes");
}
