//! MPU-6050-class six-axis IMU over I²C: raw accelerometer, gyroscope and
//! die-temperature counts, with the scale they were taken at.
//!
//! Register map from the InvenSense MPU-6000/6050 Register Map and
//! Descriptions (RM-MPU-6000A-00): WHO_AM_I 0x75 reads 0x68 whatever the AD0
//! pin, PWR_MGMT_1 0x6B powers up asleep, GYRO_CONFIG 0x1B and ACCEL_CONFIG
//! 0x1C select the full scale in bits 4..3, and a 14-byte burst from
//! ACCEL_XOUT_H 0x3B returns accel x, y, z, temperature, gyro x, y, z as
//! big-endian `i16`.
//!
//! What it must not know: the robot's mounting (which IMU axis is "forward"
//! is the wiring's business), or any physical unit on the hot path: it
//! hands out counts, and [`ImuScale`] says what a count is worth.
//!
//! Invariants:
//! - [`Mpu6050::init`] refuses a chip whose WHO_AM_I is not 0x68, so a
//!   clone with a different register map is not silently misread;
//! - every 14-byte pattern decodes; nothing panics on bus data.

use crate::board::register;
use embedded_hal::i2c::{ErrorKind, I2c};

/// The MPU-6050 register map (the subset this driver uses).
pub mod regs {
    /// 7-bit address with AD0 low.
    pub const ADDRESS_AD0_LOW: u8 = 0x68;
    /// 7-bit address with AD0 high.
    pub const ADDRESS_AD0_HIGH: u8 = 0x69;

    /// Sample rate divider.
    pub const SMPLRT_DIV: u8 = 0x19;
    /// DLPF and FSYNC configuration.
    pub const CONFIG: u8 = 0x1A;
    /// Gyroscope full scale, FS_SEL in bits 4..3.
    pub const GYRO_CONFIG: u8 = 0x1B;
    /// Accelerometer full scale, AFS_SEL in bits 4..3.
    pub const ACCEL_CONFIG: u8 = 0x1C;
    /// First of the 14 measurement registers.
    pub const ACCEL_XOUT_H: u8 = 0x3B;
    /// Temperature, high byte.
    pub const TEMP_OUT_H: u8 = 0x41;
    /// Gyroscope X, high byte.
    pub const GYRO_XOUT_H: u8 = 0x43;
    /// Power management 1: DEVICE_RESET bit 7, SLEEP bit 6, CLKSEL bits 2..0.
    pub const PWR_MGMT_1: u8 = 0x6B;
    /// Device identity.
    pub const WHO_AM_I: u8 = 0x75;

    /// What WHO_AM_I reads on a genuine MPU-6050.
    pub const WHO_AM_I_VALUE: u8 = 0x68;
    /// PWR_MGMT_1 value that wakes the chip: SLEEP clear, clock from the X
    /// gyro PLL (CLKSEL = 1), as the datasheet recommends over the internal
    /// oscillator.
    pub const PWR_MGMT_1_WAKE_PLL_X: u8 = 0x01;
    /// PWR_MGMT_1 SLEEP bit.
    pub const PWR_MGMT_1_SLEEP: u8 = 1 << 6;
    /// FS_SEL / AFS_SEL field position.
    pub const FULL_SCALE_SHIFT: u8 = 3;
    /// Bytes in the ACCEL_XOUT_H burst.
    pub const BURST_LEN: usize = 14;

    /// Temperature: `T[°C] = raw / 340 + 36.53`.
    pub const TEMP_COUNTS_PER_DEGREE: i32 = 340;
    /// Temperature offset, in hundredths of a degree.
    pub const TEMP_OFFSET_CENTI_C: i32 = 3653;
}

/// Accelerometer full scale (AFS_SEL).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelRange {
    /// ±2 g, 16384 counts/g.
    G2 = 0,
    /// ±4 g, 8192 counts/g.
    G4 = 1,
    /// ±8 g, 4096 counts/g.
    G8 = 2,
    /// ±16 g, 2048 counts/g.
    G16 = 3,
}

impl AccelRange {
    /// Counts per g at this range.
    pub const fn counts_per_g(self) -> u16 {
        16_384 >> (self as u16)
    }
}

/// Gyroscope full scale (FS_SEL).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroRange {
    /// ±250 °/s, 131 counts per °/s.
    Dps250 = 0,
    /// ±500 °/s, 65.5 counts per °/s.
    Dps500 = 1,
    /// ±1000 °/s, 32.8 counts per °/s.
    Dps1000 = 2,
    /// ±2000 °/s, 16.4 counts per °/s.
    Dps2000 = 3,
}

impl GyroRange {
    /// Counts per 10 °/s (the datasheet's sensitivities ×10, kept integral).
    pub const fn counts_per_10_dps(self) -> u16 {
        match self {
            Self::Dps250 => 1310,
            Self::Dps500 => 655,
            Self::Dps1000 => 328,
            Self::Dps2000 => 164,
        }
    }
}

