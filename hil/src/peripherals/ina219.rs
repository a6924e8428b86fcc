//! A virtual INA219 power monitor: the firmware driver's register map
//! ([`regs`]) answering from a presented bus voltage and battery current.
//!
//! Encoding, from the TI datasheet (SBOS448) as the driver reads it:
//! - shunt register: `V_shunt = I · R_shunt`, signed, 10 µV LSB,
//!   saturating at the PGA range the configuration register selects
//!   (±40/80/160/320 mV);
//! - bus register: volts to 4 mV counts in bits 15..3, saturating at the
//!   BRNG full scale (16 or 32 V), CNVR (bit 1) set by every conversion and
//!   cleared by a read of the power register, OVF (bit 0) when the current
//!   or power result overflows;
//! - current register: `shunt_raw · Cal / 4096` (datasheet eq. 4), 0 while
//!   the calibration register is 0 (after power-on or reset), saturating at
//!   `i16` with OVF set, as the part's math unit does;
//! - power register: `current_raw · bus_raw / 5000` (eq. 5).
//!
//! Sign: the reference fitting puts IN+ on the battery side, so discharge
//! (positive current, the twin's convention) is a positive shunt voltage.
//!
//! What it must not know: the battery, the twin, or which channel reads it.
//!
//! Invariants: registers are computed from finite, already-saturated
//! values only; writes to read-only registers are ignored; RST restores the
//! power-on values.

use super::i2c_bus::I2cTarget;
use super::{Shared, clamp_span};
use emergent_firmware::board::ina219::regs;

/// The datasheet's fixed divisor in the current equation.
const CURRENT_EQ_DIVISOR: i64 = 4096;
/// The datasheet's fixed divisor in the power equation.
const POWER_EQ_DIVISOR: i64 = 5000;

/// State of one INA219.
#[derive(Debug, Clone)]
pub struct VirtualIna219 {
    address: u8,
    shunt_milliohm: u32,
    config: u16,
    calibration: u16,
    bus_v: f32,
    current_a: f32,
    conversion_ready: bool,
    pointer: u8,
    write_count: u8,
    write_hi: u8,
    read_count: u8,
}

impl VirtualIna219 {
    /// A part at `address` across a `shunt_milliohm` shunt, at power-on.
    pub fn new(address: u8, shunt_milliohm: u32) -> Shared<Self> {
        Shared::new(Self {
            address,
            shunt_milliohm,
            config: regs::config::POWER_ON_RESET,
            calibration: 0,
            bus_v: 0.0,
            current_a: 0.0,
            conversion_ready: false,
            pointer: 0,
            write_count: 0,
            write_hi: 0,
            read_count: 0,
        })
    }

    fn pga_range_uv(&self) -> i64 {
        let pg = (self.config >> regs::config::PG_SHIFT) & 0b11;
        40_000 << pg
    }

    fn bus_full_scale_v(&self) -> f32 {
        if self.config & regs::config::BRNG_32V != 0 {
            32.0
        } else {
            16.0
        }
    }

    /// The current the shunt range can express at the present
    /// configuration, in A.
    pub fn current_span_a(&self) -> f32 {
        self.pga_range_uv() as f32 / (1000.0 * self.shunt_milliohm.max(1) as f32)
    }

    /// One conversion of `bus_v` volts and `current_a` amps (positive
    /// discharging). Returns `[bus outside 0..=FSR, current outside the
    /// shunt range]`; such values saturate as the part does, NaN reads 0.
    pub fn present(&mut self, bus_v: f32, current_a: f32) -> [bool; 2] {
        let (v, v_out) = clamp_span(bus_v, 0.0, self.bus_full_scale_v(), 0.0);
        let span = self.current_span_a();
        let (i, i_out) = clamp_span(current_a, -span, span, 0.0);
        self.bus_v = v;
        self.current_a = i;
        self.conversion_ready = true;
        [v_out, i_out]
    }

    fn shunt_raw(&self) -> i16 {
        let uv = f64::from(self.current_a) * f64::from(self.shunt_milliohm) * 1000.0;
        let range = self.pga_range_uv();
        let uv = (uv.round() as i64).clamp(-range, range);
        (uv / i64::from(regs::SHUNT_LSB_UV)) as i16
    }

