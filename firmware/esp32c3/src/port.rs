//! The serial port the agent talks through: any byte link that can be
//! polled without waiting, given embedded-io 0.7 `Read + ReadReady + Write`.
//!
//! Why: esp-hal 1.2's USB-Serial-JTAG driver implements embedded-io 0.7
//! `Read` (which waits for a byte) and `Write`, but not `ReadReady`, and the
//! agent's `poll` must never wait for input. The driver's non-blocking
//! `read_byte` is enough to answer "is a byte ready?" if the byte it
//! returns is kept: [`Port`] holds one byte of lookahead.
//!
//! What it must not know: the chip (see [`ByteLink`]), frames, the agent.
//!
//! Invariants: no byte is lost or reordered by the lookahead; `read_ready`
//! never waits; `read` into a non-empty buffer returns at least one byte
//! (so the agent never mistakes an idle line for end of stream); nothing
//! fails, so the error type is `Infallible`.

use core::convert::Infallible;
use embedded_io::{ErrorType, Read, ReadReady, Write};

/// A byte link polled one byte at a time: a USB-Serial-JTAG controller, a
/// UART FIFO, or a test double.
pub trait ByteLink {
    /// A received byte, if one is waiting; never waits.
    fn try_read_byte(&mut self) -> Option<u8>;
    /// Queues `bytes` for sending, waiting for room as needed.
    fn send(&mut self, bytes: &[u8]);
    /// Waits until everything queued has been handed to the host.
    fn drain(&mut self);
}

/// A [`ByteLink`] with one byte of lookahead, as an embedded-io port.
pub struct Port<L> {
    link: L,
    peeked: Option<u8>,
}

impl<L: ByteLink> Port<L> {
    /// A port over `link`, with nothing looked ahead yet.
    pub const fn new(link: L) -> Self {
        Self { link, peeked: None }
    }

    /// The looked-ahead byte, else one from the link; never waits.
    fn next_byte(&mut self) -> Option<u8> {
        self.peeked.take().or_else(|| self.link.try_read_byte())
    }
}

impl<L> ErrorType for Port<L> {
    type Error = Infallible;
}

impl<L: ByteLink> ReadReady for Port<L> {
    fn read_ready(&mut self) -> Result<bool, Infallible> {
        if self.peeked.is_none() {
            self.peeked = self.link.try_read_byte();
        }
        Ok(self.peeked.is_some())
    }
}

impl<L: ByteLink> Read for Port<L> {
    /// Waits for the first byte (embedded-io's contract), then takes what
    /// else is already waiting, up to `buf`'s length.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        let Some((first, rest)) = buf.split_first_mut() else {
            return Ok(0);
        };
        *first = loop {
            if let Some(b) = self.next_byte() {
                break b;
            }
        };
        let mut n = 1;
        for slot in rest {
            match self.link.try_read_byte() {
                Some(b) => *slot = b,
                None => break,
            }
            n += 1;
        }
        Ok(n)
    }
}

impl<L: ByteLink> Write for Port<L> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        self.link.send(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Infallible> {
        self.link.drain();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;

    /// A link whose received bytes arrive in bursts the test releases.
    #[derive(Default)]
    struct Burst {
        rx: VecDeque<u8>,
        tx: Vec<u8>,
        drained: usize,
    }

    impl ByteLink for Burst {
        fn try_read_byte(&mut self) -> Option<u8> {
            self.rx.pop_front()
        }
        fn send(&mut self, bytes: &[u8]) {
            self.tx.extend_from_slice(bytes);
        }
        fn drain(&mut self) {
            self.drained += 1;
        }
    }

    #[test]
    fn an_idle_link_is_not_ready_and_a_waiting_byte_is() {
        let mut port = Port::new(Burst::default());
        assert_eq!(port.read_ready(), Ok(false));
        port.link.rx.push_back(7);
        assert_eq!(port.read_ready(), Ok(true));
        assert_eq!(port.read_ready(), Ok(true), "asking twice loses nothing");
    }

    #[test]
    fn the_looked_ahead_byte_is_read_first_and_in_order() {
        let mut port = Port::new(Burst::default());
        port.link.rx.extend([1, 2, 3, 4, 5]);
        assert_eq!(port.read_ready(), Ok(true));
        let mut buf = [0u8; 3];
        assert_eq!(port.read(&mut buf), Ok(3));
        assert_eq!(buf, [1, 2, 3]);
        let mut buf = [0u8; 8];
        assert_eq!(port.read(&mut buf), Ok(2));
        assert_eq!(&buf[..2], &[4, 5]);
        assert_eq!(port.read_ready(), Ok(false));
    }

    #[test]
    fn reading_into_an_empty_buffer_takes_nothing() {
        let mut port = Port::new(Burst::default());
        port.link.rx.push_back(9);
        assert_eq!(port.read_ready(), Ok(true));
        assert_eq!(port.read(&mut []), Ok(0));
        let mut buf = [0u8; 1];
        assert_eq!(port.read(&mut buf), Ok(1));
        assert_eq!(buf, [9]);
    }

    #[test]
    fn writes_go_out_whole_and_flush_drains() {
        let mut port = Port::new(Burst::default());
        assert_eq!(port.write(b"hello"), Ok(5));
        assert_eq!(port.flush(), Ok(()));
        assert_eq!(port.link.tx, b"hello");
        assert_eq!(port.link.drained, 1);
    }
}
