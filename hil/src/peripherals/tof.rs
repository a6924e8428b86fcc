//! A virtual VL53L1X time-of-flight sensor: the firmware driver's register
//! subset ([`regs`]) answering from a presented range.
//!
//! Behaviour, from ST's ULD and datasheet DS12385:
//! - powers up at [`regs::DEFAULT_ADDRESS`] (0x29); a write to
//!   I2C_SLAVE__DEVICE_ADDRESS moves it, effective after the stop, as the
//!   driver's `set_address` expects;
//! - XSHUT low holds it in reset: it does not acknowledge, and releasing
//!   XSHUT brings it back at 0x29 (the address is volatile). The rig uses
//!   this to give three sensors distinct addresses the way a board does,
//!   one at a time;
//! - IDENTIFICATION__MODEL_ID reads 0xEACC;
//! - ranging runs only after SYSTEM__MODE_START = 0x40; each presented
//!   range is then one completed measurement: GPIO__TIO_HV_STATUS bit 0
//!   goes to the interrupt's active level (GPIO_HV_MUX__CTRL bit 4 clear =
//!   active high, the power-on value) until SYSTEM__INTERRUPT_CLEAR;
//! - a result is RESULT__RANGE_STATUS (raw 9, the ULD's "valid", or raw 5,
//!   "out of bounds", for no target) and the range word in mm at 0x0096;
//! - a range beyond [`regs::MAX_RANGE_MM`] is reported as no target (status
//!   out of bounds, range word at the maximum).
//!
//! What it must not know: the twin's ray casts, its mount, or what a range
//! means to the body.
//!
//! Invariant: 16-bit register indices, big-endian, byte registers that
//! auto-increment; indices outside the modelled block read 0 and ignore
//! writes; nothing panics on any index.

use super::i2c_bus::I2cTarget;
use super::{Shared, clamp_span};
use emergent_firmware::board::tof::regs;

/// Raw RESULT__RANGE_STATUS for a valid range (ULD `status_rtn[9] = 0`).
pub const RAW_STATUS_VALID: u8 = 9;
/// Raw RESULT__RANGE_STATUS for no target (ULD `status_rtn[5] = 4`).
pub const RAW_STATUS_OUT_OF_BOUNDS: u8 = 5;

/// Registers modelled: 0x0000..0x0200 covers the ULD's configuration
/// block, results and identification.
const MAP_LEN: usize = 0x200;

/// State of one VL53L1X.
#[derive(Debug, Clone)]
pub struct VirtualTof {
    address: u8,
    pending_address: Option<u8>,
    in_reset: bool,
    registers: Box<[u8; MAP_LEN]>,
    pointer: u16,
    index_bytes: u8,
    ranging: bool,
    data_ready: bool,
    delayed: bool,
    pending: Option<(u8, u16)>,
    conversions: u32,
}

impl VirtualTof {
    /// A sensor out of reset, at power-on.
    pub fn new() -> Shared<Self> {
        let mut part = Self {
            address: regs::DEFAULT_ADDRESS,
            pending_address: None,
            in_reset: false,
            registers: Box::new([0; MAP_LEN]),
            pointer: 0,
            index_bytes: 0,
            ranging: false,
            data_ready: false,
            delayed: false,
            pending: None,
            conversions: 0,
        };
        part.power_on();
        Shared::new(part)
    }

    fn power_on(&mut self) {
        self.address = regs::DEFAULT_ADDRESS;
        self.pending_address = None;
        self.registers.fill(0);
        self.ranging = false;
        self.pending = None;
        self.set(regs::I2C_SLAVE_DEVICE_ADDRESS, regs::DEFAULT_ADDRESS);
        self.set(regs::GPIO_HV_MUX_CTRL, 0x01);
        let [hi, lo] = regs::MODEL_ID_VALUE.to_be_bytes();
        self.set(regs::IDENTIFICATION_MODEL_ID, hi);
        self.set(regs::IDENTIFICATION_MODEL_ID + 1, lo);
        self.set_data_ready(false);
    }

    fn set(&mut self, reg: u16, value: u8) {
        if let Some(r) = self.registers.get_mut(usize::from(reg)) {
            *r = value;
        }
    }

    fn get(&self, reg: u16) -> u8 {
        if reg == regs::GPIO_TIO_HV_STATUS {
            // Bit 0 sits at the interrupt's active level while data waits.
            return u8::from(self.data_ready == self.active_high());
        }
        self.registers.get(usize::from(reg)).copied().unwrap_or(0)
    }

