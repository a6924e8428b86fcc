//! VL53L1X-class time-of-flight range sensor over I²C: range in mm and a
//! range status.
//!
//! The register subset and its semantics follow ST's VL53L1X Ultra Lite
//! Driver (ULD, STSW-IMG009) and datasheet DS12385. Registers have 16-bit
//! indices sent most significant byte first; multi-byte values are
//! big-endian. The subset used here:
//!
//! | index  | ULD name                                          | use                         |
//! |--------|---------------------------------------------------|-----------------------------|
//! | 0x0001 | I2C_SLAVE__DEVICE_ADDRESS                         | move the sensor off 0x29    |
//! | 0x0030 | GPIO_HV_MUX__CTRL                                 | bit 4: interrupt polarity   |
//! | 0x0031 | GPIO__TIO_HV_STATUS                               | bit 0: data ready           |
//! | 0x0086 | SYSTEM__INTERRUPT_CLEAR                           | write 0x01 after each read  |
//! | 0x0087 | SYSTEM__MODE_START                                | 0x40 start, 0x00 stop       |
//! | 0x0089 | RESULT__RANGE_STATUS                              | bits 4..0: raw status       |
//! | 0x0096 | RESULT__FINAL_CROSSTALK_CORRECTED_RANGE_MM_SD0    | range, mm                   |
//! | 0x010F | IDENTIFICATION__MODEL_ID (+ 0x0110 module type)   | reads 0xEACC as a word      |
//!
//! Like the ULD's `GetResult`, a sample is one burst read from 0x0089, in
//! which the range sits at offset 0x0096 − 0x0089 = 13.
//!
//! Not covered, honestly: the ULD's `SensorInit` writes ST's 91-byte
//! default configuration to 0x002D..=0x0087 before the first ranging, and
//! tunes timing budget and distance mode through further registers. This
//! driver does not carry that blob; on real hardware the board loads it with
//! [`Tof::write_block`] (the rig's virtual sensor needs none of it).
//!
//! What it must not know: where the sensor is mounted, or what a range
//! means to the body.
//!
//! Invariants:
//! - any status byte decodes to a [`RangeStatus`] (unknown codes are kept
//!   as [`RangeStatus::Other`]), any range word to a `u16`;
//! - [`Tof::poll`] clears the interrupt only after a successful read, so a
//!   failed read is retried on the next poll rather than lost silently.

use crate::board::register;
use embedded_hal::i2c::{ErrorKind, I2c};

/// The VL53L1X register subset (ULD names).
pub mod regs {
    /// 7-bit address at power-up.
    pub const DEFAULT_ADDRESS: u8 = 0x29;

    /// Holds the 7-bit I²C address.
    pub const I2C_SLAVE_DEVICE_ADDRESS: u16 = 0x0001;
    /// Interrupt pin configuration; bit 4 set means active low.
    pub const GPIO_HV_MUX_CTRL: u16 = 0x0030;
    /// Bit 4 of GPIO_HV_MUX_CTRL: interrupt active low.
    pub const GPIO_HV_MUX_ACTIVE_LOW: u8 = 1 << 4;
    /// Interrupt status; bit 0 equals the interrupt polarity when data is ready.
    pub const GPIO_TIO_HV_STATUS: u16 = 0x0031;
    /// Write [`INTERRUPT_CLEAR_RANGE`] to acknowledge a sample.
    pub const SYSTEM_INTERRUPT_CLEAR: u16 = 0x0086;
    /// Value that clears the range interrupt.
    pub const INTERRUPT_CLEAR_RANGE: u8 = 0x01;
    /// Starts and stops continuous ranging.
    pub const SYSTEM_MODE_START: u16 = 0x0087;
    /// SYSTEM_MODE_START value: start continuous ranging.
    pub const MODE_START_RANGING: u8 = 0x40;
    /// SYSTEM_MODE_START value: stop.
    pub const MODE_STOP: u8 = 0x00;
    /// Raw range status in bits 4..0.
    pub const RESULT_RANGE_STATUS: u16 = 0x0089;
    /// Mask of the raw status bits.
    pub const RANGE_STATUS_MASK: u8 = 0x1F;
    /// Final crosstalk-corrected range, mm, big-endian.
    pub const RESULT_RANGE_MM: u16 = 0x0096;
    /// Model id (0xEA) followed by module type (0xCC).
    pub const IDENTIFICATION_MODEL_ID: u16 = 0x010F;
    /// The word read at IDENTIFICATION_MODEL_ID on a VL53L1X.
    pub const MODEL_ID_VALUE: u16 = 0xEACC;

