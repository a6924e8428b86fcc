//! INA219-class high-side power monitor over I²C: battery bus voltage in mV
//! and battery current in mA.
//!
//! Register map and arithmetic follow the TI INA219 datasheet (SBOS448):
//! six big-endian 16-bit registers, a calibration register that scales the
//! shunt voltage into the current register, `Current_LSB = I_max / 2^15`,
//! `Cal = trunc(0.04096 / (Current_LSB · R_shunt))`, `Power_LSB = 20 ·
//! Current_LSB`.
//!
//! Sign convention: **positive current means the battery is discharging**.
//! The reference board puts IN+ on the battery side of the shunt and IN− on
//! the load side, so load current gives a positive shunt voltage and a
//! charger pushing current back into the battery gives a negative one. A
//! board wired the other way sets [`Ina219Config::reverse_current`].
//!
//! What it must not know: the battery chemistry, the charger, or which
//! channel its readings land in.
//!
//! Invariants:
//! - calibration is computed once, in integers, by [`Ina219::new`]; a shunt
//!   or current that cannot be calibrated is a [`Ina219ConfigError`], never
//!   a panic or a silent zero;
//! - every register value decodes without panicking; current and power
//!   arithmetic is widened and saturates;
//! - the chip loses its calibration on a brownout (the current register then
//!   reads 0); [`Ina219::init`] can be called again at any time to restore it.

use crate::board::register;
use embedded_hal::i2c::{ErrorKind, I2c};

/// The INA219 register map (datasheet section 8.6).
pub mod regs {
    /// 7-bit address with A1 = A0 = GND.
    pub const DEFAULT_ADDRESS: u8 = 0x40;

    /// Configuration register (R/W).
    pub const CONFIG: u8 = 0x00;
    /// Shunt voltage register (R): signed, LSB 10 µV.
    pub const SHUNT_VOLTAGE: u8 = 0x01;
    /// Bus voltage register (R): bits 15..3 data (LSB 4 mV), bit 1 CNVR,
    /// bit 0 OVF.
    pub const BUS_VOLTAGE: u8 = 0x02;
    /// Power register (R): unsigned, LSB 20 · Current_LSB.
    pub const POWER: u8 = 0x03;
    /// Current register (R): signed, LSB Current_LSB.
    pub const CURRENT: u8 = 0x04;
    /// Calibration register (R/W); bit 0 is void and reads 0.
    pub const CALIBRATION: u8 = 0x05;

    /// Configuration register fields.
    pub mod config {
        /// Bit 15: reset all registers to their power-on values.
        pub const RST: u16 = 1 << 15;
        /// Bit 13: bus voltage range 0 = 16 V, 1 = 32 V.
        pub const BRNG_32V: u16 = 1 << 13;
        /// Bits 12..11: PGA gain and shunt range.
        pub const PG_SHIFT: u16 = 11;
        /// PG = 00: gain 1, ±40 mV.
        pub const PG_40MV: u16 = 0b00;
        /// PG = 01: gain /2, ±80 mV.
        pub const PG_80MV: u16 = 0b01;
        /// PG = 10: gain /4, ±160 mV.
        pub const PG_160MV: u16 = 0b10;
        /// PG = 11: gain /8, ±320 mV.
        pub const PG_320MV: u16 = 0b11;
        /// Bits 10..7: bus ADC resolution / averaging.
        pub const BADC_SHIFT: u16 = 7;
        /// Bits 6..3: shunt ADC resolution / averaging.
        pub const SADC_SHIFT: u16 = 3;
        /// ADC setting 0011: 12 bits, one sample, 532 µs.
        pub const ADC_12BIT: u16 = 0b0011;
        /// ADC setting 1011: 12 bits, 8 samples averaged, 4.26 ms.
        pub const ADC_12BIT_8_SAMPLES: u16 = 0b1011;
        /// Bits 2..0: mode 111, shunt and bus, continuous.
        pub const MODE_SHUNT_BUS_CONTINUOUS: u16 = 0b111;
        /// Power-on value: 32 V, ±320 mV, 12-bit, continuous.
        pub const POWER_ON_RESET: u16 = 0x399F;
    }

    /// Bus voltage register fields.
    pub mod bus {
        /// The voltage sits in bits 15..3.
        pub const SHIFT: u16 = 3;
        /// Bit 1: conversion ready.
        pub const CNVR: u16 = 1 << 1;
        /// Bit 0: math overflow (current or power out of range).
        pub const OVF: u16 = 1 << 0;
        /// Bus voltage LSB, mV.
        pub const LSB_MV: u16 = 4;
    }

