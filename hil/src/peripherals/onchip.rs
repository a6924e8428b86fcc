//! MCU-internal sources the firmware reads without a driver of its own in
//! `board`: the radio's RSSI and the die temperature sensor.
//!
//! On the ESP32-C3 both come from the chip's HAL as plain numbers (RSSI as
//! an `i8` in dBm from the radio, the die temperature from the on-chip
//! sensor), so the virtual parts hold exactly those numbers, already
//! quantised and saturated the way the chip reports them.
//!
//! What it must not know: the dock's beacon, the twin's thermal model, or
//! channel indices.
//!
//! Invariant: the held values are always inside the part's reporting range.

use super::clamp_span;

/// The radio's received signal strength.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VirtualRadio {
    rssi_dbm: i8,
}

impl Default for VirtualRadio {
    fn default() -> Self {
        Self {
            rssi_dbm: Self::SPAN_DBM.0,
        }
    }
}

impl VirtualRadio {
    /// What the radio reports, dBm: `-127` (nothing heard) to `0`.
    pub const SPAN_DBM: (i8, i8) = (-127, 0);

    /// One RSSI measurement, rounded to whole dBm. Returns whether it lay
    /// outside the reporting span (NaN reads as nothing heard).
    pub fn present(&mut self, rssi_dbm: f32) -> bool {
        let (lo, hi) = Self::SPAN_DBM;
        let (v, out) = clamp_span(rssi_dbm, f32::from(lo), f32::from(hi), f32::from(lo));
        self.rssi_dbm = v.round() as i8;
        out
    }

    /// The last RSSI, dBm.
    pub fn rssi_dbm(&self) -> i8 {
        self.rssi_dbm
    }
}

/// The MCU's die temperature sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VirtualDieSensor {
    deci_c: i16,
}

impl VirtualDieSensor {
    /// The span the ESP32-C3 sensor is specified over, °C.
    pub const SPAN_C: (f32, f32) = (-40.0, 125.0);

    /// One reading in °C, kept to 0.1 °C. Returns whether it lay outside
    /// the span (NaN reads 25 °C).
    pub fn present(&mut self, temperature_c: f32) -> bool {
        let (lo, hi) = Self::SPAN_C;
        let (t, out) = clamp_span(temperature_c, lo, hi, 25.0);
        self.deci_c = (t * 10.0).round() as i16;
        out
    }

    /// The last reading, 0.1 °C.
    pub fn deci_celsius(&self) -> i16 {
        self.deci_c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rssi_rounds_to_whole_dbm_and_saturates_at_the_span() {
        let mut r = VirtualRadio::default();
        assert_eq!(r.rssi_dbm(), -127);
        assert!(!r.present(-63.4));
        assert_eq!(r.rssi_dbm(), -63);
        assert!(r.present(12.0));
        assert_eq!(r.rssi_dbm(), 0);
        assert!(r.present(f32::NEG_INFINITY));
        assert_eq!(r.rssi_dbm(), -127);
        assert!(r.present(f32::NAN));
        assert_eq!(r.rssi_dbm(), -127);
    }

    #[test]
    fn the_die_sensor_keeps_tenths_and_saturates_at_its_span() {
        let mut t = VirtualDieSensor::default();
        assert!(!t.present(41.26));
        assert_eq!(t.deci_celsius(), 413);
        assert!(t.present(1.0e30));
        assert_eq!(t.deci_celsius(), 1250);
        assert!(t.present(f32::NAN));
        assert_eq!(t.deci_celsius(), 250);
    }
}
