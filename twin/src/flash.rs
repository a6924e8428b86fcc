//! The robot's NOR flash chip: real NOR semantics plus power-cut injection.
//!
//! The model behaves like a small SPI NOR part:
//! - reading is byte-granular (`READ_SIZE` = 1);
//! - programming can only clear bits: every programmed byte becomes
//!   `old & data`, so writing the same word twice is the AND of both writes
//!   (the chip is therefore [`MultiwriteNorFlash`]);
//! - erasing works on whole sectors (`ERASE_SIZE`, default 4096) and sets
//!   every byte of them to `0xFF`;
//! - programming works on words (`WRITE_SIZE`, default 4).
//!
//! Power can be cut at any byte of any mutating operation through a
//! [`PowerCut`] plan. A cut leaves exactly what a real part would plausibly
//! leave (see [`PowerCut`] for the precise rules), the interrupted call returns
//! [`FlashError::PowerCut`], and every later call returns
//! [`FlashError::PoweredOff`] until [`FlashChip::power_on`]. The contents
//! survive power cycles: this is flash.
//!
//! The chip keeps lifetime counters of operations and bytes
//! ([`FlashCounters`]), so a test can run a fault-free pass, read how many
//! bytes it touched, and then sweep a cut over every one of them, each run
//! starting from a [`Clone`] snapshot of the chip.
//!
//! What it must not know: anything about the firmware's snapshot format,
//! slots or CRCs. It stores bytes.
//!
//! Invariants (checked by the tests at the bottom):
//! - no call panics, whatever its arguments;
//! - a failed call (misaligned, out of bounds, powered off) changes nothing;
//! - a bit that is 0 only becomes 1 again through an erase;
//! - while the chip is off, no call changes the contents.

use embedded_storage::nor_flash::{
    ErrorType, MultiwriteNorFlash, NorFlash, NorFlashError, NorFlashErrorKind, ReadNorFlash,
};

/// Why the chip refused or aborted a call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FlashError {
    /// The offset or the length is not a multiple of the operation's unit
    /// (`READ_SIZE`, `WRITE_SIZE` or `ERASE_SIZE`). Nothing was changed.
    #[error("flash access at {offset:#x} (+{len} bytes) is not aligned to {align} bytes")]
    NotAligned {
        /// Start offset of the refused access.
        offset: u32,
        /// Length of the refused access in bytes.
        len: usize,
        /// The unit the access had to be aligned to.
        align: usize,
    },
    /// The range reaches past the end of the chip, or an erase range is
    /// reversed (`from > to`). Nothing was changed.
    #[error(
        "flash access at {offset:#x} (+{len} bytes) is out of bounds of the {capacity}-byte chip"
    )]
    OutOfBounds {
        /// Start offset of the refused access.
        offset: u32,
        /// Length of the refused access in bytes.
        len: usize,
        /// Capacity of the chip in bytes.
        capacity: usize,
    },
    /// The chip has no power (after a cut or [`FlashChip::power_off`]).
    /// Nothing was read or changed; call [`FlashChip::power_on`].
    #[error("flash chip is powered off; hint: call power_on() after a power cut")]
    PoweredOff,
    /// Power was cut during this very operation; the report says where. The
    /// chip is now off.
    #[error("power was cut during a flash {:?} at {:#x}", .0.operation, .0.address)]
    PowerCut(CutReport),
}

impl NorFlashError for FlashError {
    fn kind(&self) -> NorFlashErrorKind {
        match self {
            Self::NotAligned { .. } => NorFlashErrorKind::NotAligned,
            Self::OutOfBounds { .. } => NorFlashErrorKind::OutOfBounds,
            Self::PoweredOff | Self::PowerCut(_) => NorFlashErrorKind::Other,
        }
    }
}