    /// Bytes of the result burst from RESULT_RANGE_STATUS through the range.
    pub const RESULT_BURST_LEN: usize = (RESULT_RANGE_MM - RESULT_RANGE_STATUS) as usize + 2;
    /// Offset of the range within the result burst.
    pub const RESULT_RANGE_OFFSET: usize = (RESULT_RANGE_MM - RESULT_RANGE_STATUS) as usize;

    /// The ULD's `status_rtn` table: raw status (bits 4..0) → ULD range
    /// status; 255 means "no meaningful status".
    pub const STATUS_RTN: [u8; 24] = [
        255, 255, 255, 5, 2, 4, 1, 7, 3, 0, 255, 255, 9, 13, 255, 255, 255, 255, 10, 6, 255, 255,
        11, 12,
    ];

    /// Longest range the part reports in long distance mode, mm.
    pub const MAX_RANGE_MM: u16 = 4000;
}

/// The ULD range status of one sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RangeStatus {
    /// 0: valid range.
    Valid,
    /// 1: sigma (repeatability) above threshold; a warning.
    SigmaFail,
    /// 2: signal below threshold; a warning.
    SignalFail,
    /// 3: target below minimum range, value clipped.
    MinRangeClipped,
    /// 4: phase out of bounds: nothing detected in range.
    OutOfBounds,
    /// 5: hardware or VCSEL failure.
    HardwareFail,
    /// 7: wrapped target: the value aliases a farther target.
    WrapTarget,
    /// Any other ULD status (6, 9..13, 255 for unmapped raw codes).
    Other(u8),
}

impl RangeStatus {
    /// Decodes RESULT__RANGE_STATUS as the ULD does: mask bits 4..0, map
    /// through `status_rtn`; raw codes ≥ 24 pass through unmapped.
    pub fn from_register(raw: u8) -> Self {
        let raw = raw & regs::RANGE_STATUS_MASK;
        let uld = regs::STATUS_RTN
            .get(usize::from(raw))
            .copied()
            .unwrap_or(raw);
        match uld {
            0 => Self::Valid,
            1 => Self::SigmaFail,
            2 => Self::SignalFail,
            3 => Self::MinRangeClipped,
            4 => Self::OutOfBounds,
            5 => Self::HardwareFail,
            7 => Self::WrapTarget,
            other => Self::Other(other),
        }
    }

    /// True when the range value means a real target (valid, or one of the
    /// ULD's warnings).
    pub const fn is_usable(self) -> bool {
        matches!(
            self,
            Self::Valid | Self::SigmaFail | Self::SignalFail | Self::MinRangeClipped
        )
    }
}

/// One ranging result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Range {
    /// Range in mm, as the sensor reported it.
    pub mm: u16,
    /// What the sensor thinks of it.
    pub status: RangeStatus,
}

impl Range {
    /// The range if it is usable, otherwise `no_target_mm` (typically the
    /// sensor's maximum range: nothing seen means open space). Never above
    /// `no_target_mm` either, so the channel's range holds.
    pub const fn mm_or(&self, no_target_mm: u16) -> u16 {
        if self.status.is_usable() && self.mm < no_target_mm {
            self.mm
        } else {
            no_target_mm
        }
    }
}

/// What a driver operation failed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TofError<E> {
    /// The I²C transaction failed.
    Bus(E),
    /// The model id word was not 0xEACC.
    WrongDevice {
        /// The word read at 0x010F.
        found: u16,
    },
    /// A block write would run past register 0xFFFF.
    BlockOutOfRange,
}

