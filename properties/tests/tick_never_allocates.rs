//! Invariant: a tick never allocates. A counting global allocator wraps the
//! system one; after configuration, thousands of ticks (with a snapshot
//! encoded along the way) must leave the count unchanged.
//!
//! Runs as its own binary (`harness = false`) so no other test thread
//! allocates while it counts.

use emergent_firmware::life_state;
use emergent_properties::{config, organism, plausible_frame};
use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let cfg = config(42);
    let frames: Vec<_> = (0..5000).map(|t| plausible_frame(&cfg, t)).collect();
    let mut blob = vec![0u8; life_state::max_blob_len(16, 5, 1024)];
    let mut o = Box::new(organism::<1024>(42));

    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut checksum = 0i64;
    for f in &frames {
        let out = o.tick(f);
        checksum += out.counts.iter().map(|c| i64::from(*c)).sum::<i64>();
        if f.tick == 2500 {
            let _ = life_state::encode(&o, 1, &mut blob);
        }
    }
    let during = ALLOCATIONS.load(Ordering::SeqCst) - before;

    let mut err = std::io::stderr();
    let mut out = std::io::stdout();
    let _ = writeln!(out, "running 1 test");
    if during == 0 {
        let _ = writeln!(
            out,
            "test ticks_and_snapshot_encoding_never_allocate ... ok (5000 ticks, checksum {checksum})"
        );
        let _ = writeln!(
            out,
            "\ntest result: ok. 1 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out"
        );
    } else {
        let _ = writeln!(err, "{during} allocations during 5000 ticks");
        let _ = writeln!(
            out,
            "test ticks_and_snapshot_encoding_never_allocate ... FAILED"
        );
        let _ = writeln!(
            out,
            "\ntest result: FAILED. 0 passed; 1 failed; 0 ignored; 0 measured; 0 filtered out"
        );
        std::process::exit(101);
    }
}