/// What one count is worth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImuScale {
    /// Accelerometer counts per g.
    pub accel_counts_per_g: u16,
    /// Gyroscope counts per 10 °/s.
    pub gyro_counts_per_10_dps: u16,
}

/// One burst of measurements, in raw counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImuSample {
    /// Acceleration x, y, z.
    pub accel: [i16; 3],
    /// Die temperature, raw.
    pub temperature_raw: i16,
    /// Angular rate x, y, z.
    pub gyro: [i16; 3],
}

impl ImuSample {
    /// Decodes the 14-byte burst from ACCEL_XOUT_H.
    pub fn from_burst(b: &[u8; regs::BURST_LEN]) -> Self {
        let word = |i: usize| i16::from_be_bytes([b[i], b[i + 1]]);
        Self {
            accel: [word(0), word(2), word(4)],
            temperature_raw: word(6),
            gyro: [word(8), word(10), word(12)],
        }
    }

    /// Die temperature in tenths of a degree Celsius
    /// (`raw / 340 + 36.53`, integer, truncated).
    pub fn temperature_deci_celsius(&self) -> i16 {
        let centi = i32::from(self.temperature_raw) * 100 / regs::TEMP_COUNTS_PER_DEGREE
            + regs::TEMP_OFFSET_CENTI_C;
        // |raw| ≤ 32768 keeps this within ±1000 °C·10: fits i16.
        (centi / 10) as i16
    }
}

/// What a driver operation failed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mpu6050Error<E> {
    /// The I²C transaction failed.
    Bus(E),
    /// WHO_AM_I did not read 0x68: another part (an MPU-6500 reads 0x70, an
    /// MPU-9250 0x71) or a wrong address.
    WrongDevice {
        /// What WHO_AM_I returned.
        found: u8,
    },
}

impl<E: embedded_hal::i2c::Error> Mpu6050Error<E> {
    /// The embedded-hal error kind behind this error; a wrong device is
    /// [`ErrorKind::Other`].
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Bus(e) => e.kind(),
            Self::WrongDevice { .. } => ErrorKind::Other,
        }
    }
}

/// An MPU-6050 on an I²C bus.
#[derive(Debug)]
pub struct Mpu6050<I> {
    i2c: I,
    address: u8,
    accel: AccelRange,
    gyro: GyroRange,
}

impl<I: I2c> Mpu6050<I> {
    /// A driver for the chip at `address` with the given full scales.
    /// Touches no bus: call [`init`](Self::init) before reading.
    pub fn new(i2c: I, address: u8, accel: AccelRange, gyro: GyroRange) -> Self {
        Self {
            i2c,
            address,
            accel,
            gyro,
        }
    }

    /// Reads WHO_AM_I.
    pub fn who_am_i(&mut self) -> Result<u8, Mpu6050Error<I::Error>> {
        register::read8_u8(&mut self.i2c, self.address, regs::WHO_AM_I).map_err(Mpu6050Error::Bus)
    }

    /// Checks the identity, wakes the chip on the gyro PLL, and sets both
    /// full scales.
    pub fn init(&mut self) -> Result<(), Mpu6050Error<I::Error>> {
        let found = self.who_am_i()?;
        if found != regs::WHO_AM_I_VALUE {
            return Err(Mpu6050Error::WrongDevice { found });
        }
        let addr = self.address;
        let write = |i2c: &mut I, reg, value| {
            register::write8_u8(i2c, addr, reg, value).map_err(Mpu6050Error::Bus)
        };
        write(&mut self.i2c, regs::PWR_MGMT_1, regs::PWR_MGMT_1_WAKE_PLL_X)?;
        write(
            &mut self.i2c,
            regs::GYRO_CONFIG,
            (self.gyro as u8) << regs::FULL_SCALE_SHIFT,
        )?;
        write(
            &mut self.i2c,
            regs::ACCEL_CONFIG,
            (self.accel as u8) << regs::FULL_SCALE_SHIFT,
        )
    }

    /// Puts the chip to sleep (SLEEP set, clock kept).
    pub fn sleep(&mut self) -> Result<(), Mpu6050Error<I::Error>> {
        register::write8_u8(
            &mut self.i2c,
            self.address,
            regs::PWR_MGMT_1,
            regs::PWR_MGMT_1_SLEEP | regs::PWR_MGMT_1_WAKE_PLL_X,
        )
        .map_err(Mpu6050Error::Bus)
    }

    /// What the counts of [`read_sample`](Self::read_sample) are worth.
    pub fn scale(&self) -> ImuScale {
        ImuScale {
            accel_counts_per_g: self.accel.counts_per_g(),
            gyro_counts_per_10_dps: self.gyro.counts_per_10_dps(),
        }
    }

