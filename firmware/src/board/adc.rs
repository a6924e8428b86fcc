//! A small ADC trait of our own, and the analogue parts read through it:
//! photodiodes, a linear temperature sensor and a microphone envelope.
//!
//! embedded-hal 1.0 has no ADC trait, so [`Adc`] is the seam: the ESP32-C3
//! binary implements it over esp-hal's one-shot ADC, the rig over a virtual
//! channel that quantises the twin's voltage. One [`Adc`] value is one
//! already-configured input (pin, attenuation, width).
//!
//! What it must not know: pins, attenuation registers, or which channel of
//! the body a reading lands in.
//!
//! Counts produced here:
//! - light and sound levels are **per mille of ADC full scale**
//!   (`0..=1000`), so a body schema does not change when the ADC width does;
//! - temperature is in **tenths of a degree Celsius** from a linear
//!   analogue sensor (MCP9700A / TMP36 class: `V = offset + slope · T`).
//!   A linear part is chosen over an NTC because it converts with one
//!   multiply and one divide, needs no logarithm or table on the tick path,
//!   and its datasheet accuracy (±2 °C) is all a homeostatic body needs.
//!
//! Invariants:
//! - a raw value above [`Adc::full_scale`] is clamped to it, never trusted;
//! - a zero full scale or zero slope is an error, never a division by zero;
//! - every conversion is integer arithmetic and saturates instead of
//!   overflowing.

/// One analogue input. `read_raw` returns a conversion code in
/// `0..=full_scale()`.
pub trait Adc {
    /// The error of one conversion.
    type Error;
    /// Performs one conversion and returns its raw code.
    fn read_raw(&mut self) -> Result<u16, Self::Error>;
    /// The largest code the converter produces (4095 for 12 bits). Must not
    /// be 0; the drivers refuse to convert if it is.
    fn full_scale(&self) -> u16;
}

/// Largest light or sound level: per mille of full scale.
pub const LEVEL_MAX: u16 = 1000;

/// Why an analogue reading failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdcError<E> {
    /// The converter itself failed.
    Adc(E),
    /// The converter reports a full scale of 0, or the sensor's slope is 0:
    /// no count can be computed.
    ZeroScale,
}

/// `raw` (clamped to `full_scale`) as per mille of `full_scale`.
fn permille<E>(raw: u16, full_scale: u16) -> Result<u16, AdcError<E>> {
    if full_scale == 0 {
        return Err(AdcError::ZeroScale);
    }
    let raw = u32::from(raw.min(full_scale));
    let level = raw * u32::from(LEVEL_MAX) / u32::from(full_scale);
    // raw <= full_scale, so level <= 1000.
    Ok(level.min(u32::from(LEVEL_MAX)) as u16)
}

/// How a photodiode's voltage moves with light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightPolarity {
    /// Photodiode current into a load resistor to ground: more light, higher
    /// voltage. The reference wiring.
    BrighterIsHigher,
    /// Photodiode (or LDR) pulling down against a pull-up: more light, lower
    /// voltage. The driver inverts, so the level still rises with light.
    BrighterIsLower,
}

/// A photodiode on one ADC input, read as a light level `0..=1000`.
#[derive(Debug)]
pub struct Photodiode<A> {
    adc: A,
    polarity: LightPolarity,
}

impl<A: Adc> Photodiode<A> {
    /// A photodiode wired as `polarity` describes.
    pub fn new(adc: A, polarity: LightPolarity) -> Self {
        Self { adc, polarity }
    }

    /// Light level in per mille of full scale; higher is brighter whatever
    /// the wiring.
    pub fn read_level(&mut self) -> Result<u16, AdcError<A::Error>> {
        let raw = self.adc.read_raw().map_err(AdcError::Adc)?;
        let level = permille(raw, self.adc.full_scale())?;
        Ok(match self.polarity {
            LightPolarity::BrighterIsHigher => level,
            LightPolarity::BrighterIsLower => LEVEL_MAX - level,
        })
    }

    /// Gives the ADC input back.
    pub fn release(self) -> A {
        self.adc
    }
}

/// A linear analogue temperature sensor's transfer function,
/// `V = offset + slope · T`, in integer units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinearSensor {
    /// Output at 0 °C, in µV.
    pub offset_uv: i32,
    /// Output change per 0.1 °C, in µV (negative for falling parts).
    pub uv_per_decidegree: i32,
}

