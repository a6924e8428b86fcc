//! One organism tick on the host, with an empty and with a full contingency
//! memory (every slot of the shipped capacity occupied, so each lookup scans a
//! full set), plus a whole flash-snapshot record stream.
//!
//! Prints the organism's RAM size beside the timings: both are the floors
//! the README records.

use criterion::{Criterion, criterion_group, criterion_main};
use emergent_firmware::life_state;
use emergent_firmware::organism::{DEFAULT_CAPACITY as C, Organism};
use emergent_properties::{A, S, config, organism, plausible_frame, restless_frame};
use std::hint::black_box;
use std::time::{Duration, Instant};

type Full = Organism<S, A, C>;

fn filled(cfg: &emergent_firmware::organism::OrganismConfig<S, A>) -> Box<Full> {
    let mut o = Box::new(organism::<C>(9));
    let mut t = 0;
    while o.life().memory.occupied() < C && t < 1_000_000 {
        o.tick(&restless_frame(cfg, t));
        t += 1;
    }
    assert_eq!(
        o.life().memory.occupied(),
        C,
        "memory filled after {t} ticks"
    );
    o
}

fn bench(c: &mut Criterion) {
    let cfg = config(9);
    let frames: Vec<_> = (0..4096)
        .map(|t| plausible_frame(&cfg, 1_000_000 + t))
        .collect();
    eprintln!(
        "organism state: {} bytes (S = {S}, A = {A}, {C} contingencies)",
        core::mem::size_of::<Full>()
    );

    let mut g = c.benchmark_group("organism_tick");
    let mut i = 0;
    g.bench_function("empty_memory", |b| {
        b.iter_custom(|iters| {
            // A newborn every 256 ticks keeps the memory near empty; only
            // the ticks are timed.
            let mut total = Duration::ZERO;
            let mut o = Box::new(organism::<C>(9));
            for k in 0..iters {
                if k % 256 == 255 {
                    *o = organism::<C>(9);
                }
                i = (i + 1) % frames.len();
                let start = Instant::now();
                black_box(o.tick(black_box(&frames[i])));
                total += start.elapsed();
            }
            total
        })
    });
    let mut full = filled(&cfg);
    g.bench_function("full_memory", |b| {
        b.iter(|| {
            i = (i + 1) % frames.len();
            black_box(full.tick(black_box(&frames[i])))
        })
    });
    g.finish();

    let mut blob = vec![0u8; life_state::max_blob_len(S, A, C)];
    let size = life_state::encode(&*full, 1, &mut blob).unwrap_or(0);
    eprintln!("life-state blob at full memory: {size} bytes");
    c.bench_function("life_state_encode_full", |b| {
        b.iter(|| black_box(life_state::encode(&*full, 1, &mut blob)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