/// Why a chip could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FlashConfigError {
    /// The capacity is zero or not a whole number of erase sectors.
    #[error(
        "flash capacity {capacity_bytes} is not a positive multiple of the {erase_size}-byte sector; hint: use n * {erase_size}"
    )]
    CapacityNotSectors {
        /// The requested capacity in bytes.
        capacity_bytes: usize,
        /// The sector size it must be a multiple of.
        erase_size: usize,
    },
    /// The capacity does not fit the 32-bit address space of the trait.
    #[error("flash capacity {capacity_bytes} exceeds the 32-bit address space")]
    CapacityTooLarge {
        /// The requested capacity in bytes.
        capacity_bytes: usize,
    },
    /// The initial image length differs from the capacity.
    #[error(
        "flash image is {image_len} bytes, not a positive multiple of the {erase_size}-byte sector"
    )]
    ImageNotSectors {
        /// Length of the image given.
        image_len: usize,
        /// The sector size it must be a multiple of.
        erase_size: usize,
    },
}

/// Which kind of mutating operation a cut interrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlashOperation {
    /// A `write` (program).
    Program,
    /// An `erase`.
    Erase,
}

/// Where the next power cut happens. Positions count from the moment the plan
/// is armed with [`FlashChip::arm_power_cut`]; only mutating operations
/// (program and erase) and the bytes they touch count — a read changes
/// nothing, so a cut during it is the same as a cut just before the next
/// mutating operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CutPoint {
    /// Cut once this many more bytes have been programmed or erased. `0`
    /// cuts the next mutating operation before it touches anything.
    AfterBytes(u64),
    /// Cut during the `op_index`-th mutating operation from now (0 = the
    /// next one), after `after_bytes` of its bytes. If that operation has
    /// no more than `after_bytes` bytes, it completes, the chip loses power
    /// right after it, and the call reports the cut.
    AtOperation {
        /// Index of the mutating operation, counted from arming.
        op_index: u64,
        /// Bytes of that operation completed before the cut.
        after_bytes: u64,
    },
}

/// A power-cut plan: where, and what happens to the byte under the cut.
///
/// Rules of a cut, for a program of `data` at offset `o` cut after `b` bytes:
/// bytes `o .. o+b` are programmed (`old & data`), the rest are untouched,
/// and if `torn_byte` is set the byte at `o+b` is half-programmed: only the
/// bits of its low nibble that were to be cleared are cleared.
///
/// For an erase of `from..to` cut after `b` bytes: bytes `from .. from+b`
/// read `0xFF`, the rest are untouched, and if `torn_byte` is set the byte at
/// `from+b` has only its low nibble set to ones (`old | 0x0F`). Real parts
/// leave an interrupted sector in an undefined state; a clean erased prefix
/// followed by old data is the most dangerous plausible outcome, because it
/// can look valid to a reader that only checks headers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PowerCut {
    /// Where the cut happens.
    pub at: CutPoint,
    /// Whether the byte under the cut is left half-changed.
    pub torn_byte: bool,
}

impl PowerCut {
    /// Cut after `bytes` more bytes are programmed or erased, with a clean edge.
    pub const fn after_bytes(bytes: u64) -> Self {
        Self {
            at: CutPoint::AfterBytes(bytes),
            torn_byte: false,
        }
    }

    /// Cut during mutating operation `op_index` (0 = next), after
    /// `after_bytes` of it, with a clean edge.
    pub const fn at_operation(op_index: u64, after_bytes: u64) -> Self {
        Self {
            at: CutPoint::AtOperation {
                op_index,
                after_bytes,
            },
            torn_byte: false,
        }
    }

    /// The same plan with the byte under the cut left half-changed.
    pub const fn torn(self) -> Self {
        Self {
            torn_byte: true,
            ..self
        }
    }
}

/// What a power cut interrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CutReport {
    /// The kind of operation under the cut.
    pub operation: FlashOperation,
    /// First address the operation did not complete (the torn byte, if any).
    pub address: u32,
    /// Bytes of the operation that completed before the cut.
    pub bytes_done: u64,
}

