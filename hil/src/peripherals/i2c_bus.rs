//! A virtual I²C bus: routes each transaction by 7-bit address to the
//! virtual devices on it, byte by byte, as the wire would.
//!
//! Semantics follow embedded-hal 1.0's `I2c::transaction` contract:
//! adjacent operations of the same direction are one phase (no restart), a
//! change of direction is a repeated start, and the transaction ends with a
//! stop. Devices see `start_write`/`write_byte`, `start_read`/`read_byte`
//! and `stop`, so register-pointer behaviour (auto-increment, pointer set by
//! the first bytes of a write) lives in each device, where the datasheet
//! puts it.
//!
//! What it must not know: any register map, or what the devices measure.
//!
//! Invariants:
//! - an address nobody acknowledges (unknown, in reset, or above 0x7F)
//!   fails with [`ErrorKind::NoAcknowledge`]`(Address)` and touches no
//!   device;
//! - several devices answering one address all receive writes (a general
//!   broadcast, as on a real bus, where that is how an unconfigured group of
//!   VL53L1X all move at once), but a read from them is a bus error
//!   ([`ErrorKind::Bus`]): two parts would drive SDA against each other;
//! - no operation panics, whatever the bytes or buffer lengths.

use super::Shared;
use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// A device on the virtual bus, driven one byte at a time.
pub trait I2cTarget: Send {
    /// The 7-bit address it answers now.
    fn address(&self) -> u8;
    /// Whether it acknowledges its address at all (powered, out of reset).
    fn acknowledges(&self) -> bool {
        true
    }
    /// A write phase begins (after a start or repeated start).
    fn start_write(&mut self);
    /// One byte of a write phase.
    fn write_byte(&mut self, byte: u8);
    /// A read phase begins (after a repeated start).
    fn start_read(&mut self);
    /// One byte of a read phase.
    fn read_byte(&mut self) -> u8;
    /// The transaction ended with a stop.
    fn stop(&mut self);
}

/// What a virtual bus transaction failed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VirtualI2cError(pub ErrorKind);

impl embedded_hal::i2c::Error for VirtualI2cError {
    fn kind(&self) -> ErrorKind {
        self.0
    }
}

type Target = Arc<Mutex<dyn I2cTarget>>;

/// The bus: a cheap handle (clone one into each driver) over a fixed set of
/// devices.
#[derive(Clone, Default)]
pub struct VirtualI2c {
    targets: Arc<[Target]>,
}

impl core::fmt::Debug for VirtualI2c {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("VirtualI2c")
            .field("devices", &self.targets.len())
            .finish()
    }
}

impl<T: I2cTarget + 'static> Shared<T> {
    /// This device as a bus target.
    fn as_target(&self) -> Target {
        self.0.clone()
    }
}

fn lock(t: &Target) -> MutexGuard<'_, dyn I2cTarget + 'static> {
    t.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Collects the devices of a bus before it is handed to drivers.
#[derive(Default)]
pub struct VirtualI2cBuilder {
    targets: Vec<Target>,
}

impl VirtualI2cBuilder {
    /// Attaches `device`; the caller keeps its handle to present values.
    #[must_use = "the device is on the bus only if the returned builder is built"]
    pub fn attach<T: I2cTarget + 'static>(mut self, device: &Shared<T>) -> Self {
        self.targets.push(device.as_target());
        self
    }

    /// The finished bus.
    #[must_use = "a bus nobody holds serves no driver"]
    pub fn build(self) -> VirtualI2c {
        VirtualI2c {
            targets: self.targets.into(),
        }
    }
}

impl VirtualI2c {
    /// Starts a bus with no devices.
    #[must_use = "a builder does nothing until built"]
    pub fn builder() -> VirtualI2cBuilder {
        VirtualI2cBuilder::default()
    }

    const NACK: VirtualI2cError =
        VirtualI2cError(ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address));
}

impl ErrorType for VirtualI2c {
    type Error = VirtualI2cError;
}