impl LinearSensor {
    /// Microchip MCP9700A: 500 mV at 0 °C, 10.0 mV/°C, −40..=125 °C.
    pub const MCP9700A: Self = Self {
        offset_uv: 500_000,
        uv_per_decidegree: 1_000,
    };
    /// Analog Devices TMP36: 500 mV at 0 °C (750 mV at 25 °C), 10 mV/°C.
    pub const TMP36: Self = Self {
        offset_uv: 500_000,
        uv_per_decidegree: 1_000,
    };
    /// Microchip MCP9701A: 400 mV at 0 °C, 19.5 mV/°C.
    pub const MCP9701A: Self = Self {
        offset_uv: 400_000,
        uv_per_decidegree: 1_950,
    };
}

/// Lowest temperature the reference parts are specified for, in 0.1 °C.
pub const TEMPERATURE_MIN_DECI_C: i16 = -400;
/// Highest temperature the reference parts are specified for, in 0.1 °C.
pub const TEMPERATURE_MAX_DECI_C: i16 = 1250;

/// A linear temperature sensor on one ADC input, read in 0.1 °C.
#[derive(Debug)]
pub struct LinearTemperature<A> {
    adc: A,
    full_scale_mv: u16,
    sensor: LinearSensor,
}

impl<A: Adc> LinearTemperature<A> {
    /// `full_scale_mv` is the input voltage at the ADC's full-scale code
    /// (for the ESP32-C3 at 11 dB attenuation, about 2500 mV).
    pub fn new(adc: A, full_scale_mv: u16, sensor: LinearSensor) -> Self {
        Self {
            adc,
            full_scale_mv,
            sensor,
        }
    }

    /// Temperature in tenths of a degree Celsius, clamped to the parts'
    /// specified range `TEMPERATURE_MIN_DECI_C..=TEMPERATURE_MAX_DECI_C`.
    pub fn read_deci_celsius(&mut self) -> Result<i16, AdcError<A::Error>> {
        let raw = self.adc.read_raw().map_err(AdcError::Adc)?;
        let full_scale = self.adc.full_scale();
        if full_scale == 0 || self.sensor.uv_per_decidegree == 0 {
            return Err(AdcError::ZeroScale);
        }
        let raw = i64::from(raw.min(full_scale));
        let uv = raw * i64::from(self.full_scale_mv) * 1000 / i64::from(full_scale);
        let deci =
            (uv - i64::from(self.sensor.offset_uv)) / i64::from(self.sensor.uv_per_decidegree);
        let deci = deci.clamp(
            i64::from(TEMPERATURE_MIN_DECI_C),
            i64::from(TEMPERATURE_MAX_DECI_C),
        );
        Ok(deci as i16)
    }

    /// Gives the ADC input back.
    pub fn release(self) -> A {
        self.adc
    }
}

/// An electret or MEMS microphone with an analogue output biased at mid
/// supply, read as a sound level: the peak-to-peak swing over a short burst
/// of conversions, per mille of full scale.
///
/// Peak-to-peak rather than RMS: it needs no multiply or square root and
/// tracks loudness monotonically, which is all the organism uses.
#[derive(Debug)]
pub struct Microphone<A> {
    adc: A,
}

impl<A: Adc> Microphone<A> {
    /// A microphone on `adc`.
    pub fn new(adc: A) -> Self {
        Self { adc }
    }

    /// Reads `samples` conversions (bounded work: exactly that many) and
    /// returns their peak-to-peak swing in per mille of full scale. Zero
    /// samples give 0.
    pub fn read_level(&mut self, samples: u16) -> Result<u16, AdcError<A::Error>> {
        let full_scale = self.adc.full_scale();
        if full_scale == 0 {
            return Err(AdcError::ZeroScale);
        }
        let (mut lo, mut hi) = (u16::MAX, 0u16);
        for _ in 0..samples {
            let raw = self.adc.read_raw().map_err(AdcError::Adc)?.min(full_scale);
            lo = lo.min(raw);
            hi = hi.max(raw);
        }
        if samples == 0 {
            return Ok(0);
        }
        permille(hi - lo, full_scale)
    }

    /// Gives the ADC input back.
    pub fn release(self) -> A {
        self.adc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scripted converter: returns `codes` in order, then errors.
    struct ScriptedAdc<'a> {
        codes: &'a [u16],
        next: usize,
        full_scale: u16,
    }

    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    struct Exhausted;

    impl<'a> ScriptedAdc<'a> {
        fn new(full_scale: u16, codes: &'a [u16]) -> Self {
            Self {
                codes,
                next: 0,
                full_scale,
            }
        }
    }

