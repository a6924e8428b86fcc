//! Flash snapshots of the life state: two slots, each a [`life_state`]
//! blob, written incrementally so no tick pays for more than one sector
//! erase or one page program.
//!
//! A write goes to the slot that does not hold the newest snapshot: erase
//! its sectors one per step, program the body a page per step with a
//! running CRC, then program the header last. Until the header is
//! programmed the slot has no valid header, so a power cut at any point
//! leaves the previous snapshot untouched and restorable. Boot restores the
//! newest slot whose header and body check out, in place.
//!
//! Records are taken from the live organism as each page is filled, so a
//! snapshot spread over ticks holds each record as it was when written:
//! every record is internally valid, the whole is a consistent life.
//!
//! Invariants: [`SnapshotWriter::step`] erases at most one sector or
//! programs at most one page; nothing here allocates or panics.
//!
//! [`life_state`]: crate::life_state

use crate::life_state::{
    self, BlobSource, DecodeError, HEADER_LEN, Header, MAX_RECORD_LEN, RestoreReport, VERSION,
};
use crate::organism::Organism;
use embedded_storage::nor_flash::{NorFlash, NorFlashError, NorFlashErrorKind, ReadNorFlash};

/// Bytes programmed per step; also where a slot's body starts.
pub const PAGE: usize = 256;

/// Where the two slots live.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SnapshotLayout {
    /// Flash offset of slot 0; slot 1 follows it.
    pub base: u32,
    /// Bytes per slot: a multiple of the erase size.
    pub slot_len: u32,
}

impl SnapshotLayout {
    fn slot_base(&self, slot: u8) -> u32 {
        self.base + u32::from(slot) * self.slot_len
    }
}

/// Why a snapshot could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SnapshotError {
    /// The flash refused an operation (including a lost power supply).
    Flash(NorFlashErrorKind),
    /// The life does not fit a slot.
    SlotTooSmall,
    /// The slot length is not a multiple of the erase size, or the write
    /// size does not divide [`PAGE`].
    BadLayout,
}

/// What a step did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// No snapshot under way.
    Idle,
    /// Under way; call again next tick.
    Busy,
    /// The snapshot with this sequence number is complete.
    Committed(u32),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Idle,
    Erasing { next: u32 },
    Writing,
}

/// The incremental writer. Keep one per flash; call [`Self::begin`] every N
/// ticks and [`Self::step`] every tick.
#[derive(Clone)]
pub struct SnapshotWriter {
    layout: SnapshotLayout,
    phase: Phase,
    slot: u8,
    sequence: u32,
    record: usize,
    staged: [u8; PAGE + MAX_RECORD_LEN],
    staged_len: usize,
    body_written: u32,
    body_len: u32,
    crc: Option<crc::Digest<'static, u32>>,
    fingerprint: u32,
    done: bool,
}

impl SnapshotWriter {
    /// A writer for `layout`, knowing the newest snapshot on flash (from
    /// [`restore_latest`] or [`latest`]).
    pub const fn new(layout: SnapshotLayout, newest: Option<(u8, u32)>) -> Self {
        let (slot, sequence) = match newest {
            Some((slot, seq)) => (slot, seq),
            None => (1, 0),
        };
        Self {
            layout,
            phase: Phase::Idle,
            slot,
            sequence,
            record: 0,
            staged: [0xFF; PAGE + MAX_RECORD_LEN],
            staged_len: 0,
            body_written: 0,
            body_len: 0,
            crc: None,
            fingerprint: 0,
            done: false,
        }
    }

    /// Whether a snapshot is under way.
    pub fn busy(&self) -> bool {
        self.phase != Phase::Idle
    }

    /// Starts a snapshot into the other slot; a snapshot under way restarts.
    pub fn begin(&mut self) {
        self.slot = 1 - self.slot.min(1);
        self.sequence = self.sequence.wrapping_add(1);
        self.phase = Phase::Erasing { next: 0 };
        self.record = 0;
        self.staged_len = 0;
        self.body_written = 0;
        self.body_len = 0;
        self.crc = Some(crate::CRC32.digest());
        self.done = false;
    }

    /// One bounded step. A flash error abandons the snapshot (the previous
    /// one stays valid); [`Self::begin`] starts over.
    pub fn step<F: NorFlash, const S: usize, const A: usize, const C: usize>(
        &mut self,
        organism: &Organism<S, A, C>,
        flash: &mut F,
    ) -> Result<Progress, SnapshotError> {
        let result = self.advance(organism, flash);
        if result.is_err() {
            self.phase = Phase::Idle;
        }
        result
    }