impl<E: embedded_hal::i2c::Error> TofError<E> {
    /// The embedded-hal error kind behind this error; device-level errors
    /// are [`ErrorKind::Other`].
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Bus(e) => e.kind(),
            Self::WrongDevice { .. } | Self::BlockOutOfRange => ErrorKind::Other,
        }
    }
}

/// Largest data chunk of one [`Tof::write_block`] transaction.
pub const BLOCK_CHUNK: usize = 32;

/// A VL53L1X on an I²C bus.
#[derive(Debug)]
pub struct Tof<I> {
    i2c: I,
    address: u8,
    active_high: bool,
}

impl<I: I2c> Tof<I> {
    /// A driver for the sensor at `address`, assuming the default
    /// active-high interrupt until [`sync_interrupt_polarity`](Self::sync_interrupt_polarity)
    /// says otherwise. Touches no bus.
    pub fn new(i2c: I, address: u8) -> Self {
        Self {
            i2c,
            address,
            active_high: true,
        }
    }

    /// The 7-bit address in use.
    pub fn address(&self) -> u8 {
        self.address
    }

    fn read_u8(&mut self, reg: u16) -> Result<u8, TofError<I::Error>> {
        let mut b = [0u8; 1];
        register::read16(&mut self.i2c, self.address, reg, &mut b).map_err(TofError::Bus)?;
        Ok(b[0])
    }

    fn write_u8(&mut self, reg: u16, value: u8) -> Result<(), TofError<I::Error>> {
        register::write16_u8(&mut self.i2c, self.address, reg, value).map_err(TofError::Bus)
    }

    /// Reads the model id word at 0x010F.
    pub fn model_id(&mut self) -> Result<u16, TofError<I::Error>> {
        let mut b = [0u8; 2];
        register::read16(
            &mut self.i2c,
            self.address,
            regs::IDENTIFICATION_MODEL_ID,
            &mut b,
        )
        .map_err(TofError::Bus)?;
        Ok(u16::from_be_bytes(b))
    }

    /// Checks that a VL53L1X answers.
    pub fn verify(&mut self) -> Result<(), TofError<I::Error>> {
        match self.model_id()? {
            regs::MODEL_ID_VALUE => Ok(()),
            found => Err(TofError::WrongDevice { found }),
        }
    }

    /// Moves the sensor to a new 7-bit address (one sensor at a time, the
    /// others held in reset by XSHUT); the driver follows it.
    pub fn set_address(&mut self, new_address: u8) -> Result<(), TofError<I::Error>> {
        self.write_u8(regs::I2C_SLAVE_DEVICE_ADDRESS, new_address & 0x7F)?;
        self.address = new_address & 0x7F;
        Ok(())
    }

    /// Writes `data` to consecutive registers from `start`, in chunks of at
    /// most [`BLOCK_CHUNK`] bytes (for the ST default configuration).
    pub fn write_block(&mut self, start: u16, data: &[u8]) -> Result<(), TofError<I::Error>> {
        if usize::from(start) + data.len() > 0x1_0000 {
            return Err(TofError::BlockOutOfRange);
        }
        let mut buf = [0u8; 2 + BLOCK_CHUNK];
        let mut reg = start;
        for chunk in data.chunks(BLOCK_CHUNK) {
            buf[..2].copy_from_slice(&reg.to_be_bytes());
            buf[2..2 + chunk.len()].copy_from_slice(chunk);
            self.i2c
                .write(self.address, &buf[..2 + chunk.len()])
                .map_err(TofError::Bus)?;
            // Bounded by the check above; wrapping only after the last chunk.
            reg = reg.wrapping_add(chunk.len() as u16);
        }
        Ok(())
    }

    /// Reads the interrupt polarity (GPIO_HV_MUX__CTRL bit 4) so
    /// [`data_ready`](Self::data_ready) compares against the right level.
    pub fn sync_interrupt_polarity(&mut self) -> Result<(), TofError<I::Error>> {
        let ctrl = self.read_u8(regs::GPIO_HV_MUX_CTRL)?;
        self.active_high = ctrl & regs::GPIO_HV_MUX_ACTIVE_LOW == 0;
        Ok(())
    }