/// Lifetime counters of the chip (they survive power cycles and clones).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FlashCounters {
    /// Successful read calls.
    pub reads: u64,
    /// Mutating calls (program + erase) that started, including a cut one.
    pub mutating_ops: u64,
    /// Program calls that started.
    pub programs: u64,
    /// Erase calls that started.
    pub erases: u64,
    /// Bytes programmed (fully) so far.
    pub bytes_programmed: u64,
    /// Bytes erased (fully) so far.
    pub bytes_erased: u64,
    /// Power cuts that happened (planned or by [`FlashChip::power_off`]).
    pub power_cuts: u64,
}

impl FlashCounters {
    /// Bytes programmed plus bytes erased: the unit of [`CutPoint::AfterBytes`].
    pub const fn bytes_mutated(&self) -> u64 {
        self.bytes_programmed + self.bytes_erased
    }
}

/// Armed plan, resolved to "cut when this lifetime byte/op count is reached".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ArmedCut {
    plan: PowerCut,
    bytes_at_arm: u64,
    ops_at_arm: u64,
}

/// A NOR flash chip of `WRITE_SIZE`-byte program words and `ERASE_SIZE`-byte
/// sectors. [`RobotFlash`] is the robot's part.
///
/// ```
/// use embedded_storage::nor_flash::{NorFlash, ReadNorFlash};
/// use emergent_twin::flash::{PowerCut, RobotFlash};
///
/// let mut chip = RobotFlash::new(2 * 4096)?;
/// chip.arm_power_cut(PowerCut::after_bytes(2));
/// assert!(chip.write(0, &[0, 0, 0, 0]).is_err());
/// assert_eq!(&chip.as_bytes()[..4], &[0, 0, 0xFF, 0xFF]);
/// chip.power_on();
/// let mut b = [0u8; 4];
/// chip.read(0, &mut b)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FlashChip<const WRITE_SIZE: usize = 4, const ERASE_SIZE: usize = 4096> {
    bytes: Vec<u8>,
    powered: bool,
    cut: Option<ArmedCut>,
    /// Set by an `AtOperation` plan whose operation was shorter than the
    /// planned offset: power dies right after it.
    die_after_current: bool,
    last_cut: Option<CutReport>,
    counters: FlashCounters,
}

/// The robot's flash part: 4-byte program words, 4 KiB sectors.
pub type RobotFlash = FlashChip<4, 4096>;

impl<const WRITE_SIZE: usize, const ERASE_SIZE: usize> FlashChip<WRITE_SIZE, ERASE_SIZE> {
    const GEOMETRY_OK: () = assert!(
        WRITE_SIZE > 0 && ERASE_SIZE > 0 && ERASE_SIZE.is_multiple_of(WRITE_SIZE),
        "ERASE_SIZE must be a positive multiple of a positive WRITE_SIZE"
    );

    /// A fresh, fully erased (`0xFF`), powered chip of `capacity_bytes`.
    ///
    /// # Errors
    /// [`FlashConfigError`] when the capacity is not a positive whole number of
    /// sectors or exceeds 4 GiB.
    pub fn new(capacity_bytes: usize) -> Result<Self, FlashConfigError> {
        #[allow(clippy::let_unit_value)]
        let () = Self::GEOMETRY_OK;
        if capacity_bytes == 0 || !capacity_bytes.is_multiple_of(ERASE_SIZE) {
            return Err(FlashConfigError::CapacityNotSectors {
                capacity_bytes,
                erase_size: ERASE_SIZE,
            });
        }
        if u32::try_from(capacity_bytes).is_err() {
            return Err(FlashConfigError::CapacityTooLarge { capacity_bytes });
        }
        Ok(Self {
            bytes: vec![0xFF; capacity_bytes],
            powered: true,
            cut: None,
            die_after_current: false,
            last_cut: None,
            counters: FlashCounters::default(),
        })
    }

    /// A powered chip holding `image` (e.g. a dump of a real part).
    ///
    /// # Errors
    /// [`FlashConfigError`] when the image is not a whole number of sectors or
    /// exceeds 4 GiB.
    pub fn from_image(image: &[u8]) -> Result<Self, FlashConfigError> {
        if image.is_empty() || !image.len().is_multiple_of(ERASE_SIZE) {
            return Err(FlashConfigError::ImageNotSectors {
                image_len: image.len(),
                erase_size: ERASE_SIZE,
            });
        }
        let mut chip = Self::new(image.len())?;
        chip.bytes.copy_from_slice(image);
        Ok(chip)
    }