    fn advance<F: NorFlash, const S: usize, const A: usize, const C: usize>(
        &mut self,
        organism: &Organism<S, A, C>,
        flash: &mut F,
    ) -> Result<Progress, SnapshotError> {
        let flash_err = |e: F::Error| SnapshotError::Flash(e.kind());
        let base = self.layout.slot_base(self.slot);
        match self.phase {
            Phase::Idle => Ok(Progress::Idle),
            Phase::Erasing { next } => {
                let erase = F::ERASE_SIZE as u32;
                if erase == 0
                    || !self.layout.slot_len.is_multiple_of(erase)
                    || F::WRITE_SIZE == 0
                    || !PAGE.is_multiple_of(F::WRITE_SIZE)
                    || HEADER_LEN > PAGE
                {
                    return Err(SnapshotError::BadLayout);
                }
                flash
                    .erase(base + next, base + next + erase)
                    .map_err(flash_err)?;
                let next = next + erase;
                self.phase = if next >= self.layout.slot_len {
                    self.fingerprint = organism.config().schema.fingerprint();
                    Phase::Writing
                } else {
                    Phase::Erasing { next }
                };
                Ok(Progress::Busy)
            }
            Phase::Writing => {
                // Stage records until a page is full or the life is written.
                while !self.done && self.staged_len < PAGE {
                    let mut scratch = [0u8; MAX_RECORD_LEN];
                    match life_state::encode_record(organism, self.record, &mut scratch) {
                        Ok(Some(bytes)) => {
                            let end = self.staged_len + bytes.len();
                            self.staged[self.staged_len..end].copy_from_slice(bytes);
                            self.staged_len = end;
                            self.body_len += bytes.len() as u32;
                            self.record += 1;
                        }
                        Ok(None) => self.done = true,
                        Err(_) => return Err(SnapshotError::SlotTooSmall),
                    }
                }
                if self.staged_len > 0 {
                    let n = if self.staged_len >= PAGE {
                        PAGE
                    } else {
                        let w = F::WRITE_SIZE;
                        self.staged_len.div_ceil(w) * w
                    };
                    let at = PAGE as u32 + self.body_written;
                    if at + n as u32 > self.layout.slot_len {
                        return Err(SnapshotError::SlotTooSmall);
                    }
                    let real = n.min(self.staged_len);
                    if let Some(d) = &mut self.crc {
                        d.update(&self.staged[..real]);
                    }
                    self.staged[real..n].fill(0xFF);
                    flash
                        .write(base + at, &self.staged[..n])
                        .map_err(flash_err)?;
                    self.staged.copy_within(n..self.staged_len.max(n), 0);
                    self.staged_len = self.staged_len.saturating_sub(n);
                    self.body_written += real as u32;
                    return Ok(Progress::Busy);
                }
                // Everything is on flash: commit with the header.
                let header = Header {
                    version: VERSION,
                    sequence: self.sequence,
                    fingerprint: self.fingerprint,
                    body_len: self.body_len,
                    body_crc: self.crc.take().map_or(0, |d| d.finalize()),
                };
                let w = F::WRITE_SIZE;
                let mut page = [0xFFu8; PAGE];
                page[..HEADER_LEN].copy_from_slice(&header.to_bytes());
                let n = HEADER_LEN.div_ceil(w) * w;
                flash.write(base, &page[..n]).map_err(flash_err)?;
                self.phase = Phase::Idle;
                Ok(Progress::Committed(self.sequence))
            }
        }
    }
}

/// A slot seen as a blob: header at the slot start, body from [`PAGE`].
pub struct SlotSource<'f, F> {
    flash: &'f mut F,
    base: u32,
    slot_len: u32,
}

impl<F: ReadNorFlash> BlobSource for SlotSource<'_, F> {
    fn len(&self) -> u32 {
        self.slot_len - PAGE as u32 + HEADER_LEN as u32
    }

    fn read(&mut self, offset: u32, buf: &mut [u8]) -> Result<(), DecodeError> {
        let at = if offset < HEADER_LEN as u32 {
            offset
        } else {
            offset - HEADER_LEN as u32 + PAGE as u32
        };
        self.flash
            .read(self.base + at, buf)
            .map_err(|_| DecodeError::Read)
    }
}

/// Both slots' headers, where they check out.
fn headers<F: ReadNorFlash>(flash: &mut F, layout: &SnapshotLayout) -> [Option<Header>; 2] {
    [0u8, 1].map(|slot| {
        let mut src = SlotSource {
            flash: &mut *flash,
            base: layout.slot_base(slot),
            slot_len: layout.slot_len,
        };
        life_state::read_header(&mut src).ok()
    })
}

/// The newest slot with a valid header, as (slot, sequence).
pub fn latest<F: ReadNorFlash>(flash: &mut F, layout: &SnapshotLayout) -> Option<(u8, u32)> {
    let h = headers(flash, layout);
    let seq = |i: usize| h[i].map(|h| h.sequence);
    match (seq(0), seq(1)) {
        (Some(a), Some(b)) => Some(if b.wrapping_sub(a) as i32 > 0 {
            (1, b)
        } else {
            (0, a)
        }),
        (Some(a), None) => Some((0, a)),
        (None, Some(b)) => Some((1, b)),
        (None, None) => None,
    }
}

/// What boot restored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Restored {
    /// The slot it came from.
    pub slot: u8,
    /// What the restore did.
    pub report: RestoreReport,
}

/// Restores the newest valid snapshot into `organism` in place, falling back
/// to the older slot if the newer is corrupt. `None`: no valid snapshot, the
/// organism keeps its newborn life.
pub fn restore_latest<F: ReadNorFlash, const S: usize, const A: usize, const C: usize>(
    organism: &mut Organism<S, A, C>,
    flash: &mut F,
    layout: &SnapshotLayout,
) -> Option<Restored> {
    let h = headers(flash, layout);
    let mut order = [0u8, 1];
    if let (Some(a), Some(b)) = (h[0], h[1]) {
        if b.sequence.wrapping_sub(a.sequence) as i32 > 0 {
            order = [1, 0];
        }
    } else if h[0].is_none() {
        order = [1, 0];
    }
    for slot in order {
        if h[usize::from(slot)].is_none() {
            continue;
        }
        let mut src = SlotSource {
            flash: &mut *flash,
            base: layout.slot_base(slot),
            slot_len: layout.slot_len,
        };
        if let Ok(report) = life_state::restore(organism, &mut src) {
            return Some(Restored { slot, report });
        }
    }
    None
}