    fn active_high(&self) -> bool {
        self.get(regs::GPIO_HV_MUX_CTRL) & regs::GPIO_HV_MUX_ACTIVE_LOW == 0
    }

    fn set_data_ready(&mut self, ready: bool) {
        self.data_ready = ready;
    }

    /// XSHUT: `true` holds the sensor in reset (silent on the bus); `false`
    /// boots it at the default address with power-on registers.
    pub fn set_shutdown(&mut self, shutdown: bool) {
        if self.in_reset && !shutdown {
            self.power_on();
        }
        self.in_reset = shutdown;
    }

    /// One tick of latency: with `delayed`, a presented range completes at
    /// the next presentation (the measurement started this tick is read
    /// next tick), so the first presentation after start leaves no data.
    pub fn set_delayed(&mut self, delayed: bool) {
        self.delayed = delayed;
    }

    /// Whether the firmware has started ranging.
    pub fn is_ranging(&self) -> bool {
        self.ranging
    }

    /// Measurements completed since power-on.
    pub fn conversions(&self) -> u32 {
        self.conversions
    }

    /// One completed measurement of `range_m` metres, if ranging. Returns
    /// whether the value lay outside the part's `0..=4 m` span. Negative
    /// reads 0 mm (valid, as a target against the cover glass does); beyond
    /// the span or NaN reads as no target, the part's answer to a failed
    /// measurement.
    pub fn present(&mut self, range_m: f32) -> bool {
        let max_m = f32::from(regs::MAX_RANGE_MM) / 1000.0;
        let (r, out) = clamp_span(range_m, 0.0, max_m, max_m);
        let no_target = range_m.is_nan() || range_m > max_m;
        if !self.ranging || self.in_reset {
            return out;
        }
        let mm = ((r * 1000.0).round() as u16).min(regs::MAX_RANGE_MM);
        let status = if no_target {
            RAW_STATUS_OUT_OF_BOUNDS
        } else {
            RAW_STATUS_VALID
        };
        let result = if self.delayed {
            match self.pending.replace((status, mm)) {
                Some(previous) => previous,
                None => return out,
            }
        } else {
            (status, mm)
        };
        let (status, mm) = result;
        self.set(regs::RESULT_RANGE_STATUS, status);
        let [hi, lo] = mm.to_be_bytes();
        self.set(regs::RESULT_RANGE_MM, hi);
        self.set(regs::RESULT_RANGE_MM + 1, lo);
        self.set_data_ready(true);
        self.conversions = self.conversions.saturating_add(1);
        out
    }

    fn write_register(&mut self, reg: u16, value: u8) {
        match reg {
            regs::I2C_SLAVE_DEVICE_ADDRESS => self.pending_address = Some(value & 0x7F),
            regs::SYSTEM_MODE_START => {
                self.ranging = value == regs::MODE_START_RANGING;
            }
            regs::SYSTEM_INTERRUPT_CLEAR if value & regs::INTERRUPT_CLEAR_RANGE != 0 => {
                self.set_data_ready(false);
                return;
            }
            regs::IDENTIFICATION_MODEL_ID | regs::GPIO_TIO_HV_STATUS => return,
            r if (regs::RESULT_RANGE_STATUS..regs::RESULT_RANGE_MM + 2).contains(&r) => return,
            _ => {}
        }
        self.set(reg, value);
    }
}

