//! Invariant: a firmware tick never allocates. A counting global allocator
//! wraps the system one; after configuration, counts must not move over:
//! - 5000 `Organism::tick`s at the shipped capacity, with a whole life-state blob
//!   encoded along the way (what a board's snapshot get does);
//! - 5000 ticks of the rig's native backend (`NativeLink`, the host's
//!   stand-in for a board: the organism, its introspection, and the
//!   incremental snapshot writer putting a snapshot every 600 ticks on the
//!   twin's NOR flash chip), counted after one warm-up snapshot period.
//!
//! Not covered, because it is not true: the rig's whole lockstep tick. It
//! allocates on the host (each tick record owns its frames as `Vec`s, and
//! the physics engine's contact sets grow and shrink); none of that runs
//! on a board.
//!
//! Runs as its own binary (`harness = false`) so no other test thread
//! allocates while it counts.

use emergent_firmware::life_state;
use emergent_firmware::organism::DEFAULT_CAPACITY;
use emergent_hil::link::Link;
use emergent_hil::link::native::NativeLink;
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

/// A counted check: the allocations it saw, and what it did.
type Counted = fn() -> (usize, String);

/// Allocations made by `f`.
fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

/// Organism ticks and one whole blob encoding.
fn organism_ticks() -> (usize, String) {
    let cfg = config(42);
    let frames: Vec<_> = (0..5000).map(|t| plausible_frame(&cfg, t)).collect();
    let mut blob = vec![0u8; life_state::max_blob_len(16, 5, DEFAULT_CAPACITY)];
    let mut o = Box::new(organism::<DEFAULT_CAPACITY>(42));
    let mut checksum = 0i64;
    let during = allocations_during(|| {
        for f in &frames {
            let out = o.tick(f);
            checksum += out.counts.iter().map(|c| i64::from(*c)).sum::<i64>();
            if f.tick == 2500 {
                let _ = life_state::encode(&o, 1, &mut blob);
            }
        }
    });
    (during, format!("5000 organism ticks, checksum {checksum}"))
}

/// Ticks of the rig's native backend after a warm-up snapshot period.
fn native_link_ticks() -> (usize, String) {
    const SNAPSHOT_EVERY_TICKS: u32 = 600;
    let cfg = config(42);
    let frames: Vec<_> = (0..5600).map(|t| plausible_frame(&cfg, t)).collect();
    let mut link = match NativeLink::new(SNAPSHOT_EVERY_TICKS) {
        Ok(link) => link,
        Err(e) => panic!("the native link builds: {e}"),
    };
    if let Err(e) = link.configure(&cfg) {
        panic!("the native link takes the reference body: {e}");
    }
    let (warm_up, counted) = frames.split_at(SNAPSHOT_EVERY_TICKS as usize);
    for f in warm_up {
        let _ = link.tick(f);
    }
    let mut answered = 0;
    let during = allocations_during(|| {
        for f in counted {
            answered += usize::from(link.tick(f).is_ok());
        }
    });
    assert_eq!(answered, counted.len(), "every tick was answered");
    (during, format!("{answered} native-link ticks"))
}

fn main() {
    let mut out = std::io::stdout();
    let mut err = std::io::stderr();
    let tests: [(&str, Counted); 2] = [
        (
            "organism_ticks_and_snapshot_encoding_never_allocate",
            organism_ticks,
        ),
        ("native_link_ticks_never_allocate", native_link_ticks),
    ];
    let _ = writeln!(out, "running {} tests", tests.len());
    let mut failed = 0;
    for (name, test) in tests {
        let (during, what) = test();
        if during == 0 {
            let _ = writeln!(out, "test {name} ... ok ({what})");
        } else {
            failed += 1;
            let _ = writeln!(err, "{name}: {during} allocations during {what}");
            let _ = writeln!(out, "test {name} ... FAILED");
        }
    }
    let passed = tests.len() - failed;
    if failed == 0 {
        let _ = writeln!(
            out,
            "\ntest result: ok. {passed} passed; 0 failed; 0 ignored; 0 measured; 0 filtered out"
        );
    } else {
        let _ = writeln!(
            out,
            "\ntest result: FAILED. {passed} passed; {failed} failed; 0 ignored; 0 measured; 0 filtered out"
        );
        std::process::exit(101);
    }
}
