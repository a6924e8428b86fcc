//! Virtual analogue inputs behind the firmware's
//! [`emergent_firmware::board::Adc`] trait: a presented input voltage,
//! quantised to the converter's bits and saturated at its rails.
//!
//! Two signal shapes cover the reference board:
//! - a steady level (photodiodes, the temperature sensor);
//! - a symmetric swing about a bias (the microphone, biased at mid supply):
//!   successive conversions alternate between `bias ± swing/2`, so a burst
//!   of any two or more conversions sees exactly the presented
//!   peak-to-peak swing, which is what the firmware's `Microphone` driver
//!   measures. The alternation is deterministic: no sampling phase, no
//!   random draw.
//!
//! Conversion: `code = round(V / V_fs · (2^bits − 1))`, clamped to
//! `0..=2^bits − 1` (the converter saturates at both rails).
//!
//! What it must not know: what the voltage stands for, the twin, or the
//! drivers' per-mille and 0.1 °C scalings.
//!
//! Invariant: `read_raw` never fails and never exceeds `full_scale()`;
//! `full_scale()` is never 0 (bits are held to 1..=16).

use super::{Shared, clamp_span};
use emergent_firmware::board::Adc;

/// What one input presents.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Signal {
    Level { volts: f32 },
    Swing { bias_v: f32, swing_v: f32 },
}

/// State of one analogue input.
#[derive(Clone, Debug)]
pub struct AdcInput {
    bits: u8,
    full_scale_v: f32,
    signal: Signal,
    pending: Signal,
    delayed: bool,
    high_half: bool,
    conversions: u64,
}

impl AdcInput {
    /// An input on a `bits`-bit converter (held to 1..=16) whose full-scale
    /// code stands for `full_scale_mv` (at least 1 mV).
    pub fn new(bits: u8, full_scale_mv: u16) -> Self {
        Self {
            bits: bits.clamp(1, 16),
            full_scale_v: f32::from(full_scale_mv.max(1)) / 1000.0,
            signal: Signal::Level { volts: 0.0 },
            pending: Signal::Level { volts: 0.0 },
            delayed: false,
            high_half: true,
            conversions: 0,
        }
    }

    /// The largest code.
    pub fn full_scale_code(&self) -> u16 {
        ((1u32 << self.bits) - 1) as u16
    }

    /// The input voltage at the full-scale code.
    pub fn full_scale_v(&self) -> f32 {
        self.full_scale_v
    }

    /// One tick of conversion latency: with `delayed`, conversions return
    /// what was presented one call earlier (a converter sampled at the end
    /// of the previous tick), otherwise what was presented last.
    pub fn set_delayed(&mut self, delayed: bool) {
        self.delayed = delayed;
    }

    fn apply(&mut self, signal: Signal) {
        if self.delayed {
            self.signal = core::mem::replace(&mut self.pending, signal);
        } else {
            self.signal = signal;
            self.pending = signal;
        }
    }

    /// Presents a steady `volts`; returns whether it lay outside the rails
    /// (it then saturates; NaN reads 0 V).
    pub fn set_level(&mut self, volts: f32) -> bool {
        let (v, out) = clamp_span(volts, 0.0, self.full_scale_v, 0.0);
        self.apply(Signal::Level { volts: v });
        out
    }

    /// Presents a swing of `swing_v` peak-to-peak about `bias_v`; returns
    /// whether any part of it lay outside the rails (it then clips; NaN
    /// reads as no swing at mid scale).
    pub fn set_swing(&mut self, bias_v: f32, swing_v: f32) -> bool {
        let mid = self.full_scale_v / 2.0;
        let (bias, bias_out) = clamp_span(bias_v, 0.0, self.full_scale_v, mid);
        let (swing, swing_out) = clamp_span(swing_v, 0.0, self.full_scale_v, 0.0);
        let clipped = bias - swing / 2.0 < 0.0 || bias + swing / 2.0 > self.full_scale_v;
        self.apply(Signal::Swing {
            bias_v: bias,
            swing_v: swing,
        });
        bias_out || swing_out || clipped
    }

    fn code(&self, volts: f32) -> u16 {
        let fs = self.full_scale_code();
        let code = (volts / self.full_scale_v * f32::from(fs)).round();
        (code.max(0.0) as u16).min(fs)
    }

    /// One conversion.
    pub fn convert(&mut self) -> u16 {
        self.conversions = self.conversions.saturating_add(1);
        match self.signal {
            Signal::Level { volts } => self.code(volts),
            Signal::Swing { bias_v, swing_v } => {
                self.high_half = !self.high_half;
                let sign = if self.high_half { 0.5 } else { -0.5 };
                self.code(bias_v + sign * swing_v)
            }
        }
    }