    /// Shunt voltage LSB, µV.
    pub const SHUNT_LSB_UV: i32 = 10;
    /// The datasheet's 0.04096 calibration constant, scaled for Current_LSB
    /// in µA and the shunt in mΩ: `Cal = CAL_SCALE / (lsb_ua · r_mohm)`.
    pub const CAL_SCALE: u64 = 40_960_000;
    /// Power LSB as a multiple of Current_LSB.
    pub const POWER_LSB_PER_CURRENT_LSB: u32 = 20;
}

/// Bus voltage range (config bit BRNG).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusRange {
    /// 0..16 V full scale; right for 1S–3S packs.
    V16,
    /// 0..32 V full scale.
    V32,
}

impl BusRange {
    /// Full-scale bus voltage in mV.
    pub const fn full_scale_mv(self) -> u16 {
        match self {
            Self::V16 => 16_000,
            Self::V32 => 32_000,
        }
    }
}

/// How the power monitor is fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ina219Config {
    /// Shunt resistance in mΩ.
    pub shunt_milliohm: u32,
    /// Largest current to be measured, in mA (sets Current_LSB and the PGA).
    pub max_current_ma: u32,
    /// Bus voltage range.
    pub bus_range: BusRange,
    /// Set when the shunt is fitted IN+ on the load side, so the driver
    /// flips the sign and positive still means discharging.
    pub reverse_current: bool,
}

/// Why a configuration cannot be calibrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ina219ConfigError {
    /// `shunt_milliohm` or `max_current_ma` is 0.
    Zero,
    /// `max_current_ma · R_shunt` exceeds the ±320 mV shunt range: use a
    /// smaller shunt or a smaller maximum current.
    ShuntVoltageTooHigh {
        /// The shunt voltage at maximum current, in µV.
        microvolts: u64,
    },
    /// The calibration value falls outside `1..=0xFFFE`: the shunt is too
    /// small for this maximum current (or too large).
    CalibrationOutOfRange,
}

/// What a driver operation failed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ina219Error<E> {
    /// The I²C transaction failed.
    Bus(E),
}

impl<E: embedded_hal::i2c::Error> Ina219Error<E> {
    /// The embedded-hal error kind behind this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Bus(e) => e.kind(),
        }
    }
}

/// Calibration derived from an [`Ina219Config`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Calibration {
    /// Value for the calibration register.
    pub register: u16,
    /// Value for the configuration register.
    pub config: u16,
    /// Current register LSB, µA.
    pub current_lsb_ua: u32,
}

impl Calibration {
    /// Datasheet section 8.5.1, in integers: the smallest whole-µA
    /// `Current_LSB ≥ I_max / 2^15`, the smallest PGA range covering
    /// `I_max · R_shunt`, and `Cal = trunc(0.04096 / (Current_LSB · R))`
    /// with the void bit 0 cleared.
    pub fn for_config(config: &Ina219Config) -> Result<Self, Ina219ConfigError> {
        use regs::config as c;
        if config.shunt_milliohm == 0 || config.max_current_ma == 0 {
            return Err(Ina219ConfigError::Zero);
        }
        // µV = mA · mΩ.
        let shunt_uv = u64::from(config.max_current_ma) * u64::from(config.shunt_milliohm);
        let pg = match shunt_uv {
            0..=40_000 => c::PG_40MV,
            40_001..=80_000 => c::PG_80MV,
            80_001..=160_000 => c::PG_160MV,
            160_001..=320_000 => c::PG_320MV,
            _ => {
                return Err(Ina219ConfigError::ShuntVoltageTooHigh {
                    microvolts: shunt_uv,
                });
            }
        };
        let max_ua = u64::from(config.max_current_ma) * 1000;
        let lsb_ua = max_ua.div_ceil(1 << 15).max(1);
        let cal = regs::CAL_SCALE / (lsb_ua * u64::from(config.shunt_milliohm));
        let cal = cal & !1;
        if cal == 0 || cal > 0xFFFE {
            return Err(Ina219ConfigError::CalibrationOutOfRange);
        }
        let brng = match config.bus_range {
            BusRange::V16 => 0,
            BusRange::V32 => c::BRNG_32V,
        };
        // The shunt is averaged over 8 samples: motor PWM ripples the
        // current at kHz rates, and one 532 µs sample would alias it.
        let config_word = brng
            | (pg << c::PG_SHIFT)
            | (c::ADC_12BIT << c::BADC_SHIFT)
            | (c::ADC_12BIT_8_SAMPLES << c::SADC_SHIFT)
            | c::MODE_SHUNT_BUS_CONTINUOUS;
        Ok(Self {
            register: cal as u16,
            config: config_word,
            current_lsb_ua: lsb_ua as u32,
        })
    }

