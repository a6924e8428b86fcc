//! Big-endian register access over I²C, shared by the I²C drivers.
//!
//! Two addressing flavours exist on the board: 8-bit register indices
//! (INA219, MPU-6050) and 16-bit indices sent most significant byte first
//! (VL53L1X). Multi-byte values are big-endian in every part used here.
//!
//! What it must not know: any register map; it moves bytes only.
//!
//! Invariant: every function performs exactly one bus transaction
//! (`write` or `write_read`) and returns the bus error unchanged.

use embedded_hal::i2c::I2c;

/// Reads `buf.len()` bytes starting at 8-bit register `reg`.
pub(crate) fn read8<I: I2c>(
    i2c: &mut I,
    addr: u8,
    reg: u8,
    buf: &mut [u8],
) -> Result<(), I::Error> {
    i2c.write_read(addr, &[reg], buf)
}

/// Reads one big-endian 16-bit register at 8-bit index `reg`.
pub(crate) fn read8_u16<I: I2c>(i2c: &mut I, addr: u8, reg: u8) -> Result<u16, I::Error> {
    let mut buf = [0u8; 2];
    read8(i2c, addr, reg, &mut buf)?;
    Ok(u16::from_be_bytes(buf))
}

/// Reads one byte at 8-bit index `reg`.
pub(crate) fn read8_u8<I: I2c>(i2c: &mut I, addr: u8, reg: u8) -> Result<u8, I::Error> {
    let mut buf = [0u8; 1];
    read8(i2c, addr, reg, &mut buf)?;
    Ok(buf[0])
}

/// Writes one byte at 8-bit index `reg`.
pub(crate) fn write8_u8<I: I2c>(i2c: &mut I, addr: u8, reg: u8, value: u8) -> Result<(), I::Error> {
    i2c.write(addr, &[reg, value])
}

/// Writes one big-endian 16-bit register at 8-bit index `reg`.
pub(crate) fn write8_u16<I: I2c>(
    i2c: &mut I,
    addr: u8,
    reg: u8,
    value: u16,
) -> Result<(), I::Error> {
    let [hi, lo] = value.to_be_bytes();
    i2c.write(addr, &[reg, hi, lo])
}

/// Reads `buf.len()` bytes starting at 16-bit register `reg`.
pub(crate) fn read16<I: I2c>(
    i2c: &mut I,
    addr: u8,
    reg: u16,
    buf: &mut [u8],
) -> Result<(), I::Error> {
    i2c.write_read(addr, &reg.to_be_bytes(), buf)
}

/// Writes one byte at 16-bit register `reg`.
pub(crate) fn write16_u8<I: I2c>(
    i2c: &mut I,
    addr: u8,
    reg: u16,
    value: u8,
) -> Result<(), I::Error> {
    let [hi, lo] = reg.to_be_bytes();
    i2c.write(addr, &[hi, lo, value])
}