    /// Starts continuous ranging.
    pub fn start_ranging(&mut self) -> Result<(), TofError<I::Error>> {
        self.write_u8(regs::SYSTEM_MODE_START, regs::MODE_START_RANGING)
    }

    /// Stops ranging.
    pub fn stop_ranging(&mut self) -> Result<(), TofError<I::Error>> {
        self.write_u8(regs::SYSTEM_MODE_START, regs::MODE_STOP)
    }

    /// True when a new sample waits (TIO_HV_STATUS bit 0 at the interrupt's
    /// active level).
    pub fn data_ready(&mut self) -> Result<bool, TofError<I::Error>> {
        let status = self.read_u8(regs::GPIO_TIO_HV_STATUS)?;
        Ok((status & 1 == 1) == self.active_high)
    }

    /// Acknowledges the current sample so the next one can arrive.
    pub fn clear_interrupt(&mut self) -> Result<(), TofError<I::Error>> {
        self.write_u8(regs::SYSTEM_INTERRUPT_CLEAR, regs::INTERRUPT_CLEAR_RANGE)
    }

    /// Reads the current result: one burst from RESULT__RANGE_STATUS through
    /// the range word. Does not clear the interrupt.
    pub fn read_range(&mut self) -> Result<Range, TofError<I::Error>> {
        let mut b = [0u8; regs::RESULT_BURST_LEN];
        register::read16(
            &mut self.i2c,
            self.address,
            regs::RESULT_RANGE_STATUS,
            &mut b,
        )
        .map_err(TofError::Bus)?;
        let off = regs::RESULT_RANGE_OFFSET;
        Ok(Range {
            mm: u16::from_be_bytes([b[off], b[off + 1]]),
            status: RangeStatus::from_register(b[0]),
        })
    }

    /// Once per tick: `Some(range)` if a new sample was ready (then read and
    /// acknowledged), `None` if not.
    pub fn poll(&mut self) -> Result<Option<Range>, TofError<I::Error>> {
        if !self.data_ready()? {
            return Ok(None);
        }
        let range = self.read_range()?;
        self.clear_interrupt()?;
        Ok(Some(range))
    }

    /// Gives the bus back.
    pub fn release(self) -> I {
        self.i2c
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};
    use std::{vec, vec::Vec};

    const ADDR: u8 = 0x29;

    /// A result burst from 0x0089: status at 0x0089, range at 0x0096/0x0097.
    fn burst(status: u8, mm: u16) -> Vec<u8> {
        let mut b = vec![0u8; 15];
        b[0] = status;
        b[0x0096 - 0x0089] = (mm >> 8) as u8;
        b[0x0097 - 0x0089] = mm as u8;
        b
    }