    /// Largest magnitude the current register can express, in mA.
    pub const fn full_scale_ma(&self) -> i32 {
        (32_767 * self.current_lsb_ua as i64 / 1000) as i32
    }
}

/// The bus voltage register, decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusVoltage {
    /// Bus voltage, mV (`0..=32_764`).
    pub millivolts: u16,
    /// CNVR: a conversion completed since the power register was last read.
    pub conversion_ready: bool,
    /// OVF: the current or power calculation overflowed; current and power
    /// are then meaningless.
    pub math_overflow: bool,
}

impl BusVoltage {
    /// Decodes a raw bus voltage register: bits 15..3 at 4 mV, status bits
    /// 1 and 0.
    pub const fn from_register(raw: u16) -> Self {
        Self {
            millivolts: (raw >> regs::bus::SHIFT) * regs::bus::LSB_MV,
            conversion_ready: raw & regs::bus::CNVR != 0,
            math_overflow: raw & regs::bus::OVF != 0,
        }
    }
}

/// One battery sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PowerSample {
    /// Battery voltage, mV.
    pub bus_mv: u16,
    /// Battery current, mA; positive while discharging.
    pub current_ma: i32,
    /// The chip flagged a math overflow: `current_ma` is unreliable.
    pub overflow: bool,
}

/// An INA219 on an I²C bus.
#[derive(Debug)]
pub struct Ina219<I> {
    i2c: I,
    address: u8,
    calibration: Calibration,
    reverse: bool,
}

impl<I: I2c> Ina219<I> {
    /// A driver for the chip at `address`, calibrated for `config`. Touches
    /// no bus: call [`init`](Self::init) before reading.
    pub fn new(i2c: I, address: u8, config: &Ina219Config) -> Result<Self, Ina219ConfigError> {
        Ok(Self {
            i2c,
            address,
            calibration: Calibration::for_config(config)?,
            reverse: config.reverse_current,
        })
    }

    /// The calibration in use.
    pub fn calibration(&self) -> Calibration {
        self.calibration
    }

    /// Writes the configuration register, then the calibration register.
    /// Safe to repeat, e.g. after a brownout.
    pub fn init(&mut self) -> Result<(), Ina219Error<I::Error>> {
        register::write8_u16(
            &mut self.i2c,
            self.address,
            regs::CONFIG,
            self.calibration.config,
        )
        .map_err(Ina219Error::Bus)?;
        register::write8_u16(
            &mut self.i2c,
            self.address,
            regs::CALIBRATION,
            self.calibration.register,
        )
        .map_err(Ina219Error::Bus)
    }

    /// Sets the RST bit: every register returns to its power-on value.
    pub fn reset(&mut self) -> Result<(), Ina219Error<I::Error>> {
        register::write8_u16(&mut self.i2c, self.address, regs::CONFIG, regs::config::RST)
            .map_err(Ina219Error::Bus)
    }

    fn read(&mut self, reg: u8) -> Result<u16, Ina219Error<I::Error>> {
        register::read8_u16(&mut self.i2c, self.address, reg).map_err(Ina219Error::Bus)
    }

    fn signed(&self, value: i64) -> i64 {
        if self.reverse { -value } else { value }
    }

    /// The bus voltage register, with its status bits.
    pub fn read_bus_voltage(&mut self) -> Result<BusVoltage, Ina219Error<I::Error>> {
        Ok(BusVoltage::from_register(self.read(regs::BUS_VOLTAGE)?))
    }

    /// Shunt voltage in µV, signed by the discharge convention.
    pub fn read_shunt_microvolts(&mut self) -> Result<i32, Ina219Error<I::Error>> {
        let raw = self.read(regs::SHUNT_VOLTAGE)? as i16;
        let uv = self.signed(i64::from(raw) * i64::from(regs::SHUNT_LSB_UV));
        Ok(uv as i32)
    }