    /// One 14-byte burst from ACCEL_XOUT_H, so all seven values come from
    /// the same sampling instant.
    pub fn read_sample(&mut self) -> Result<ImuSample, Mpu6050Error<I::Error>> {
        let mut buf = [0u8; regs::BURST_LEN];
        register::read8(&mut self.i2c, self.address, regs::ACCEL_XOUT_H, &mut buf)
            .map_err(Mpu6050Error::Bus)?;
        Ok(ImuSample::from_burst(&buf))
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

    const ADDR: u8 = 0x68;

    #[test]
    fn init_checks_identity_wakes_and_sets_full_scales() {
        // Register map: WHO_AM_I 0x75 = 0x68; PWR_MGMT_1 0x6B ← 0x01;
        // GYRO_CONFIG 0x1B ← FS_SEL=1 << 3 = 0x08; ACCEL_CONFIG 0x1C ← AFS_SEL=1 << 3 = 0x08.
        let mut i2c = Mock::new(&[
            T::write_read(ADDR, vec![0x75], vec![0x68]),
            T::write(ADDR, vec![0x6B, 0x01]),
            T::write(ADDR, vec![0x1B, 0x08]),
            T::write(ADDR, vec![0x1C, 0x08]),
        ]);
        let mut imu = Mpu6050::new(i2c.clone(), ADDR, AccelRange::G4, GyroRange::Dps500);
        assert_eq!(imu.init(), Ok(()));
        assert_eq!(
            imu.scale(),
            ImuScale {
                accel_counts_per_g: 8192,
                gyro_counts_per_10_dps: 655
            }
        );
        i2c.done();
    }

    #[test]
    fn a_clone_with_another_identity_is_refused_before_any_write() {
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x75], vec![0x70])]);
        let mut imu = Mpu6050::new(i2c.clone(), ADDR, AccelRange::G2, GyroRange::Dps250);
        assert_eq!(imu.init(), Err(Mpu6050Error::WrongDevice { found: 0x70 }));
        i2c.done();
    }

    #[test]
    fn burst_decodes_big_endian_accel_temp_gyro_in_register_order() {
        // 0x3B..0x48: ACCEL_X/Y/Z, TEMP, GYRO_X/Y/Z, each high byte first.
        let bytes = vec![
            0x40, 0x00, // ax = 16384 (1 g at ±2 g)
            0xC0, 0x00, // ay = −16384
            0x00, 0x01, // az = 1
            0xF2, 0x53, // temp = −3501
            0x7F, 0xFF, // gx = 32767
            0x80, 0x00, // gy = −32768
            0x12, 0x34, // gz = 0x1234
        ];
        let mut i2c = Mock::new(&[T::write_read(ADDR, vec![0x3B], bytes)]);
        let mut imu = Mpu6050::new(i2c.clone(), ADDR, AccelRange::G2, GyroRange::Dps250);
        let s = imu.read_sample().expect("reads");
        assert_eq!(s.accel, [16384, -16384, 1]);
        assert_eq!(s.temperature_raw, -3501);
        assert_eq!(s.gyro, [32767, -32768, 0x1234]);
        i2c.done();
    }

    #[test]
    fn die_temperature_follows_the_register_map_formula() {
        // raw −3501: −3501/340 + 36.53 = 26.23 °C → 262 tenths.
        let s = ImuSample {
            temperature_raw: -3501,
            ..ImuSample::default()
        };
        assert_eq!(s.temperature_deci_celsius(), 262);
        // Extremes stay finite and in range.
        let hot = ImuSample {
            temperature_raw: i16::MAX,
            ..ImuSample::default()
        };
        let cold = ImuSample {
            temperature_raw: i16::MIN,
            ..ImuSample::default()
        };
        assert_eq!(hot.temperature_deci_celsius(), 1329);
        assert_eq!(cold.temperature_deci_celsius(), -598);
    }

    #[test]
    fn sensitivities_match_the_datasheet_table() {
        assert_eq!(AccelRange::G2.counts_per_g(), 16384);
        assert_eq!(AccelRange::G16.counts_per_g(), 2048);
        assert_eq!(GyroRange::Dps250.counts_per_10_dps(), 1310);
        assert_eq!(GyroRange::Dps2000.counts_per_10_dps(), 164);
    }

    #[test]
    fn bus_errors_propagate_from_the_burst() {
        let mut i2c =
            Mock::new(&[T::write_read(ADDR, vec![0x3B], vec![0; 14]).with_error(ErrorKind::Bus)]);
        let mut imu = Mpu6050::new(i2c.clone(), ADDR, AccelRange::G2, GyroRange::Dps250);
        let err = imu.read_sample().expect_err("bus fails");
        assert_eq!(err, Mpu6050Error::Bus(ErrorKind::Bus));
        assert_eq!(err.kind(), ErrorKind::Bus);
        i2c.done();
    }
}