impl I2cTarget for VirtualTof {
    fn address(&self) -> u8 {
        self.address
    }
    fn acknowledges(&self) -> bool {
        !self.in_reset
    }
    fn start_write(&mut self) {
        self.index_bytes = 0;
    }
    fn write_byte(&mut self, byte: u8) {
        if self.index_bytes < 2 {
            self.pointer = (self.pointer << 8) | u16::from(byte);
            self.index_bytes += 1;
            return;
        }
        self.write_register(self.pointer, byte);
        self.pointer = self.pointer.wrapping_add(1);
    }
    fn start_read(&mut self) {}
    fn read_byte(&mut self) -> u8 {
        let byte = self.get(self.pointer);
        self.pointer = self.pointer.wrapping_add(1);
        byte
    }
    fn stop(&mut self) {
        if let Some(a) = self.pending_address.take() {
            self.address = a;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::peripherals::VirtualI2c;
    use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
    use emergent_firmware::board::{Range, RangeStatus, Tof, TofError};

    fn ranging(part: &Shared<VirtualTof>) -> Tof<VirtualI2c> {
        let bus = VirtualI2c::builder().attach(part).build();
        let mut tof = Tof::new(bus, regs::DEFAULT_ADDRESS);
        tof.verify().expect("a VL53L1X");
        tof.sync_interrupt_polarity().expect("acknowledged");
        tof.start_ranging().expect("acknowledged");
        tof
    }

    #[test]
    fn the_driver_polls_the_presented_range_once() {
        let part = VirtualTof::new();
        let mut tof = ranging(&part);
        assert_eq!(tof.poll(), Ok(None), "nothing measured yet");
        assert!(!part.lock().present(1.2344));
        assert_eq!(
            tof.poll(),
            Ok(Some(Range {
                mm: 1234,
                status: RangeStatus::Valid
            }))
        );
        assert_eq!(tof.poll(), Ok(None), "the interrupt was cleared");
    }

    #[test]
    fn beyond_four_metres_reads_as_no_target_and_negative_as_zero() {
        let part = VirtualTof::new();
        let mut tof = ranging(&part);
        assert!(part.lock().present(1.0e30));
        let r = tof.poll().expect("reads").expect("measured");
        assert_eq!(r.status, RangeStatus::OutOfBounds);
        assert_eq!(r.mm_or(regs::MAX_RANGE_MM), regs::MAX_RANGE_MM);
        assert!(part.lock().present(-0.5));
        let r = tof.poll().expect("reads").expect("measured");
        assert_eq!((r.mm, r.status), (0, RangeStatus::Valid));
        assert!(part.lock().present(f32::NAN));
        let r = tof.poll().expect("reads").expect("measured");
        assert_eq!(r.status, RangeStatus::OutOfBounds);
    }

    #[test]
    fn with_latency_each_poll_reads_the_previous_measurement() {
        let part = VirtualTof::new();
        let mut tof = ranging(&part);
        part.lock().set_delayed(true);
        part.lock().present(0.5);
        assert_eq!(
            tof.poll(),
            Ok(None),
            "the first measurement is still running"
        );
        part.lock().present(0.7);
        assert_eq!(tof.poll().expect("reads").map(|r| r.mm), Some(500));
        part.lock().present(0.9);
        assert_eq!(tof.poll().expect("reads").map(|r| r.mm), Some(700));
    }

    #[test]
    fn a_stopped_sensor_measures_nothing() {
        let part = VirtualTof::new();
        let mut tof = ranging(&part);
        tof.stop_ranging().expect("acknowledged");
        part.lock().present(0.5);
        assert_eq!(tof.poll(), Ok(None));
    }

    #[test]
    fn set_address_moves_the_sensor_and_the_old_address_goes_silent() {
        let part = VirtualTof::new();
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut tof = Tof::new(bus.clone(), regs::DEFAULT_ADDRESS);
        tof.set_address(0x30).expect("acknowledged");
        assert_eq!(tof.verify(), Ok(()));
        let mut old = Tof::new(bus, regs::DEFAULT_ADDRESS);
        assert_eq!(
            old.verify(),
            Err(TofError::Bus(crate::peripherals::VirtualI2cError(
                ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
            )))
        );
    }

    #[test]
    fn xshut_silences_the_sensor_and_release_boots_it_at_the_default_address() {
        let part = VirtualTof::new();
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut tof = Tof::new(bus, regs::DEFAULT_ADDRESS);
        tof.set_address(0x31).expect("acknowledged");
        part.lock().set_shutdown(true);
        assert!(tof.verify().is_err());
        part.lock().set_shutdown(false);
        assert!(tof.verify().is_err(), "the address is volatile");
        assert!(tof.set_address(0x32).is_err(), "nobody at 0x31 now");
        let bus = VirtualI2c::builder().attach(&part).build();
        assert_eq!(Tof::new(bus, regs::DEFAULT_ADDRESS).verify(), Ok(()));
    }

    #[test]
    fn an_active_low_interrupt_is_honoured() {
        let part = VirtualTof::new();
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut tof = Tof::new(bus, regs::DEFAULT_ADDRESS);
        tof.write_block(regs::GPIO_HV_MUX_CTRL, &[0x11])
            .expect("acknowledged");
        tof.sync_interrupt_polarity().expect("acknowledged");
        tof.start_ranging().expect("acknowledged");
        part.lock().present(0.25);
        assert_eq!(tof.poll().expect("reads").map(|r| r.mm), Some(250));
        assert_eq!(tof.poll(), Ok(None));
    }
}