    /// Battery current in mA from the current register; positive while
    /// discharging. Truncates toward zero.
    pub fn read_current_ma(&mut self) -> Result<i32, Ina219Error<I::Error>> {
        let raw = self.read(regs::CURRENT)? as i16;
        let ma = self.signed(i64::from(raw) * i64::from(self.calibration.current_lsb_ua) / 1000);
        Ok(ma.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32)
    }

    /// Bus power in mW from the power register.
    pub fn read_power_mw(&mut self) -> Result<u32, Ina219Error<I::Error>> {
        let raw = self.read(regs::POWER)?;
        let lsb_ua =
            u64::from(self.calibration.current_lsb_ua) * u64::from(regs::POWER_LSB_PER_CURRENT_LSB);
        let mw = u64::from(raw) * lsb_ua / 1000;
        Ok(mw.min(u64::from(u32::MAX)) as u32)
    }

    /// Bus voltage and current, the two readings the body uses.
    pub fn read_sample(&mut self) -> Result<PowerSample, Ina219Error<I::Error>> {
        let bus = self.read_bus_voltage()?;
        let current_ma = self.read_current_ma()?;
        Ok(PowerSample {
            bus_mv: bus.millivolts,
            current_ma,
            overflow: bus.math_overflow,
        })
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
    use std::vec;

    const ADDR: u8 = 0x40;

    /// The reference fitting: 50 mΩ, 3276 mA, 16 V.
    fn reference() -> Ina219Config {
        Ina219Config {
            shunt_milliohm: 50,
            max_current_ma: 3276,
            bus_range: BusRange::V16,
            reverse_current: false,
        }
    }

    #[test]
    fn calibration_follows_the_datasheet_formula() {
        // Current_LSB = 3.276 A / 32768 = 99.98 µA → 100 µA;
        // Cal = 0.04096 / (100e-6 · 0.050) = 8192.
        let cal = Calibration::for_config(&reference()).expect("calibrates");
        assert_eq!(cal.current_lsb_ua, 100);
        assert_eq!(cal.register, 8192);
        assert_eq!(cal.full_scale_ma(), 3276);
    }

    #[test]
    fn datasheet_example_shunt_calibrates_with_a_whole_microamp_lsb() {
        // The datasheet example fits 0.1 Ω, for which a 100 µA LSB gives
        // Cal = 4096. Asking for 3.2 A, the whole-µA LSB is
        // ceil(3.2 A / 32768) = 98 µA, and
        // Cal = 40_960_000 / (98 · 100) = 4179.6 → 4179, void bit 0 cleared → 4178.
        let cfg = Ina219Config {
            shunt_milliohm: 100,
            max_current_ma: 3200,
            bus_range: BusRange::V32,
            reverse_current: false,
        };
        let cal = Calibration::for_config(&cfg).expect("calibrates");
        assert_eq!(cal.current_lsb_ua, 98);
        assert_eq!(cal.register, 4178);
        // 32 V, ±320 mV, BADC 0011, SADC 1011, continuous: 0x39DF.
        assert_eq!(cal.config, 0x39DF);
        let smaller = Ina219Config {
            max_current_ma: 1638,
            ..cfg
        };
        // ceil(1.638 A / 32768) = 50 µA → Cal = 8192.
        assert_eq!(
            Calibration::for_config(&smaller).map(|c| c.register),
            Ok(8192)
        );
    }

    #[test]
    fn the_pga_is_the_smallest_range_covering_the_shunt_voltage() {
        let pg = |ma| {
            let cfg = Ina219Config {
                max_current_ma: ma,
                ..reference()
            };
            Calibration::for_config(&cfg).map(|c| (c.config >> 11) & 0b11)
        };
        assert_eq!(pg(800), Ok(0b00)); // 40 mV
        assert_eq!(pg(801), Ok(0b01));
        assert_eq!(pg(3200), Ok(0b10)); // 160 mV
        assert_eq!(pg(3276), Ok(0b11));
        assert_eq!(
            pg(6401),
            Err(Ina219ConfigError::ShuntVoltageTooHigh {
                microvolts: 320_050
            })
        );
    }

    #[test]
    fn impossible_fittings_are_refused() {
        let zero = Ina219Config {
            shunt_milliohm: 0,
            ..reference()
        };
        assert_eq!(Calibration::for_config(&zero), Err(Ina219ConfigError::Zero));
        // 1 mΩ at 10 mA: LSB 1 µA, Cal = 40_960_000 > 0xFFFE.
        let tiny = Ina219Config {
            shunt_milliohm: 1,
            max_current_ma: 10,
            ..reference()
        };
        assert_eq!(
            Calibration::for_config(&tiny),
            Err(Ina219ConfigError::CalibrationOutOfRange)
        );
    }

    #[test]
    fn init_writes_config_then_calibration_big_endian() {
        // Config: BRNG=0 (16 V), PG=11, BADC=0011, SADC=1011, MODE=111
        // = 0b0001_1001_1101_1111 = 0x19DF. Calibration 8192 = 0x2000.
        let mut i2c = Mock::new(&[
            T::write(ADDR, vec![0x00, 0x19, 0xDF]),
            T::write(ADDR, vec![0x05, 0x20, 0x00]),
        ]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        assert_eq!(ina.init(), Ok(()));
        i2c.done();
    }

    #[test]
    fn bus_voltage_drops_the_three_status_bits() {
        // 0x7D03: data bits 15..3 = 0x0FA0 = 4000 → 16000 mV; CNVR and OVF set.
        let bus = BusVoltage::from_register(0x7D03);
        assert_eq!(bus.millivolts, 16_000);
        assert!(bus.conversion_ready && bus.math_overflow);
        // Bit 2 is reserved: it must not leak into the voltage.
        assert_eq!(BusVoltage::from_register(0x0004).millivolts, 0);
        assert_eq!(BusVoltage::from_register(0xFFFF).millivolts, 32_764);
    }

    #[test]
    fn a_sample_reads_bus_then_current_registers() {
        // 3.7 V = 925 · 4 mV → (925 << 3) | CNVR = 0x1CEA.
        // 500 mA at 100 µA LSB = 5000 = 0x1388.
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x02], vec![0x1C, 0xEA]),
            T::write_read(ADDR, vec![0x04], vec![0x13, 0x88]),
        ]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        assert_eq!(
            ina.read_sample(),
            Ok(PowerSample {
                bus_mv: 3700,
                current_ma: 500,
                overflow: false
            })
        );
        i2c.done();
    }

    #[test]
    fn charging_current_reads_negative() {
        // −1200 mA = −12000 = 0xD120 (two's complement).
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x04], vec![0xD1, 0x20])]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        assert_eq!(ina.read_current_ma(), Ok(-1200));
        i2c.done();
    }

    #[test]
    fn reversed_fitting_flips_the_sign_back() {
        let cfg = Ina219Config {
            reverse_current: true,
            ..reference()
        };
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x04], vec![0xD1, 0x20]),
            T::write_read(ADDR, vec![0x01], vec![0x80, 0x00]),
        ]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &cfg).expect("calibrates");
        assert_eq!(ina.read_current_ma(), Ok(1200));
        // Most negative shunt code, flipped: +327_680 µV, no overflow.
        assert_eq!(ina.read_shunt_microvolts(), Ok(327_680));
        i2c.done();
    }

    #[test]
    fn shunt_voltage_is_signed_at_ten_microvolts() {
        // 0xFC18 = −1000 → −10_000 µV.
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x01], vec![0xFC, 0x18])]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        assert_eq!(ina.read_shunt_microvolts(), Ok(-10_000));
        i2c.done();
    }

    #[test]
    fn power_is_twenty_current_lsbs_per_count() {
        // 1000 counts · 20 · 100 µA = 2 W.
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x03], vec![0x03, 0xE8])]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        assert_eq!(ina.read_power_mw(), Ok(2000));
        i2c.done();
    }

    #[test]
    fn extreme_current_codes_stay_in_range() {
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x04], vec![0x80, 0x00]),
            T::write_read(ADDR, vec![0x04], vec![0x7F, 0xFF]),
        ]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        assert_eq!(ina.read_current_ma(), Ok(-3276));
        assert_eq!(ina.read_current_ma(), Ok(3276));
        i2c.done();
    }

    #[test]
    fn bus_errors_propagate_with_their_kind() {
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x02], vec![0, 0]).with_error(
            ErrorKind::NoAcknowledge(embedded_hal::i2c::NoAcknowledgeSource::Address),
        )]);
        let mut ina = Ina219::new(i2c.clone(), ADDR, &reference()).expect("calibrates");
        let err = ina.read_sample().expect_err("bus fails");
        assert_eq!(
            err.kind(),
            ErrorKind::NoAcknowledge(embedded_hal::i2c::NoAcknowledgeSource::Address)
        );
        i2c.done();
    }
}