    fn bus_counts(&self) -> u16 {
        let counts = (f64::from(self.bus_v) * 1000.0 / f64::from(regs::bus::LSB_MV)).round();
        (counts as u16).min(0x1FFF)
    }

    /// The current register and whether its math overflowed.
    fn current_raw(&self) -> (i16, bool) {
        let raw = i64::from(self.shunt_raw()) * i64::from(self.calibration) / CURRENT_EQ_DIVISOR;
        match i16::try_from(raw) {
            Ok(r) => (r, false),
            Err(_) if raw < 0 => (i16::MIN, true),
            Err(_) => (i16::MAX, true),
        }
    }

    fn power_raw(&self) -> (u16, bool) {
        let (current, overflow) = self.current_raw();
        let p = i64::from(current).abs() * i64::from(self.bus_counts()) / POWER_EQ_DIVISOR;
        match u16::try_from(p) {
            Ok(p) => (p, overflow),
            Err(_) => (u16::MAX, true),
        }
    }

    /// The value a read of register `reg` returns now.
    pub fn register(&self, reg: u8) -> u16 {
        match reg {
            regs::CONFIG => self.config,
            regs::SHUNT_VOLTAGE => self.shunt_raw() as u16,
            regs::BUS_VOLTAGE => {
                let (_, overflow) = self.power_raw();
                let mut raw = self.bus_counts() << regs::bus::SHIFT;
                if self.conversion_ready {
                    raw |= regs::bus::CNVR;
                }
                if overflow {
                    raw |= regs::bus::OVF;
                }
                raw
            }
            regs::POWER => self.power_raw().0,
            regs::CURRENT => self.current_raw().0 as u16,
            regs::CALIBRATION => self.calibration,
            _ => 0,
        }
    }

    fn write_register(&mut self, reg: u8, value: u16) {
        match reg {
            regs::CONFIG if value & regs::config::RST != 0 => {
                self.config = regs::config::POWER_ON_RESET;
                self.calibration = 0;
            }
            regs::CONFIG => self.config = value,
            regs::CALIBRATION => self.calibration = value & !1,
            _ => {}
        }
    }

    /// Power loss: every register back to its power-on value.
    pub fn power_cycle(&mut self) {
        self.config = regs::config::POWER_ON_RESET;
        self.calibration = 0;
        self.conversion_ready = false;
    }
}

