//! A virtual MPU-6050 IMU: the firmware driver's register map ([`regs`])
//! answering from a presented specific force, angular rate and die
//! temperature.
//!
//! Encoding, from the register map document (RM-MPU-6000A-00):
//! - accelerometer: `counts = a / g₀ · LSB/g` at the AFS_SEL range written
//!   to ACCEL_CONFIG, big-endian `i16`, saturating at the range;
//! - gyroscope: `counts = ω[°/s] · LSB/(°/s)` at the FS_SEL range written to
//!   GYRO_CONFIG;
//! - temperature: `raw = (T − 36.53) · 340`;
//! - the sensitivities come from the driver's own [`AccelRange`] and
//!   [`GyroRange`] tables, never a second copy;
//! - PWR_MGMT_1 powers up with SLEEP set; asleep, the data registers hold
//!   their last values (zeros after power-on), as on the part.
//!
//! Axes: the twin reports the sensor's own axes and the reference board
//! mounts the chip x forward, z up, so chip axes are body axes here too.
//!
//! What it must not know: the twin, the robot's motion, or channel indices.
//!
//! Invariant: registers hold only finite, saturated conversions; byte
//! registers auto-increment like the part's burst reads.

use super::i2c_bus::I2cTarget;
use super::{Shared, clamp_span};
use emergent_firmware::board::mpu6050::{AccelRange, GyroRange, regs};

/// Standard gravity, m/s², the g the accelerometer's LSB/g refers to.
pub const STANDARD_GRAVITY_M_S2: f32 = 9.806_65;
/// The die temperature span the part is specified over, °C.
pub const TEMPERATURE_SPAN_C: (f32, f32) = (-40.0, 85.0);

const ACCEL_RANGES: [AccelRange; 4] = [
    AccelRange::G2,
    AccelRange::G4,
    AccelRange::G8,
    AccelRange::G16,
];
const GYRO_RANGES: [GyroRange; 4] = [
    GyroRange::Dps250,
    GyroRange::Dps500,
    GyroRange::Dps1000,
    GyroRange::Dps2000,
];

fn full_scale_field(value: u8) -> usize {
    usize::from((value >> regs::FULL_SCALE_SHIFT) & 0b11)
}

/// State of one MPU-6050.
#[derive(Debug, Clone)]
pub struct VirtualMpu6050 {
    address: u8,
    registers: [u8; 256],
    pointer: u8,
    first_write_byte: bool,
}

impl VirtualMpu6050 {
    /// A part at `address`, at power-on (asleep, ±2 g, ±250 °/s).
    pub fn new(address: u8) -> Shared<Self> {
        let mut part = Self {
            address,
            registers: [0; 256],
            pointer: 0,
            first_write_byte: false,
        };
        part.power_cycle();
        Shared::new(part)
    }

    /// Power loss: registers back to their reset values.
    pub fn power_cycle(&mut self) {
        self.registers = [0; 256];
        self.registers[usize::from(regs::PWR_MGMT_1)] = regs::PWR_MGMT_1_SLEEP;
        self.registers[usize::from(regs::WHO_AM_I)] = regs::WHO_AM_I_VALUE;
    }

    /// The accelerometer range the firmware selected.
    pub fn accel_range(&self) -> AccelRange {
        ACCEL_RANGES[full_scale_field(self.registers[usize::from(regs::ACCEL_CONFIG)])]
    }

    /// The gyroscope range the firmware selected.
    pub fn gyro_range(&self) -> GyroRange {
        GYRO_RANGES[full_scale_field(self.registers[usize::from(regs::GYRO_CONFIG)])]
    }

    fn asleep(&self) -> bool {
        self.registers[usize::from(regs::PWR_MGMT_1)] & regs::PWR_MGMT_1_SLEEP != 0
    }

    fn put_word(&mut self, reg: u8, value: i16) {
        let [hi, lo] = value.to_be_bytes();
        let i = usize::from(reg);
        self.registers[i] = hi;
        self.registers[i + 1] = lo;
    }

    /// One sample: specific force in m/s² and angular rate in rad/s along
    /// the chip's x, y, z, and the die temperature in °C. Returns, per input
    /// (ax, ay, az, gx, gy, gz, T), whether it lay outside the selected
    /// range and saturated; NaN reads 0 (T: 25 °C). Asleep, nothing
    /// changes in the data registers, but the spans are still reported.
    pub fn present(
        &mut self,
        accel_m_s2: [f32; 3],
        gyro_rad_s: [f32; 3],
        temperature_c: f32,
    ) -> [bool; 7] {
        let per_g = f32::from(self.accel_range().counts_per_g());
        let per_10_dps = f32::from(self.gyro_range().counts_per_10_dps());
        let accel_span = 32_768.0 / per_g * STANDARD_GRAVITY_M_S2;
        let gyro_span = (32_768.0 * 10.0 / per_10_dps).to_radians();
        let mut out = [false; 7];
        let mut words = [0i16; 7];
        for axis in 0..3 {
            let (a, a_out) = clamp_span(accel_m_s2[axis], -accel_span, accel_span, 0.0);
            words[axis] = (a / STANDARD_GRAVITY_M_S2 * per_g).round() as i16;
            out[axis] = a_out;
            let (w, w_out) = clamp_span(gyro_rad_s[axis], -gyro_span, gyro_span, 0.0);
            words[4 + axis] = (w.to_degrees() * per_10_dps / 10.0).round() as i16;
            out[3 + axis] = w_out;
        }
        let (lo, hi) = TEMPERATURE_SPAN_C;
        let (t, t_out) = clamp_span(temperature_c, lo, hi, 25.0);
        let centi_offset = regs::TEMP_OFFSET_CENTI_C as f32 / 100.0;
        words[3] = ((t - centi_offset) * regs::TEMP_COUNTS_PER_DEGREE as f32).round() as i16;
        out[6] = t_out;
        if !self.asleep() {
            for (i, w) in words.iter().enumerate() {
                self.put_word(regs::ACCEL_XOUT_H + 2 * i as u8, *w);
            }
        }
        out
    }

