//! A fixed queue of log frames captured between a logger's acquire and
//! release, waiting for the board loop to send them.
//!
//! Why a queue rather than writing to the port: a log line can be made
//! anywhere (inside the agent, between two bytes of an answer), and the
//! port belongs to the agent. The logger only copies bytes here; the board
//! loop forwards whole frames between polls.
//!
//! What it must not know: defmt, the port, critical sections (the logger in
//! `super::defmt_log` guards it).
//!
//! Invariants: a frame is queued whole or not at all; a frame longer than
//! [`DEFMT_FRAME_LEN`] or arriving while `DEPTH` frames wait is dropped and
//! counted, never cut; nothing allocates.

use heapless::{Deque, Vec};

use crate::wire::DEFMT_FRAME_LEN;

/// One captured frame.
pub type CapturedFrame = Vec<u8, DEFMT_FRAME_LEN>;

/// Up to `DEPTH` captured frames, and the one being written.
pub struct CapturedFrames<const DEPTH: usize> {
    waiting: Deque<CapturedFrame, DEPTH>,
    open: CapturedFrame,
    open_too_long: bool,
    dropped: u32,
}

impl<const DEPTH: usize> Default for CapturedFrames<DEPTH> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const DEPTH: usize> CapturedFrames<DEPTH> {
    /// An empty queue (const, so it can live in a `static`).
    pub const fn new() -> Self {
        Self {
            waiting: Deque::new(),
            open: Vec::new(),
            open_too_long: false,
            dropped: 0,
        }
    }

    /// Starts a frame, forgetting any unfinished one.
    pub fn begin(&mut self) {
        self.open.clear();
        self.open_too_long = false;
    }

    /// Appends bytes to the frame begun.
    pub fn write(&mut self, bytes: &[u8]) {
        if self.open.extend_from_slice(bytes).is_err() {
            self.open_too_long = true;
        }
    }

    /// Ends the frame: queues it, or drops and counts it if it was too
    /// long or the queue is full.
    pub fn end(&mut self) {
        let frame = core::mem::take(&mut self.open);
        if self.open_too_long || self.waiting.push_back(frame).is_err() {
            self.dropped = self.dropped.saturating_add(1);
        }
        self.open_too_long = false;
    }

    /// The oldest waiting frame.
    pub fn take(&mut self) -> Option<CapturedFrame> {
        self.waiting.pop_front()
    }

    /// Frames dropped since the last call.
    pub fn take_dropped(&mut self) -> u32 {
        core::mem::take(&mut self.dropped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(queue: &mut CapturedFrames<2>, parts: &[&[u8]]) {
        queue.begin();
        for p in parts {
            queue.write(p);
        }
        queue.end();
    }

    #[test]
    fn frames_come_out_whole_and_in_order() {
        let mut q = CapturedFrames::<2>::new();
        frame(&mut q, &[&[1, 0], &[7]]);
        frame(&mut q, &[&[2, 0]]);
        assert_eq!(q.take().as_deref(), Some(&[1, 0, 7][..]));
        assert_eq!(q.take().as_deref(), Some(&[2, 0][..]));
        assert_eq!(q.take(), None);
        assert_eq!(q.take_dropped(), 0);
    }

    #[test]
    fn a_full_queue_or_a_long_frame_drops_and_counts_never_cuts() {
        let mut q = CapturedFrames::<2>::new();
        frame(&mut q, &[&[1]]);
        frame(&mut q, &[&[2]]);
        frame(&mut q, &[&[3]]);
        frame(&mut q, &[&[0; DEFMT_FRAME_LEN], &[4]]);
        assert_eq!(q.take_dropped(), 2);
        assert_eq!(q.take_dropped(), 0, "the count restarts once read");
        assert_eq!(q.take().as_deref(), Some(&[1][..]));
        frame(&mut q, &[&[0; DEFMT_FRAME_LEN]]);
        assert_eq!(q.take().as_deref(), Some(&[2][..]));
        assert_eq!(q.take().map(|f| f.len()), Some(DEFMT_FRAME_LEN));
        assert_eq!(q.take(), None);
    }

    #[test]
    fn an_unfinished_frame_is_forgotten_by_the_next_begin() {
        let mut q = CapturedFrames::<2>::new();
        q.begin();
        q.write(&[9, 9]);
        frame(&mut q, &[&[5]]);
        assert_eq!(q.take().as_deref(), Some(&[5][..]));
    }
}
