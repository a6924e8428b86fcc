//! embedded-io and `core::fmt` over the [`Uart`]'s own methods, so the
//! firmware's agent can talk through it.
//!
//! What it must not know: registers (see the driver), frames.
//!
//! Invariants: [`Read::read`] blocks only until the first byte, then takes
//! what is already waiting; the error type is uninhabited. A 16550 can
//! report overruns and framing errors, but a lost or damaged byte breaks a
//! frame's CRC, which the agent answers with `BadFrame` so the host
//! retransmits: the link already recovers, so the driver does not report
//! them.

use core::convert::Infallible;

use embedded_io::{ErrorType, Read, ReadReady, Write};

use super::Uart;

impl ErrorType for Uart {
    type Error = Infallible;
}

impl Read for Uart {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        if buf.is_empty() {
            return Ok(0);
        }
        let mut n = 0;
        for slot in buf.iter_mut() {
            let byte = if n == 0 {
                loop {
                    if let Some(b) = self.try_read_byte() {
                        break b;
                    }
                    core::hint::spin_loop();
                }
            } else {
                match self.try_read_byte() {
                    Some(b) => b,
                    None => break,
                }
            };
            *slot = byte;
            n += 1;
        }
        Ok(n)
    }
}

impl ReadReady for Uart {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(self.data_ready())
    }
}

impl Write for Uart {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        for &b in buf {
            self.write_byte(b);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl core::fmt::Write for Uart {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for b in s.bytes() {
            self.write_byte(b);
        }
        Ok(())
    }
}