    fn writable(reg: u8) -> bool {
        matches!(
            reg,
            regs::SMPLRT_DIV
                | regs::CONFIG
                | regs::GYRO_CONFIG
                | regs::ACCEL_CONFIG
                | regs::PWR_MGMT_1
        )
    }
}

impl I2cTarget for VirtualMpu6050 {
    fn address(&self) -> u8 {
        self.address
    }
    fn start_write(&mut self) {
        self.first_write_byte = true;
    }
    fn write_byte(&mut self, byte: u8) {
        if self.first_write_byte {
            self.pointer = byte;
            self.first_write_byte = false;
            return;
        }
        let reg = self.pointer;
        if reg == regs::PWR_MGMT_1 && byte & 0x80 != 0 {
            // DEVICE_RESET.
            self.power_cycle();
        } else if Self::writable(reg) {
            self.registers[usize::from(reg)] = byte;
        }
        self.pointer = self.pointer.wrapping_add(1);
    }
    fn start_read(&mut self) {}
    fn read_byte(&mut self) -> u8 {
        let byte = self.registers[usize::from(self.pointer)];
        self.pointer = self.pointer.wrapping_add(1);
        byte
    }
    fn stop(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::peripherals::VirtualI2c;
    use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
    use emergent_firmware::board::Mpu6050;
    use emergent_firmware::board::reference::{IMU_ACCEL, IMU_GYRO};

    fn rig() -> (Shared<VirtualMpu6050>, Mpu6050<VirtualI2c>) {
        let part = VirtualMpu6050::new(regs::ADDRESS_AD0_LOW);
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut imu = Mpu6050::new(bus, regs::ADDRESS_AD0_LOW, IMU_ACCEL, IMU_GYRO);
        imu.init().expect("a genuine part");
        (part, imu)
    }

    #[test]
    fn the_driver_reads_back_the_presented_motion_in_counts() {
        let (part, mut imu) = rig();
        // At rest: +1 g up reads 8192 at ±4 g. A 90 °/s yaw reads
        // 90 · 65.5 = 5895 at ±500 °/s.
        let out = part.lock().present(
            [0.0, -STANDARD_GRAVITY_M_S2 / 2.0, STANDARD_GRAVITY_M_S2],
            [0.0, 0.0, 90f32.to_radians()],
            26.23,
        );
        assert_eq!(out, [false; 7]);
        let s = imu.read_sample().expect("reads");
        assert_eq!(s.accel, [0, -4096, 8192]);
        assert!((i32::from(s.gyro[2]) - 5895).abs() <= 1, "{:?}", s.gyro);
        assert_eq!(s.temperature_deci_celsius(), 262);
    }

    #[test]
    fn the_ranges_are_the_ones_the_firmware_wrote() {
        let (part, _imu) = rig();
        let p = part.lock();
        assert_eq!(p.accel_range(), IMU_ACCEL);
        assert_eq!(p.gyro_range(), IMU_GYRO);
    }

    #[test]
    fn motion_beyond_the_range_saturates_like_the_part() {
        let (part, mut imu) = rig();
        let out = part.lock().present(
            [100.0, -1.0e30, f32::NAN],
            [1.0e9, f32::NEG_INFINITY, 0.0],
            200.0,
        );
        assert_eq!(out, [true, true, true, true, true, false, true]);
        let s = imu.read_sample().expect("reads");
        assert_eq!(s.accel, [i16::MAX, i16::MIN, 0]);
        assert_eq!(s.gyro, [i16::MAX, i16::MIN, 0]);
        assert_eq!(s.temperature_deci_celsius(), 850);
    }

    #[test]
    fn an_asleep_part_holds_its_data_registers() {
        let part = VirtualMpu6050::new(regs::ADDRESS_AD0_LOW);
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut imu = Mpu6050::new(bus, regs::ADDRESS_AD0_LOW, IMU_ACCEL, IMU_GYRO);
        part.lock().present([1.0; 3], [1.0; 3], 30.0);
        assert_eq!(imu.read_sample().expect("reads").accel, [0, 0, 0]);
        imu.init().expect("a genuine part");
        part.lock()
            .present([STANDARD_GRAVITY_M_S2, 0.0, 0.0], [0.0; 3], 30.0);
        imu.sleep().expect("acknowledged");
        part.lock().present([0.0; 3], [0.0; 3], 30.0);
        assert_eq!(imu.read_sample().expect("reads").accel, [8192, 0, 0]);
    }

    #[test]
    fn the_other_ad0_address_is_not_acknowledged() {
        let part = VirtualMpu6050::new(regs::ADDRESS_AD0_LOW);
        let bus = VirtualI2c::builder().attach(&part).build();
        let mut imu = Mpu6050::new(bus, regs::ADDRESS_AD0_HIGH, IMU_ACCEL, IMU_GYRO);
        let err = imu.init().expect_err("nobody at 0x69");
        assert_eq!(
            err.kind(),
            ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
        );
    }
}
