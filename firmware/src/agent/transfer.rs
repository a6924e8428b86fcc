//! Reassembly of a chunked transfer (a configuration or a life-state blob)
//! into a caller's bounded buffer.
//!
//! What it must not know: what the payload is. It checks order, bounds and
//! the announced CRC-32 of the whole payload.
//!
//! Invariants: bytes are written only in offset order and only inside
//! `buf[..total_len]`; a retransmitted chunk is acknowledged without being
//! written again; a chunk of a completed transfer never restarts it, so a
//! late duplicate cannot undo what the completion did.

use crate::wire::{ErrorCode, TransferChunk};

/// What one chunk did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransferStep {
    /// More is expected; this many bytes are held.
    Progress(u32),
    /// This chunk completed the transfer and the CRC matches.
    Completed(u32),
    /// The transfer was already complete; nothing changed.
    AlreadyComplete(u32),
}

/// A refused chunk: the code to send and its context.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransferRefusal {
    /// Why.
    pub code: ErrorCode,
    /// See [`ErrorCode`].
    pub context: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    Receiving,
    Complete,
}

/// The state of one transfer in progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transfer {
    state: State,
    total_len: u32,
    payload_crc: u32,
    received: u32,
}

impl Default for Transfer {
    fn default() -> Self {
        Self::new()
    }
}

impl Transfer {
    /// No transfer.
    pub const fn new() -> Self {
        Self {
            state: State::Idle,
            total_len: 0,
            payload_crc: 0,
            received: 0,
        }
    }

    /// The payload's length once complete.
    pub fn completed_len(&self) -> Option<usize> {
        (self.state == State::Complete).then_some(self.total_len as usize)
    }

    /// Forgets the transfer.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// Takes one chunk into `buf`.
    pub fn accept(
        &mut self,
        chunk: &TransferChunk,
        buf: &mut [u8],
    ) -> Result<TransferStep, TransferRefusal> {
        let same = self.state != State::Idle
            && chunk.payload_crc == self.payload_crc
            && chunk.total_len == self.total_len;
        if same && self.state == State::Complete {
            return Ok(TransferStep::AlreadyComplete(self.received));
        }
        if !same {
            if chunk.offset != 0 {
                return Err(self.refuse(ErrorCode::TransferOutOfOrder, 0));
            }
            if chunk.total_len as usize > buf.len() {
                self.clear();
                return Err(self.refuse(
                    ErrorCode::TransferTooLarge,
                    buf.len().min(u32::MAX as usize) as u32,
                ));
            }
            *self = Self {
                state: State::Receiving,
                total_len: chunk.total_len,
                payload_crc: chunk.payload_crc,
                received: 0,
            };
        }
        let len = chunk.bytes.len() as u32;
        let inconsistent = self.refuse(ErrorCode::TransferInconsistent, self.received);
        let Some(end) = chunk
            .offset
            .checked_add(len)
            .filter(|&e| e <= self.total_len)
        else {
            return Err(inconsistent);
        };
        if chunk.offset > self.received {
            return Err(self.refuse(ErrorCode::TransferOutOfOrder, self.received));
        }
        if chunk.offset < self.received {
            // A retransmission of bytes already held; a chunk straddling the
            // held end means the sender's chunking changed mid-transfer.
            return if end <= self.received {
                Ok(TransferStep::Progress(self.received))
            } else {
                Err(inconsistent)
            };
        }
        let dst = buf
            .get_mut(chunk.offset as usize..end as usize)
            .ok_or(inconsistent)?;
        dst.copy_from_slice(&chunk.bytes);
        self.received = end;
        if end < self.total_len {
            return Ok(TransferStep::Progress(end));
        }
        let payload = buf.get(..end as usize).unwrap_or_default();
        if crate::CRC32.checksum(payload) != self.payload_crc {
            self.clear();
            return Err(self.refuse(ErrorCode::TransferCrc, 0));
        }
        self.state = State::Complete;
        Ok(TransferStep::Completed(end))
    }

    fn refuse(&self, code: ErrorCode, context: u32) -> TransferRefusal {
        TransferRefusal { code, context }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use heapless::Vec;

    fn chunk(payload: &[u8], offset: usize, len: usize) -> TransferChunk {
        TransferChunk {
            total_len: payload.len() as u32,
            offset: offset as u32,
            payload_crc: crate::CRC32.checksum(payload),
            bytes: Vec::from_slice(&payload[offset..offset + len]).unwrap(),
        }
    }

    #[test]
    fn chunks_in_order_complete_and_retransmissions_are_acknowledged_unchanged() {
        let payload = [1u8, 2, 3, 4, 5, 6, 7];
        let mut buf = [0u8; 8];
        let mut t = Transfer::new();
        assert_eq!(
            t.accept(&chunk(&payload, 0, 3), &mut buf),
            Ok(TransferStep::Progress(3))
        );
        assert_eq!(
            t.accept(&chunk(&payload, 0, 3), &mut buf),
            Ok(TransferStep::Progress(3))
        );
        let refused = t.accept(&chunk(&payload, 5, 2), &mut buf).unwrap_err();
        assert_eq!(refused.code, ErrorCode::TransferOutOfOrder);
        assert_eq!(refused.context, 3);
        assert_eq!(
            t.accept(&chunk(&payload, 3, 4), &mut buf),
            Ok(TransferStep::Completed(7))
        );
        assert_eq!(&buf[..7], &payload);
        assert_eq!(t.completed_len(), Some(7));
        assert_eq!(
            t.accept(&chunk(&payload, 0, 3), &mut buf),
            Ok(TransferStep::AlreadyComplete(7))
        );
    }

    #[test]
    fn a_wrong_crc_too_large_or_overlapping_transfer_is_refused() {
        let payload = [9u8; 6];
        let mut buf = [0u8; 6];
        let mut t = Transfer::new();
        let mut bad = chunk(&payload, 0, 6);
        bad.payload_crc ^= 1;
        assert_eq!(
            t.accept(&bad, &mut buf).unwrap_err().code,
            ErrorCode::TransferCrc
        );
        assert_eq!(t.completed_len(), None);
        let mut small = [0u8; 5];
        let refused = t.accept(&chunk(&payload, 0, 6), &mut small).unwrap_err();
        assert_eq!(refused.code, ErrorCode::TransferTooLarge);
        assert_eq!(refused.context, 5);
        assert_eq!(
            t.accept(&chunk(&payload, 0, 4), &mut buf),
            Ok(TransferStep::Progress(4))
        );
        let overlap = t.accept(&chunk(&payload, 2, 4), &mut buf).unwrap_err();
        assert_eq!(overlap.code, ErrorCode::TransferInconsistent);
        let mut past = chunk(&payload, 4, 2);
        past.offset = u32::MAX;
        assert_eq!(
            t.accept(&past, &mut buf).unwrap_err().code,
            ErrorCode::TransferInconsistent
        );
    }

    #[test]
    fn an_empty_payload_completes_at_once() {
        let mut t = Transfer::new();
        assert_eq!(
            t.accept(&chunk(&[], 0, 0), &mut []),
            Ok(TransferStep::Completed(0))
        );
    }
}
