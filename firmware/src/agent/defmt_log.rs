//! The board images' defmt logger and their serve loop (feature `defmt`).
//!
//! The logger copies each frame's raw bytes, as defmt hands them over
//! between acquire and release, into a small [`CapturedFrames`] queue; no
//! defmt encoder runs, so a frame is the same whatever defmt's encoding
//! feature, and the host decodes it with the image's ELF
//! (`defmt_decoder::Table::decode`). [`serve`] forwards the queue to the
//! host as [`crate::wire::BoardMessage::Defmt`] between polls.
//!
//! What it must not know: the port or the chip; the critical section is
//! the board's (`critical-section` implementation: riscv's single-hart one
//! on QEMU `virt`, esp-hal's on the ESP32-C3).
//!
//! Invariants: frames are forwarded between polls, never inside an
//! organism tick, so tick costs do not include logging; a frame is written
//! inside one critical section, so frames never interleave; frames that do
//! not fit are dropped, counted and reported by a later line; only the
//! logger's impl uses `unsafe`.

#![allow(unsafe_code)]

use core::cell::RefCell;

use critical_section::{Mutex, RestoreState};
use embedded_io::{Read, ReadReady, Write};

use super::{Agent, AgentError, CapturedFrame, CapturedFrames, Remark, ServeHooks, TickCostMeter};
use crate::wire;

/// Frames that can wait between two polls: the boot line and a few
/// remarks on one poll.
pub const CAPTURE_DEPTH: usize = 4;

struct Capture {
    frames: CapturedFrames<CAPTURE_DEPTH>,
    /// The critical section the logger's `acquire` entered, for `release`.
    restore: Option<RestoreState>,
}

static CAPTURE: Mutex<RefCell<Capture>> = Mutex::new(RefCell::new(Capture {
    frames: CapturedFrames::new(),
    restore: None,
}));

#[defmt::global_logger]
struct Logger;

// SAFETY: `acquire` enters a critical section and the matching `release`
// leaves it, so a frame is written with interrupts off on the board's one
// core: no other frame can start inside it, and every access to `CAPTURE`
// is itself inside a critical section. defmt never opens a second frame in
// the same context before releasing the first.
unsafe impl defmt::Logger for Logger {
    fn acquire() {
        // SAFETY: defmt calls `release` exactly once after each `acquire`,
        // in the same context; it hands this state back.
        let restore = unsafe { critical_section::acquire() };
        critical_section::with(|cs| {
            let mut capture = CAPTURE.borrow_ref_mut(cs);
            capture.frames.begin();
            capture.restore = Some(restore);
        });
    }

    unsafe fn flush() {}

    unsafe fn release() {
        let restore = critical_section::with(|cs| {
            let mut capture = CAPTURE.borrow_ref_mut(cs);
            capture.frames.end();
            capture.restore.take()
        });
        if let Some(restore) = restore {
            // SAFETY: the state `acquire` got, released once, in the same
            // context, after the nested sections above have ended.
            unsafe { critical_section::release(restore) };
        }
    }

    unsafe fn write(bytes: &[u8]) {
        critical_section::with(|cs| CAPTURE.borrow_ref_mut(cs).frames.write(bytes));
    }
}

fn take_captured() -> Option<CapturedFrame> {
    critical_section::with(|cs| CAPTURE.borrow_ref_mut(cs).frames.take())
}

/// The board images' hooks: remarks go to defmt, captured frames are
/// forwarded between polls, and nothing stops the loop (the boards' ports
/// cannot fail).
struct DefmtHooks;

impl<IO: Write> ServeHooks<IO> for DefmtHooks {
    fn remark(&mut self, remark: Remark) {
        match remark {
            Remark::BadFrame { so_far, .. } => {
                defmt::warn!("bad frame dropped ({=u32} so far)", so_far)
            }
            Remark::Refused(code) => defmt::warn!("refused a message: {}", code),
            Remark::Unencodable => defmt::error!("an answer did not encode"),
        }
    }

    /// Sends every captured frame, first saying how many were dropped.
    fn between_polls<const S: usize, const A: usize, const C: usize>(
        &mut self,
        agent: &mut Agent<'_, S, A, C>,
        io: &mut IO,
    ) -> bool {
        let dropped = critical_section::with(|cs| CAPTURE.borrow_ref_mut(cs).frames.take_dropped());
        if dropped > 0 {
            defmt::warn!("{=u32} log frames dropped", dropped);
        }
        while let Some(frame) = take_captured() {
            // A port that fails fails the next answer too; the host sees that.
            let _ = agent.send_defmt(io, &frame);
        }
        true
    }

    fn gives_up_on(&mut self, _: &AgentError) -> bool {
        false
    }
}

/// A board image's main loop: says it is up and serves the link forever
/// ([`Agent::serve`]), saying in defmt what went wrong in a poll and
/// forwarding the captured frames after it.
pub fn serve<IO, const S: usize, const A: usize, const C: usize>(
    agent: &mut Agent<'_, S, A, C>,
    io: &mut IO,
    meter: &mut impl TickCostMeter,
) -> !
where
    IO: Read + ReadReady + Write,
{
    defmt::info!("board agent up: protocol {=u16}", wire::PROTOCOL_VERSION);
    loop {
        // With these hooks `serve` never returns; the loop says so to the
        // type checker.
        let _ = agent.serve(io, meter, &mut DefmtHooks);
    }
}