impl I2c for VirtualI2c {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), Self::Error> {
        if address > 0x7F {
            return Err(Self::NACK);
        }
        let mut answering: Vec<MutexGuard<'_, dyn I2cTarget>> = self
            .targets
            .iter()
            .map(lock)
            .filter(|t| t.acknowledges() && t.address() == address)
            .collect();
        if answering.is_empty() {
            return Err(Self::NACK);
        }
        let reads = operations
            .iter()
            .any(|op| matches!(op, Operation::Read(b) if !b.is_empty()));
        if reads && answering.len() > 1 {
            return Err(VirtualI2cError(ErrorKind::Bus));
        }
        let mut writing: Option<bool> = None;
        for op in operations.iter_mut() {
            match op {
                Operation::Write(bytes) => {
                    for t in answering.iter_mut() {
                        if writing != Some(true) {
                            t.start_write();
                        }
                        for &b in bytes.iter() {
                            t.write_byte(b);
                        }
                    }
                    writing = Some(true);
                }
                Operation::Read(buf) => {
                    for t in answering.iter_mut() {
                        if writing != Some(false) {
                            t.start_read();
                        }
                        for b in buf.iter_mut() {
                            *b = t.read_byte();
                        }
                    }
                    writing = Some(false);
                }
            }
        }
        for t in answering.iter_mut() {
            t.stop();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-register echo device: writes store, reads return the store.
    #[derive(Default)]
    struct Echo {
        address: u8,
        value: u8,
        starts: u32,
    }

    impl I2cTarget for Echo {
        fn address(&self) -> u8 {
            self.address
        }
        fn start_write(&mut self) {
            self.starts += 1;
        }
        fn write_byte(&mut self, byte: u8) {
            self.value = byte;
        }
        fn start_read(&mut self) {
            self.starts += 1;
        }
        fn read_byte(&mut self) -> u8 {
            self.value
        }
        fn stop(&mut self) {}
    }

    fn echo(address: u8) -> Shared<Echo> {
        Shared::new(Echo {
            address,
            ..Echo::default()
        })
    }

    #[test]
    fn an_unknown_address_is_not_acknowledged() {
        let a = echo(0x10);
        let mut bus = VirtualI2c::builder().attach(&a).build();
        let err = bus.write(0x11, &[1]).expect_err("nobody at 0x11");
        assert_eq!(
            embedded_hal::i2c::Error::kind(&err),
            ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
        );
        assert!(bus.write(0x90, &[1]).is_err(), "not a 7-bit address");
        assert_eq!(a.lock().starts, 0);
    }

    #[test]
    fn transactions_reach_only_the_addressed_device() {
        let (a, b) = (echo(0x10), echo(0x20));
        let mut bus = VirtualI2c::builder().attach(&a).attach(&b).build();
        bus.write(0x20, &[42]).expect("acknowledged");
        let mut buf = [0u8; 2];
        bus.write_read(0x20, &[7], &mut buf).expect("acknowledged");
        assert_eq!(buf, [7, 7]);
        assert_eq!(a.lock().value, 0);
    }

    #[test]
    fn adjacent_writes_are_one_phase_and_a_direction_change_restarts() {
        let a = echo(0x10);
        let mut bus = VirtualI2c::builder().attach(&a).build();
        let mut buf = [0u8; 1];
        bus.transaction(
            0x10,
            &mut [
                Operation::Write(&[1]),
                Operation::Write(&[2]),
                Operation::Read(&mut buf),
            ],
        )
        .expect("acknowledged");
        assert_eq!(a.lock().starts, 2);
        assert_eq!(buf, [2]);
    }

    #[test]
    fn two_devices_on_one_address_take_writes_but_cannot_be_read() {
        let (a, b) = (echo(0x29), echo(0x29));
        let mut bus = VirtualI2c::builder().attach(&a).attach(&b).build();
        bus.write(0x29, &[5]).expect("both acknowledge");
        assert_eq!((a.lock().value, b.lock().value), (5, 5));
        let mut buf = [0u8; 1];
        let err = bus.read(0x29, &mut buf).expect_err("collision");
        assert_eq!(err, VirtualI2cError(ErrorKind::Bus));
    }
}