    /// The raw contents, whether powered or not (a test's logic analyser).
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The raw contents for a test to corrupt on purpose (bypasses NOR rules
    /// and counters).
    pub fn as_bytes_mut(&mut self) -> &mut [u8] {
        &mut self.bytes
    }

    /// Whether the chip has power.
    pub const fn is_powered(&self) -> bool {
        self.powered
    }

    /// Restore power. Contents are as the last operation left them. Does not
    /// disarm a plan that has not fired yet.
    pub fn power_on(&mut self) {
        self.powered = true;
    }

    /// Remove power between operations (a brownout of the whole robot).
    pub fn power_off(&mut self) {
        if self.powered {
            self.powered = false;
            self.counters.power_cuts += 1;
        }
    }

    /// Arm a power cut; replaces any plan not yet fired.
    pub fn arm_power_cut(&mut self, plan: PowerCut) {
        self.cut = Some(ArmedCut {
            plan,
            bytes_at_arm: self.counters.bytes_mutated(),
            ops_at_arm: self.counters.mutating_ops,
        });
        self.die_after_current = false;
    }

    /// Drop the armed plan, if any. Returns whether one was armed.
    pub fn disarm_power_cut(&mut self) -> bool {
        self.cut.take().is_some()
    }

    /// Whether a plan is armed and has not fired yet.
    pub const fn power_cut_armed(&self) -> bool {
        self.cut.is_some()
    }

    /// The last planned cut that fired, if any.
    pub const fn last_cut(&self) -> Option<CutReport> {
        self.last_cut
    }

    /// Lifetime counters. For a sweep: run fault-free, take
    /// `after.bytes_mutated() - before.bytes_mutated()` as the number of cut
    /// points (`AfterBytes(0 ..= total)`, where `total` itself never fires).
    pub const fn counters(&self) -> FlashCounters {
        self.counters
    }

    fn check_range(&self, offset: u32, len: usize, align: usize) -> Result<usize, FlashError> {
        let start = offset as usize;
        let capacity = self.bytes.len();
        if len > capacity || start > capacity - len {
            return Err(FlashError::OutOfBounds {
                offset,
                len,
                capacity,
            });
        }
        if !start.is_multiple_of(align) || !len.is_multiple_of(align) {
            return Err(FlashError::NotAligned { offset, len, align });
        }
        Ok(start)
    }

    /// How many bytes of an operation of `len` bytes may complete before the
    /// armed plan fires; `None` when it does not fire inside this operation.
    fn bytes_before_cut(&mut self, len: usize) -> Option<u64> {
        let armed = self.cut?;
        let len = len as u64;
        match armed.plan.at {
            CutPoint::AfterBytes(n) => {
                let done = self.counters.bytes_mutated() - armed.bytes_at_arm;
                let left = n.saturating_sub(done);
                (left < len || left == 0).then_some(left)
            }
            CutPoint::AtOperation {
                op_index,
                after_bytes,
            } => {
                let this_op = self.counters.mutating_ops - armed.ops_at_arm;
                if this_op != op_index {
                    return None;
                }
                if after_bytes < len {
                    Some(after_bytes)
                } else {
                    self.die_after_current = true;
                    None
                }
            }
        }
    }

    /// Power dies: record, disarm, switch off.
    fn fire_cut(&mut self, operation: FlashOperation, address: u32, bytes_done: u64) -> FlashError {
        let report = CutReport {
            operation,
            address,
            bytes_done,
        };
        self.cut = None;
        self.die_after_current = false;
        self.last_cut = Some(report);
        self.powered = false;
        self.counters.power_cuts += 1;
        FlashError::PowerCut(report)
    }

    /// An `AtOperation` plan aimed past the end of an operation fires at its end.
    fn finish_op(
        &mut self,
        operation: FlashOperation,
        end: u32,
        len: usize,
    ) -> Result<(), FlashError> {
        if self.die_after_current {
            return Err(self.fire_cut(operation, end, len as u64));
        }
        Ok(())
    }

    /// Native program: clear bits so that each byte becomes `old & data`.
    ///
    /// # Errors
    /// See [`FlashError`]; on `PowerCut` the prefix before the cut is programmed.
    pub fn program(&mut self, offset: u32, data: &[u8]) -> Result<(), FlashError> {
        if !self.powered {
            return Err(FlashError::PoweredOff);
        }
        let start = self.check_range(offset, data.len(), WRITE_SIZE)?;
        let cut = self.bytes_before_cut(data.len());
        self.counters.mutating_ops += 1;
        self.counters.programs += 1;
        // `cut` < data.len() (or 0 with empty data), so the index math holds.
        let done = cut.map_or(data.len(), |b| b as usize);
        for (cell, &d) in self.bytes[start..start + done].iter_mut().zip(data) {
            *cell &= d;
        }
        self.counters.bytes_programmed += done as u64;
        let end = offset.saturating_add(u32::try_from(done).unwrap_or(u32::MAX));
        if cut.is_some() {
            if let (true, Some(&d)) = (self.cut.is_some_and(|c| c.plan.torn_byte), data.get(done)) {
                // Half-programmed: only the low nibble's to-be-cleared bits went.
                self.bytes[start + done] &= d | 0xF0;
            }
            return Err(self.fire_cut(FlashOperation::Program, end, done as u64));
        }
        self.finish_op(FlashOperation::Program, end, done)
    }

    /// Native erase of whole sectors `from..to` (`to` exclusive) to `0xFF`.
    ///
    /// # Errors
    /// See [`FlashError`]; on `PowerCut` an erased prefix is left.
    pub fn erase_range(&mut self, from: u32, to: u32) -> Result<(), FlashError> {
        if !self.powered {
            return Err(FlashError::PoweredOff);
        }
        if from > to {
            return Err(FlashError::OutOfBounds {
                offset: from,
                len: 0,
                capacity: self.bytes.len(),
            });
        }
        let len = (to - from) as usize;
        let start = self.check_range(from, len, ERASE_SIZE)?;
        let cut = self.bytes_before_cut(len);
        self.counters.mutating_ops += 1;
        self.counters.erases += 1;
        let done = cut.map_or(len, |b| b as usize);
        self.bytes[start..start + done].fill(0xFF);
        self.counters.bytes_erased += done as u64;
        let end = from.saturating_add(u32::try_from(done).unwrap_or(u32::MAX));
        if cut.is_some() {
            if self.cut.is_some_and(|c| c.plan.torn_byte) && done < len {
                self.bytes[start + done] |= 0x0F;
            }
            return Err(self.fire_cut(FlashOperation::Erase, end, done as u64));
        }
        self.finish_op(FlashOperation::Erase, end, done)
    }

    /// Native read.
    ///
    /// # Errors
    /// [`FlashError::PoweredOff`] or [`FlashError::OutOfBounds`].
    pub fn read_into(&mut self, offset: u32, out: &mut [u8]) -> Result<(), FlashError> {
        if !self.powered {
            return Err(FlashError::PoweredOff);
        }
        let start = self.check_range(offset, out.len(), 1)?;
        out.copy_from_slice(&self.bytes[start..start + out.len()]);
        self.counters.reads += 1;
        Ok(())
    }
}

impl<const W: usize, const E: usize> ErrorType for FlashChip<W, E> {
    type Error = FlashError;
}

impl<const W: usize, const E: usize> ReadNorFlash for FlashChip<W, E> {
    const READ_SIZE: usize = 1;

    fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
        self.read_into(offset, bytes)
    }

    fn capacity(&self) -> usize {
        self.bytes.len()
    }
}

impl<const W: usize, const E: usize> NorFlash for FlashChip<W, E> {
    const WRITE_SIZE: usize = W;
    const ERASE_SIZE: usize = E;

    fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
        self.erase_range(from, to)
    }

    fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
        self.program(offset, bytes)
    }
}

/// Programming is `old & data`, so repeated writes of a word are well defined.
impl<const W: usize, const E: usize> MultiwriteNorFlash for FlashChip<W, E> {}

#[cfg(test)]
mod tests {
    use super::*;

    const SECTOR: usize = 4096;

    fn chip() -> RobotFlash {
        match RobotFlash::new(4 * SECTOR) {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn a_fresh_chip_reads_all_ones() {
        let mut c = chip();
        let mut b = [0u8; 16];
        assert_eq!(c.read(100, &mut b), Ok(()));
        assert_eq!(b, [0xFF; 16]);
    }

    #[test]
    fn program_cannot_set_bits() {
        let mut c = chip();
        assert_eq!(c.write(0, &[0x0F, 0xF0, 0x00, 0xAA]), Ok(()));
        assert_eq!(c.write(0, &[0xFF, 0xFF, 0xFF, 0x55]), Ok(()));
        assert_eq!(&c.as_bytes()[..4], &[0x0F, 0xF0, 0x00, 0x00]);
    }

    #[test]
    fn erase_restores_ff_in_whole_sectors_only() {
        let mut c = chip();
        assert_eq!(c.write(0, &[0; 8]), Ok(()));
        assert_eq!(c.write(SECTOR as u32, &[0; 8]), Ok(()));
        assert_eq!(c.erase(0, SECTOR as u32), Ok(()));
        assert_eq!(&c.as_bytes()[..8], &[0xFF; 8]);
        assert_eq!(&c.as_bytes()[SECTOR..SECTOR + 8], &[0; 8]);
    }

    #[test]
    fn misaligned_writes_and_erases_error_and_change_nothing() {
        let mut c = chip();
        let before = c.clone();
        assert_eq!(
            c.write(2, &[0; 4]).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::NotAligned)
        );
        assert_eq!(
            c.write(0, &[0; 3]).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::NotAligned)
        );
        assert_eq!(
            c.erase(1, SECTOR as u32).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::NotAligned)
        );
        assert_eq!(
            c.erase(0, 100).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::NotAligned)
        );
        assert_eq!(c, before);
    }

    #[test]
    fn out_of_bounds_accesses_error_without_panicking() {
        let mut c = chip();
        let cap = c.capacity() as u32;
        let mut b = [0u8; 8];
        assert_eq!(
            c.read(cap - 4, &mut b).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::OutOfBounds)
        );
        assert_eq!(
            c.read(u32::MAX, &mut b).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::OutOfBounds)
        );
        assert_eq!(
            c.write(cap, &[0; 4]).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::OutOfBounds)
        );
        assert_eq!(
            c.erase(0, cap + SECTOR as u32).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::OutOfBounds)
        );
        assert_eq!(
            c.erase(SECTOR as u32, 0).map_err(|e| e.kind()),
            Err(NorFlashErrorKind::OutOfBounds)
        );
    }

    #[test]
    fn a_bad_capacity_is_a_config_error() {
        assert!(RobotFlash::new(0).is_err());
        assert!(RobotFlash::new(SECTOR + 1).is_err());
        assert!(RobotFlash::from_image(&[0xFF; 10]).is_err());
        assert!(RobotFlash::from_image(&[0xAB; SECTOR]).is_ok());
    }

    #[test]
    fn a_cut_mid_program_leaves_a_programmed_prefix_and_the_rest_untouched() {
        let mut c = chip();
        c.arm_power_cut(PowerCut::after_bytes(5));
        let r = c.write(8, &[0u8; 12]);
        assert!(matches!(
            r,
            Err(FlashError::PowerCut(CutReport {
                operation: FlashOperation::Program,
                address: 13,
                bytes_done: 5
            }))
        ));
        assert_eq!(&c.as_bytes()[8..13], &[0; 5]);
        assert_eq!(&c.as_bytes()[13..20], &[0xFF; 7]);
        assert!(!c.is_powered());
    }

    #[test]
    fn a_torn_cut_half_programs_the_byte_under_it() {
        let mut c = chip();
        c.arm_power_cut(PowerCut::at_operation(0, 2).torn());
        assert!(c.write(0, &[0x00; 4]).is_err());
        assert_eq!(&c.as_bytes()[..4], &[0x00, 0x00, 0xF0, 0xFF]);
    }

    #[test]
    fn a_cut_mid_erase_leaves_an_erased_prefix() {
        let mut c = chip();
        assert_eq!(c.write(0, &[0u8; 2 * SECTOR]), Ok(()));
        c.arm_power_cut(PowerCut::at_operation(0, 100).torn());
        assert!(matches!(
            c.erase(0, 2 * SECTOR as u32),
            Err(FlashError::PowerCut(_))
        ));
        assert!(c.as_bytes()[..100].iter().all(|&b| b == 0xFF));
        assert_eq!(c.as_bytes()[100], 0x0F);
        assert!(c.as_bytes()[101..2 * SECTOR].iter().all(|&b| b == 0));
    }

    #[test]
    fn operations_fail_while_off_and_contents_persist_across_power_cycles() {
        let mut c = chip();
        assert_eq!(c.write(0, &[1, 2, 3, 4]), Ok(()));
        c.power_off();
        let snapshot = c.as_bytes().to_vec();
        let mut b = [0u8; 4];
        assert_eq!(c.read(0, &mut b), Err(FlashError::PoweredOff));
        assert_eq!(c.write(4, &[0; 4]), Err(FlashError::PoweredOff));
        assert_eq!(c.erase(0, SECTOR as u32), Err(FlashError::PoweredOff));
        assert_eq!(c.as_bytes(), &snapshot[..]);
        c.power_on();
        assert_eq!(c.read(0, &mut b), Ok(()));
        assert_eq!(b, [1, 2, 3, 4]);
    }

    #[test]
    fn a_cut_at_zero_bytes_stops_the_next_operation_before_it_touches_anything() {
        let mut c = chip();
        let before = c.as_bytes().to_vec();
        c.arm_power_cut(PowerCut::after_bytes(0));
        let mut b = [0u8; 4];
        assert_eq!(c.read(0, &mut b), Ok(()), "reads are not cut points");
        assert!(matches!(c.write(0, &[0; 4]), Err(FlashError::PowerCut(_))));
        assert_eq!(c.as_bytes(), &before[..]);
    }

    #[test]
    fn an_operation_cut_aimed_past_its_end_completes_it_then_kills_power() {
        let mut c = chip();
        c.arm_power_cut(PowerCut::at_operation(1, 999));
        assert_eq!(c.write(0, &[0; 4]), Ok(()));
        assert!(matches!(c.write(4, &[0; 4]), Err(FlashError::PowerCut(_))));
        assert_eq!(&c.as_bytes()[..8], &[0; 8]);
        assert_eq!(c.write(8, &[0; 4]), Err(FlashError::PoweredOff));
    }

    /// A sweep over every cut point of a small erase+program sequence: the
    /// total from a fault-free run bounds the sweep, every cut below it fires,
    /// the one at it does not.
    #[test]
    fn every_cut_point_of_a_fault_free_run_can_be_swept() {
        fn run(c: &mut FlashChip<4, 64>) -> Result<(), FlashError> {
            c.erase(0, 128)?;
            c.write(0, &[0x12; 16])?;
            c.write(64, &[0x34; 8])
        }
        let fresh = match FlashChip::<4, 64>::new(256) {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        };
        let mut clean = fresh.clone();
        assert_eq!(run(&mut clean), Ok(()));
        let total = clean.counters().bytes_mutated() - fresh.counters().bytes_mutated();
        assert_eq!(total, 128 + 16 + 8);
        for n in 0..=total {
            let mut c = fresh.clone();
            c.arm_power_cut(PowerCut::after_bytes(n));
            let r = run(&mut c);
            assert_eq!(r.is_err(), n < total, "cut point {n}");
            assert_eq!(c.counters().bytes_mutated(), n.min(total));
        }
    }
}