    /// Conversions since construction.
    pub fn conversions(&self) -> u64 {
        self.conversions
    }
}

/// One input as the firmware's drivers see it: a handle onto an
/// [`AdcInput`].
#[derive(Clone, Debug)]
pub struct VirtualAdc {
    input: Shared<AdcInput>,
    full_scale: u16,
}

impl VirtualAdc {
    /// A driver-side handle onto `input`.
    pub fn new(input: &Shared<AdcInput>) -> Self {
        let full_scale = input.lock().full_scale_code();
        Self {
            input: input.clone(),
            full_scale,
        }
    }
}

impl Adc for VirtualAdc {
    type Error = core::convert::Infallible;

    fn read_raw(&mut self) -> Result<u16, Self::Error> {
        Ok(self.input.lock().convert())
    }

    fn full_scale(&self) -> u16 {
        self.full_scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use emergent_firmware::board::{LightPolarity, LinearSensor, LinearTemperature, Microphone};
    use emergent_firmware::board::{Photodiode, adc::TEMPERATURE_MAX_DECI_C};

    fn input() -> Shared<AdcInput> {
        Shared::new(AdcInput::new(12, 2500))
    }

    #[test]
    fn a_photodiode_reads_the_presented_fraction_of_full_scale() {
        let inp = input();
        let mut pd = Photodiode::new(VirtualAdc::new(&inp), LightPolarity::BrighterIsHigher);
        assert!(!inp.lock().set_level(1.25));
        assert_eq!(pd.read_level(), Ok(500));
        // One code of 4095 is under a per mille: the level is exact to 1 ‰.
        inp.lock().set_level(0.6251);
        assert!((i32::from(pd.read_level().unwrap_or(0)) - 250).abs() <= 1);
    }

    #[test]
    fn the_converter_saturates_at_both_rails() {
        let inp = input();
        let mut pd = Photodiode::new(VirtualAdc::new(&inp), LightPolarity::BrighterIsHigher);
        assert!(inp.lock().set_level(3.3));
        assert_eq!(pd.read_level(), Ok(1000));
        assert!(inp.lock().set_level(-1.0));
        assert_eq!(pd.read_level(), Ok(0));
        assert!(inp.lock().set_level(f32::NAN));
        assert_eq!(pd.read_level(), Ok(0));
    }

    #[test]
    fn quantisation_is_to_the_converters_bits() {
        let mut a = AdcInput::new(12, 2500);
        a.set_level(2.5 / 4095.0 * 0.49);
        assert_eq!(a.convert(), 0);
        a.set_level(2.5 / 4095.0 * 0.51);
        assert_eq!(a.convert(), 1);
        let mut b = AdcInput::new(8, 2500);
        b.set_level(1.25);
        assert_eq!(b.convert(), 128);
        assert_eq!(AdcInput::new(0, 0).full_scale_code(), 1, "never zero");
    }

    #[test]
    fn with_latency_a_conversion_returns_the_previous_presentation() {
        let mut a = AdcInput::new(12, 2500);
        a.set_delayed(true);
        a.set_level(2.5);
        assert_eq!(
            a.convert(),
            0,
            "the first conversion is still the power-on level"
        );
        a.set_level(0.0);
        assert_eq!(a.convert(), 4095);
        a.set_delayed(false);
        a.set_level(1.25);
        assert_eq!(a.convert(), 2048);
    }

    #[test]
    fn a_linear_temperature_sensor_reads_the_presented_voltage() {
        let inp = input();
        let mut t = LinearTemperature::new(VirtualAdc::new(&inp), 2500, LinearSensor::MCP9700A);
        // MCP9700A at 25 °C: 750 mV.
        inp.lock().set_level(0.75);
        assert_eq!(t.read_deci_celsius(), Ok(250));
        inp.lock().set_level(99.0);
        assert_eq!(t.read_deci_celsius(), Ok(TEMPERATURE_MAX_DECI_C));
    }

    #[test]
    fn the_microphone_driver_sees_the_presented_swing() {
        let inp = input();
        let mut mic = Microphone::new(VirtualAdc::new(&inp));
        assert!(!inp.lock().set_swing(1.25, 0.5));
        // 0.5 V of 2.5 V: 200 ‰ within a code.
        let level = mic.read_level(32).unwrap_or(0);
        assert!((i32::from(level) - 200).abs() <= 1, "{level}");
        // A swing wider than the rails clips at both.
        assert!(inp.lock().set_swing(1.25, 10.0));
        assert_eq!(mic.read_level(32), Ok(1000));
        assert!(inp.lock().set_swing(f32::NAN, f32::INFINITY));
        assert_eq!(mic.read_level(32), Ok(1000));
    }
}
