//! A small ADC trait of our own, and the analogue parts read through it:
//! photodiodes, a linear temperature sensor, a microphone envelope and a
//! demodulating infrared receiver's strength output.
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
//!   and its datasheet accuracy (±2 °C) is all a homeostatic body needs;
//! - infrared carrier strength is in **tenths of a dB above the receiver's
//!   threshold**, from a logarithmic detector's output
//!   (`V = floor + slope · dB`): one linear conversion again, and a log
//!   reading spans a room (a hundredfold in distance is 40 dB) on one scale.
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

/// `raw` (clamped to `full_scale`) through `V = offset + slope · x`, as `x`
/// in the sensor's tenths, clamped to `lo..=hi`.
fn linear_tenths<E>(
    raw: u16,
    full_scale: u16,
    full_scale_mv: u16,
    offset_uv: i32,
    uv_per_tenth: i32,
    (lo, hi): (i16, i16),
) -> Result<i16, AdcError<E>> {
    if full_scale == 0 || uv_per_tenth == 0 {
        return Err(AdcError::ZeroScale);
    }
    let raw = i64::from(raw.min(full_scale));
    let uv = raw * i64::from(full_scale_mv) * 1000 / i64::from(full_scale);
    let tenths = (uv - i64::from(offset_uv)) / i64::from(uv_per_tenth);
    // Clamped into an i16 range, so the cast cannot truncate.
    Ok(tenths.clamp(i64::from(lo), i64::from(hi)) as i16)
}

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
        linear_tenths(
            raw,
            self.adc.full_scale(),
            self.full_scale_mv,
            self.sensor.offset_uv,
            self.sensor.uv_per_decidegree,
            (TEMPERATURE_MIN_DECI_C, TEMPERATURE_MAX_DECI_C),
        )
    }

    /// Gives the ADC input back.
    pub fn release(self) -> A {
        self.adc
    }
}

/// A demodulating infrared receiver's strength output: a photodiode, a
/// band-pass at the carrier and a logarithmic envelope detector, so the
/// output voltage rises linearly with the carrier's strength in dB:
/// `V = floor + slope · (dB above threshold)`, flat at `floor` at or below
/// the threshold and flat again at `span` above it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogDetector {
    /// Output with no carrier, or one at or below the threshold, in µV.
    pub floor_uv: i32,
    /// Output change per 0.1 dB of carrier strength, in µV.
    pub uv_per_deci_db: i32,
    /// Strength above the threshold at which the output saturates, 0.1 dB.
    pub span_deci_db: i16,
}

impl LogDetector {
    /// A 38 kHz receiver front end with an RSSI-style output: 200 mV with
    /// no carrier, 40 mV/dB, 50 dB of range (2.2 V at the top, inside an
    /// ESP32-C3 input at 11 dB attenuation).
    pub const IR_38KHZ: Self = Self {
        floor_uv: 200_000,
        uv_per_deci_db: 4_000,
        span_deci_db: 500,
    };
}

/// A demodulating infrared receiver on one ADC input, read as carrier
/// strength in 0.1 dB above its threshold, `0..=span_deci_db`.
#[derive(Debug)]
pub struct IrReceiver<A> {
    adc: A,
    full_scale_mv: u16,
    detector: LogDetector,
}

impl<A: Adc> IrReceiver<A> {
    /// `full_scale_mv` is the input voltage at the ADC's full-scale code.
    pub fn new(adc: A, full_scale_mv: u16, detector: LogDetector) -> Self {
        Self {
            adc,
            full_scale_mv,
            detector,
        }
    }

    /// Carrier strength in tenths of a dB above the receiver's threshold:
    /// 0 with no carrier (or a dead, grounded output), `span_deci_db` at
    /// saturation.
    pub fn read_deci_db(&mut self) -> Result<i16, AdcError<A::Error>> {
        let raw = self.adc.read_raw().map_err(AdcError::Adc)?;
        linear_tenths(
            raw,
            self.adc.full_scale(),
            self.full_scale_mv,
            self.detector.floor_uv,
            self.detector.uv_per_deci_db,
            (0, self.detector.span_deci_db.max(0)),
        )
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
    fn ir_receiver_reads_decibels_above_its_threshold() {
        // IR_38KHZ: V = 200 mV + 40 mV/dB. With a 2500 mV full scale on 12
        // bits (0.6105 mV per code): code 328 is 200.2 mV, the floor (0 dB);
        // 1000 mV is 20.0 dB, code 1638 (1000.0 mV); 2200 mV is the 50 dB
        // top, code 3604 (2200.1 mV).
        let mut ir = IrReceiver::new(
            ScriptedAdc::new(4095, &[328, 1638, 3604]),
            2500,
            LogDetector::IR_38KHZ,
        );
        assert_eq!(ir.read_deci_db(), Ok(0));
        assert_eq!(ir.read_deci_db(), Ok(200));
        assert_eq!(ir.read_deci_db(), Ok(500));
    }

    #[test]
    fn ir_receiver_holds_to_its_span_at_both_ends() {
        // A grounded output (0 V, under the floor) reads no carrier; a rail
        // (2500 mV, over the top) reads saturation, not 57.5 dB.
        let mut ir = IrReceiver::new(
            ScriptedAdc::new(4095, &[0, 4095, u16::MAX]),
            2500,
            LogDetector::IR_38KHZ,
        );
        assert_eq!(ir.read_deci_db(), Ok(0));
        assert_eq!(ir.read_deci_db(), Ok(500));
        assert_eq!(ir.read_deci_db(), Ok(500));
        let flat = LogDetector {
            uv_per_deci_db: 0,
            ..LogDetector::IR_38KHZ
        };
        let mut ir = IrReceiver::new(ScriptedAdc::new(4095, &[100]), 2500, flat);
        assert_eq!(ir.read_deci_db(), Err(AdcError::ZeroScale));
        let mut ir = IrReceiver::new(ScriptedAdc::new(4095, &[]), 2500, LogDetector::IR_38KHZ);
        assert_eq!(ir.read_deci_db(), Err(AdcError::Adc(Exhausted)));
    }

    #[test]
    fn microphone_level_is_peak_to_peak_over_the_burst() {
        let mut mic = Microphone::new(ScriptedAdc::new(4095, &[2048, 2457, 1638, 2048]));
        // Swing 2457 − 1638 = 819 codes = 200 per mille.
        assert_eq!(mic.read_level(4), Ok(200));
        assert_eq!(mic.read_level(0), Ok(0));
    }
}
