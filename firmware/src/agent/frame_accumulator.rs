//! Collects received bytes into one frame at a time, up to the terminator.
//!
//! What it must not know: what a frame contains. It only splits the byte
//! stream at `0x00` and refuses frames longer than its buffer.
//!
//! Invariants: memory is the fixed `N`-byte buffer; an overlong frame is
//! dropped whole (the bytes up to its terminator are discarded), so the
//! accumulator is back in step at the next terminator whatever arrived.

use crate::wire::TERMINATOR;

/// What one byte completed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accumulated {
    /// Nothing yet (a frame is in progress, or an empty frame was skipped).
    Pending,
    /// A frame of this many bytes (terminator excluded) is ready in
    /// [`FrameAccumulator::frame_mut`] until the next push.
    Frame(usize),
    /// A frame longer than the buffer ended here and was dropped.
    Overflow,
}

/// A bounded frame accumulator of `N` bytes.
#[derive(Clone, Debug)]
pub struct FrameAccumulator<const N: usize> {
    buf: [u8; N],
    len: usize,
    overflowed: bool,
    complete: bool,
}

impl<const N: usize> Default for FrameAccumulator<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> FrameAccumulator<N> {
    /// An empty accumulator.
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            len: 0,
            overflowed: false,
            complete: false,
        }
    }

    /// Takes one received byte.
    pub fn push(&mut self, byte: u8) -> Accumulated {
        if self.complete {
            self.complete = false;
            self.len = 0;
        }
        if byte == TERMINATOR {
            if self.overflowed {
                self.overflowed = false;
                self.len = 0;
                return Accumulated::Overflow;
            }
            if self.len == 0 {
                // Back-to-back terminators: senders may pad with them.
                return Accumulated::Pending;
            }
            self.complete = true;
            return Accumulated::Frame(self.len);
        }
        if self.overflowed {
            return Accumulated::Pending;
        }
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = byte;
                self.len += 1;
            }
            None => self.overflowed = true,
        }
        Accumulated::Pending
    }

    /// The frame last completed (empty if none): its bytes without the
    /// terminator, for in-place decoding.
    pub fn frame_mut(&mut self) -> &mut [u8] {
        let len = if self.complete { self.len } else { 0 };
        &mut self.buf[..len]
    }

    /// Forgets any partial frame.
    pub fn clear(&mut self) {
        self.len = 0;
        self.overflowed = false;
        self.complete = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_split_at_terminators_and_empty_frames_are_skipped() {
        let mut acc = FrameAccumulator::<4>::new();
        assert_eq!(acc.push(0), Accumulated::Pending);
        assert_eq!(acc.push(7), Accumulated::Pending);
        assert_eq!(acc.push(8), Accumulated::Pending);
        assert_eq!(acc.push(0), Accumulated::Frame(2));
        assert_eq!(acc.frame_mut(), &[7, 8]);
        assert_eq!(acc.push(9), Accumulated::Pending);
        assert_eq!(acc.frame_mut(), &[] as &[u8]);
        assert_eq!(acc.push(0), Accumulated::Frame(1));
        assert_eq!(acc.frame_mut(), &[9]);
    }

    #[test]
    fn an_overlong_frame_is_dropped_whole_and_the_next_frame_is_kept() {
        let mut acc = FrameAccumulator::<4>::new();
        for b in 1..=9 {
            assert_eq!(acc.push(b), Accumulated::Pending);
        }
        assert_eq!(acc.push(0), Accumulated::Overflow);
        acc.push(5);
        assert_eq!(acc.push(0), Accumulated::Frame(1));
        assert_eq!(acc.frame_mut(), &[5]);
        acc.push(6);
        acc.clear();
        acc.push(3);
        assert_eq!(acc.push(0), Accumulated::Frame(1));
        assert_eq!(acc.frame_mut(), &[3]);
    }
}