impl I2cTarget for VirtualIna219 {
    fn address(&self) -> u8 {
        self.address
    }
    fn start_write(&mut self) {
        self.write_count = 0;
    }
    fn write_byte(&mut self, byte: u8) {
        match self.write_count {
            0 => self.pointer = byte,
            1 => self.write_hi = byte,
            _ => {
                // Two data bytes complete a register; more restart the pair.
                if self.write_count.is_multiple_of(2) {
                    self.write_register(self.pointer, u16::from_be_bytes([self.write_hi, byte]));
                } else {
                    self.write_hi = byte;
                }
            }
        }
        self.write_count = self.write_count.saturating_add(1);
    }
    fn start_read(&mut self) {
        self.read_count = 0;
        if self.pointer == regs::POWER {
            // Reading the power register clears CNVR (datasheet 8.6.3.2).
            self.conversion_ready = false;
        }
    }
    fn read_byte(&mut self) -> u8 {
        let [hi, lo] = self.register(self.pointer).to_be_bytes();
        let byte = if self.read_count.is_multiple_of(2) {
            hi
        } else {
            lo
        };
        self.read_count = self.read_count.wrapping_add(1);
        byte
    }
    fn stop(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::peripherals::VirtualI2c;
    use embedded_hal::i2c::{Error, ErrorKind, NoAcknowledgeSource};
    use emergent_firmware::board::Ina219;
    use emergent_firmware::board::reference::POWER_MONITOR;

    fn rig() -> (Shared<VirtualIna219>, Ina219<VirtualI2c>) {
        let part = VirtualIna219::new(regs::DEFAULT_ADDRESS, POWER_MONITOR.shunt_milliohm);
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut ina = Ina219::new(bus, regs::DEFAULT_ADDRESS, &POWER_MONITOR).expect("calibrates");
        ina.init().expect("acknowledged");
        (part, ina)
    }

    #[test]
    fn the_driver_reads_back_the_presented_voltage_and_current() {
        let (part, mut ina) = rig();
        assert_eq!(part.lock().present(3.7, 0.5), [false, false]);
        let s = ina.read_sample().expect("reads");
        assert_eq!((s.bus_mv, s.current_ma, s.overflow), (3700, 500, false));
        // 4 mV bus LSB, 100 µA current LSB: within one LSB.
        part.lock().present(3.9013, -1.23456);
        let s = ina.read_sample().expect("reads");
        assert!((i32::from(s.bus_mv) - 3901).abs() <= 4, "{s:?}");
        assert!((s.current_ma + 1234).abs() <= 1, "{s:?}");
    }

    #[test]
    fn charging_reads_as_negative_current() {
        let (part, mut ina) = rig();
        part.lock().present(4.1, -1.2);
        assert_eq!(ina.read_current_ma(), Ok(-1200));
        assert_eq!(ina.read_shunt_microvolts(), Ok(-60_000));
    }

    #[test]
    fn init_leaves_the_drivers_calibration_in_the_part() {
        let (part, ina) = rig();
        let p = part.lock();
        assert_eq!(p.register(regs::CALIBRATION), ina.calibration().register);
        assert_eq!(p.register(regs::CONFIG), ina.calibration().config);
    }

    #[test]
    fn the_bus_voltage_saturates_at_the_range_and_current_overflow_is_flagged() {
        let (part, mut ina) = rig();
        // 20 V on the 16 V range, and 5 A: inside the ±320 mV shunt range
        // (6.4 A) but past the current register's ±3.2767 A.
        assert_eq!(part.lock().present(20.0, 5.0), [true, false]);
        let s = ina.read_sample().expect("reads");
        assert_eq!(s.bus_mv, 16_000);
        assert_eq!(s.current_ma, 3276);
        assert!(s.overflow);
        // Past the shunt range the part saturates too, and says so.
        assert_eq!(part.lock().present(-1.0, -100.0), [true, true]);
        let s = ina.read_sample().expect("reads");
        assert_eq!((s.bus_mv, s.current_ma), (0, -3276));
    }

    #[test]
    fn non_finite_inputs_read_as_zero() {
        let (part, mut ina) = rig();
        assert_eq!(part.lock().present(f32::NAN, f32::INFINITY), [true, true]);
        let s = ina.read_sample().expect("reads");
        assert_eq!(s.bus_mv, 0);
        assert_eq!(s.current_ma, 3276);
    }

    #[test]
    fn without_calibration_the_current_register_reads_zero() {
        let (part, mut ina) = rig();
        ina.reset().expect("acknowledged");
        part.lock().present(3.7, 1.0);
        assert_eq!(ina.read_current_ma(), Ok(0));
        part.lock().power_cycle();
        ina.init().expect("acknowledged");
        assert_eq!(ina.read_current_ma(), Ok(1000));
    }

    #[test]
    fn conversion_ready_is_cleared_by_reading_power() {
        let (part, mut ina) = rig();
        part.lock().present(3.7, 0.5);
        assert!(ina.read_bus_voltage().expect("reads").conversion_ready);
        // 5000 current counts · 925 bus counts / 5000 = 925 → 925 · 2 mW.
        assert_eq!(ina.read_power_mw(), Ok(1850));
        assert!(!ina.read_bus_voltage().expect("reads").conversion_ready);
    }

    #[test]
    fn another_address_is_not_acknowledged() {
        let part = VirtualIna219::new(regs::DEFAULT_ADDRESS, 50);
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut ina = Ina219::new(bus, 0x41, &POWER_MONITOR).expect("calibrates");
        let err = ina.read_sample().expect_err("nobody at 0x41");
        assert_eq!(
            err.kind(),
            ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
        );
        let Err(emergent_firmware::board::Ina219Error::Bus(e)) = ina.init() else {
            panic!("init must fail on the bus");
        };
        assert_eq!(
            e.kind(),
            ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
        );
    }
}