    impl Adc for ScriptedAdc<'_> {
        type Error = Exhausted;
        fn read_raw(&mut self) -> Result<u16, Exhausted> {
            let code = self.codes.get(self.next).copied().ok_or(Exhausted)?;
            self.next += 1;
            Ok(code)
        }
        fn full_scale(&self) -> u16 {
            self.full_scale
        }
    }

    #[test]
    fn photodiode_level_spans_zero_to_one_thousand() {
        let mut pd = Photodiode::new(
            ScriptedAdc::new(4095, &[0, 4095, 2048]),
            LightPolarity::BrighterIsHigher,
        );
        assert_eq!(pd.read_level(), Ok(0));
        assert_eq!(pd.read_level(), Ok(1000));
        assert_eq!(pd.read_level(), Ok(500));
    }

    #[test]
    fn inverted_photodiode_still_rises_with_light() {
        let mut pd = Photodiode::new(
            ScriptedAdc::new(4095, &[0, 4095]),
            LightPolarity::BrighterIsLower,
        );
        assert_eq!(pd.read_level(), Ok(1000));
        assert_eq!(pd.read_level(), Ok(0));
    }

    #[test]
    fn codes_above_full_scale_are_clamped_not_trusted() {
        let mut pd = Photodiode::new(
            ScriptedAdc::new(4095, &[u16::MAX]),
            LightPolarity::BrighterIsHigher,
        );
        assert_eq!(pd.read_level(), Ok(1000));
    }

    #[test]
    fn a_zero_full_scale_is_an_error_not_a_division_by_zero() {
        let mut pd = Photodiode::new(ScriptedAdc::new(0, &[5]), LightPolarity::BrighterIsHigher);
        assert_eq!(pd.read_level(), Err(AdcError::ZeroScale));
        let mut mic = Microphone::new(ScriptedAdc::new(0, &[5]));
        assert_eq!(mic.read_level(4), Err(AdcError::ZeroScale));
        let mut t = LinearTemperature::new(ScriptedAdc::new(0, &[5]), 2500, LinearSensor::MCP9700A);
        assert_eq!(t.read_deci_celsius(), Err(AdcError::ZeroScale));
    }

    #[test]
    fn converter_errors_propagate() {
        let mut pd = Photodiode::new(ScriptedAdc::new(4095, &[]), LightPolarity::BrighterIsHigher);
        assert_eq!(pd.read_level(), Err(AdcError::Adc(Exhausted)));
        let mut mic = Microphone::new(ScriptedAdc::new(4095, &[1, 2]));
        assert_eq!(mic.read_level(3), Err(AdcError::Adc(Exhausted)));
    }

    #[test]
    fn mcp9700a_reads_750_mv_as_25_degrees() {
        // Datasheet: V_OUT = 500 mV + 10 mV/°C · T, so 750 mV is 25.0 °C.
        // With a 2500 mV full scale on 12 bits, 750 mV is code 1228.5;
        // code 1229 is 750.2 mV, i.e. 25.0 °C after truncation.
        let mut t = LinearTemperature::new(
            ScriptedAdc::new(4095, &[1229, 819]),
            2500,
            LinearSensor::MCP9700A,
        );
        assert_eq!(t.read_deci_celsius(), Ok(250));
        // Code 819 is 500.0 mV: 0 °C.
        assert_eq!(t.read_deci_celsius(), Ok(0));
    }

    #[test]
    fn temperature_saturates_at_the_specified_range() {
        // 0 mV would be −50 °C and 2500 mV would be 200 °C: both outside the
        // part's −40..=125 °C.
        let mut t = LinearTemperature::new(
            ScriptedAdc::new(4095, &[0, 4095]),
            2500,
            LinearSensor::TMP36,
        );
        assert_eq!(t.read_deci_celsius(), Ok(TEMPERATURE_MIN_DECI_C));
        assert_eq!(t.read_deci_celsius(), Ok(TEMPERATURE_MAX_DECI_C));
    }

    #[test]
    fn a_zero_slope_sensor_is_refused() {
        let flat = LinearSensor {
            offset_uv: 0,
            uv_per_decidegree: 0,
        };
        let mut t = LinearTemperature::new(ScriptedAdc::new(4095, &[100]), 2500, flat);
        assert_eq!(t.read_deci_celsius(), Err(AdcError::ZeroScale));
    }

    #[test]
    fn microphone_level_is_peak_to_peak_over_the_burst() {
        let mut mic = Microphone::new(ScriptedAdc::new(4095, &[2048, 2457, 1638, 2048]));
        // Swing 2457 − 1638 = 819 codes = 200 per mille.
        assert_eq!(mic.read_level(4), Ok(200));
        assert_eq!(mic.read_level(0), Ok(0));
    }
}