    #[test]
    fn model_id_is_a_big_endian_word_at_0x010f() {
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x01, 0x0F], vec![0xEA, 0xCC]),
            T::write_read(ADDR, vec![0x01, 0x0F], vec![0xEE, 0xAA]),
        ]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.verify(), Ok(()));
        assert_eq!(tof.verify(), Err(TofError::WrongDevice { found: 0xEEAA }));
        i2c.done();
    }

    #[test]
    fn start_and_stop_write_the_mode_register() {
        let mut i2c = Mock::new(&[
            T::write(ADDR, vec![0x00, 0x87, 0x40]),
            T::write(ADDR, vec![0x00, 0x87, 0x00]),
        ]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.start_ranging(), Ok(()));
        assert_eq!(tof.stop_ranging(), Ok(()));
        i2c.done();
    }

    #[test]
    fn poll_reads_status_and_range_then_clears_the_interrupt() {
        // Raw status 9 is the ULD's "range valid" (status_rtn[9] = 0).
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x00, 0x31], vec![0x03]),
            T::write_read(ADDR, vec![0x00, 0x89], burst(0x09, 1234)),
            T::write(ADDR, vec![0x00, 0x86, 0x01]),
        ]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(
            tof.poll(),
            Ok(Some(Range {
                mm: 1234,
                status: RangeStatus::Valid
            }))
        );
        i2c.done();
    }

    #[test]
    fn poll_without_data_ready_reads_nothing_else() {
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x00, 0x31], vec![0x02])]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.poll(), Ok(None));
        i2c.done();
    }

    #[test]
    fn an_active_low_interrupt_inverts_data_ready() {
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x00, 0x30], vec![0x11]),
            T::write_read(ADDR, vec![0x00, 0x31], vec![0x00]),
            T::write_read(ADDR, vec![0x00, 0x31], vec![0x01]),
        ]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.sync_interrupt_polarity(), Ok(()));
        assert_eq!(tof.data_ready(), Ok(true));
        assert_eq!(tof.data_ready(), Ok(false));
        i2c.done();
    }

    #[test]
    fn a_failed_read_leaves_the_interrupt_pending() {
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x00, 0x31], vec![0x01]),
            T::write_read(ADDR, vec![0x00, 0x89], burst(0, 0))
                .with_error(ErrorKind::ArbitrationLoss),
        ]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.poll(), Err(TofError::Bus(ErrorKind::ArbitrationLoss)));
        i2c.done();
    }

    #[test]
    fn raw_statuses_map_through_the_uld_table() {
        assert_eq!(RangeStatus::from_register(9), RangeStatus::Valid);
        assert_eq!(RangeStatus::from_register(6), RangeStatus::SigmaFail);
        assert_eq!(RangeStatus::from_register(4), RangeStatus::SignalFail);
        assert_eq!(RangeStatus::from_register(8), RangeStatus::MinRangeClipped);
        assert_eq!(RangeStatus::from_register(5), RangeStatus::OutOfBounds);
        assert_eq!(RangeStatus::from_register(3), RangeStatus::HardwareFail);
        assert_eq!(RangeStatus::from_register(7), RangeStatus::WrapTarget);
        assert_eq!(RangeStatus::from_register(0), RangeStatus::Other(255));
        // Bits 7..5 are not status: 0xE9 is raw 9.
        assert_eq!(RangeStatus::from_register(0xE9), RangeStatus::Valid);
        // Raw codes past the table pass through.
        assert_eq!(RangeStatus::from_register(0x1F), RangeStatus::Other(31));
        for raw in 0..=u8::MAX {
            let _ = RangeStatus::from_register(raw);
        }
    }

    #[test]
    fn unusable_ranges_read_as_open_space_and_never_exceed_it() {
        let far = regs::MAX_RANGE_MM;
        let r = |mm, status| Range { mm, status }.mm_or(far);
        assert_eq!(r(850, RangeStatus::Valid), 850);
        assert_eq!(r(850, RangeStatus::SigmaFail), 850);
        assert_eq!(r(12, RangeStatus::OutOfBounds), far);
        assert_eq!(r(12, RangeStatus::WrapTarget), far);
        assert_eq!(r(u16::MAX, RangeStatus::Valid), far);
    }

    #[test]
    fn set_address_writes_the_seven_bit_address_and_follows_it() {
        let mut i2c = Mock::new(&[
            T::write(ADDR, vec![0x00, 0x01, 0x30]),
            T::write_read(0x30, vec![0x01, 0x0F], vec![0xEA, 0xCC]),
        ]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.set_address(0x30), Ok(()));
        assert_eq!(tof.verify(), Ok(()));
        i2c.done();
    }

    #[test]
    fn block_writes_are_chunked_with_their_start_index() {
        let data: Vec<u8> = (0..40).collect();
        let mut first = vec![0x00, 0x2D];
        first.extend(0..32);
        let mut second = vec![0x00, 0x4D];
        second.extend(32..40);
        let mut i2c = Mock::new(&[T::write(ADDR, first), T::write(ADDR, second)]);
        let mut tof = Tof::new(i2c.clone(), ADDR);
        assert_eq!(tof.write_block(0x002D, &data), Ok(()));
        assert_eq!(
            tof.write_block(0xFFFF, &[1, 2]),
            Err(TofError::BlockOutOfRange)
        );
        i2c.done();
    }
}
