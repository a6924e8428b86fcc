//! What the dock emits in each state: LED colour and temporal pattern, RF
//! beacon duty and pulse spacing, audio mode.
//!
//! A profile is plain data plus pure functions that evaluate it at a time
//! (`level_at`, `is_on_at`), so the twin can render the emissions the robot's
//! sensors pick up, and a station MCU can drive its LED and radio from the
//! same numbers.
//!
//! What it must not know: who is listening. A profile never encodes a
//! message; it is a physical stimulus (brightness, RF energy, sound).
//!
//! Invariants: evaluation never divides by zero (a zero period means "off"
//! or "steady", as documented per field) and never panics.

/// An LED colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgb {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

/// How the LED's brightness varies in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LedPattern {
    /// Constant brightness.
    Steady,
    /// On for `on_ms`, off for `off_ms`, repeating (both zero = off).
    Blink {
        /// Time lit per cycle.
        on_ms: u16,
        /// Time dark per cycle.
        off_ms: u16,
    },
    /// A triangle ramp from dark to full and back every `period_ms`
    /// (zero = steady).
    Breathe {
        /// Length of one breath.
        period_ms: u16,
    },
}

/// The dock's LED.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LedProfile {
    /// Colour at full level.
    pub colour: Rgb,
    /// Peak brightness, 0 ..= 255.
    pub brightness: u8,
    /// Temporal pattern.
    pub pattern: LedPattern,
}

impl LedProfile {
    /// Brightness (0 ..= 255) at `now_ms`.
    pub fn level_at(&self, now_ms: u32) -> u8 {
        let peak = u32::from(self.brightness);
        let level = match self.pattern {
            LedPattern::Steady => peak,
            LedPattern::Blink { on_ms, off_ms } => {
                let period = u32::from(on_ms) + u32::from(off_ms);
                match now_ms.checked_rem(period) {
                    Some(phase) if phase < u32::from(on_ms) => peak,
                    Some(_) | None => 0,
                }
            }
            LedPattern::Breathe { period_ms } => {
                let period = u32::from(period_ms);
                match now_ms.checked_rem(period) {
                    Some(phase) => {
                        let half = period / 2;
                        let up = if phase < half { phase } else { period - phase };
                        match (peak * up).checked_div(half) {
                            Some(v) => v.min(peak),
                            None => peak,
                        }
                    }
                    None => peak,
                }
            }
        };
        u8::try_from(level).unwrap_or(u8::MAX)
    }
}

/// The dock's RF beacon: a pulse of `pulse_ms` every `spacing_ms`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BeaconProfile {
    /// Length of one pulse (0 = beacon off).
    pub pulse_ms: u16,
    /// Start-to-start spacing of pulses (0 = beacon off).
    pub spacing_ms: u16,
    /// Transmit power during a pulse.
    pub tx_power_dbm: i8,
}

impl BeaconProfile {
    /// Fraction of time transmitting, in per mille (0 ..= 1000).
    pub fn duty_permille(&self) -> u16 {
        let pulse = u32::from(self.pulse_ms.min(self.spacing_ms));
        match (pulse * 1000).checked_div(u32::from(self.spacing_ms)) {
            Some(d) => u16::try_from(d).unwrap_or(1000),
            None => 0,
        }
    }

    /// Whether a pulse is on the air at `now_ms`.
    pub fn is_on_at(&self, now_ms: u32) -> bool {
        match now_ms.checked_rem(u32::from(self.spacing_ms)) {
            Some(phase) => phase < u32::from(self.pulse_ms),
            None => false,
        }
    }
}

/// The dock's sound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AudioMode {
    /// No sound.
    Silent,
    /// A continuous tone (a transformer-like hum).
    Hum {
        /// Tone frequency.
        freq_hz: u16,
    },
    /// A short click every `interval_ms`.
    Click {
        /// Spacing of clicks.
        interval_ms: u16,
    },
    /// A beeping tone: on for `on_ms`, off for `off_ms`.
    Alarm {
        /// Tone frequency.
        freq_hz: u16,
        /// Tone time per cycle.
        on_ms: u16,
        /// Silence per cycle.
        off_ms: u16,
    },
}

/// Everything the dock emits in one state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EmitterProfile {
    /// The LED.
    pub led: LedProfile,
    /// The RF beacon.
    pub beacon: BeaconProfile,
    /// The sound.
    pub audio: AudioMode,
}

/// One profile per station state (part of the configuration, so a scenario
/// can ablate the lure or swap profiles).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EmitterProfiles {
    /// IDLE: the attractor — bright, steady, dense beacon, hum.
    pub idle: EmitterProfile,
    /// CHARGING: dimmer amber breathing, sparse beacon, slow clicks.
    pub charging: EmitterProfile,
    /// FULL: dim steady green, very sparse beacon, silent.
    pub full: EmitterProfile,
    /// FAULT: red fast blink, beacon off, alarm.
    pub fault: EmitterProfile,
}

impl Default for EmitterProfiles {
    fn default() -> Self {
        Self {
            idle: EmitterProfile {
                led: LedProfile {
                    colour: Rgb {
                        r: 255,
                        g: 200,
                        b: 120,
                    },
                    brightness: 255,
                    pattern: LedPattern::Steady,
                },
                beacon: BeaconProfile {
                    pulse_ms: 5,
                    spacing_ms: 10,
                    tx_power_dbm: 0,
                },
                audio: AudioMode::Hum { freq_hz: 120 },
            },
            charging: EmitterProfile {
                led: LedProfile {
                    colour: Rgb {
                        r: 255,
                        g: 120,
                        b: 0,
                    },
                    brightness: 128,
                    pattern: LedPattern::Breathe { period_ms: 2000 },
                },
                beacon: BeaconProfile {
                    pulse_ms: 2,
                    spacing_ms: 100,
                    tx_power_dbm: -10,
                },
                audio: AudioMode::Click { interval_ms: 1000 },
            },
            full: EmitterProfile {
                led: LedProfile {
                    colour: Rgb {
                        r: 0,
                        g: 255,
                        b: 40,
                    },
                    brightness: 64,
                    pattern: LedPattern::Steady,
                },
                beacon: BeaconProfile {
                    pulse_ms: 1,
                    spacing_ms: 1000,
                    tx_power_dbm: -20,
                },
                audio: AudioMode::Silent,
            },
            fault: EmitterProfile {
                led: LedProfile {
                    colour: Rgb { r: 255, g: 0, b: 0 },
                    brightness: 255,
                    pattern: LedPattern::Blink {
                        on_ms: 100,
                        off_ms: 100,
                    },
                },
                beacon: BeaconProfile {
                    pulse_ms: 0,
                    spacing_ms: 0,
                    tx_power_dbm: -20,
                },
                audio: AudioMode::Alarm {
                    freq_hz: 2000,
                    on_ms: 200,
                    off_ms: 800,
                },
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_idle_beacon_is_the_densest_and_the_fault_beacon_is_silent() {
        let p = EmitterProfiles::default();
        assert_eq!(p.idle.beacon.duty_permille(), 500);
        assert!(p.idle.beacon.duty_permille() > p.charging.beacon.duty_permille());
        assert!(p.charging.beacon.duty_permille() > p.full.beacon.duty_permille());
        assert_eq!(p.fault.beacon.duty_permille(), 0);
        assert!(!(0..2000).any(|t| p.fault.beacon.is_on_at(t)));
    }

    #[test]
    fn every_state_has_a_distinct_profile() {
        let p = EmitterProfiles::default();
        let all = [p.idle, p.charging, p.full, p.fault];
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a.led, b.led);
                assert_ne!(a.beacon, b.beacon);
                assert_ne!(a.audio, b.audio);
            }
        }
    }

    #[test]
    fn a_breathing_led_ramps_up_and_down_within_its_peak() {
        let led = LedProfile {
            colour: Rgb::default(),
            brightness: 200,
            pattern: LedPattern::Breathe { period_ms: 1000 },
        };
        assert_eq!(led.level_at(0), 0);
        assert_eq!(led.level_at(500), 200);
        assert_eq!(led.level_at(250), 100);
        assert_eq!(led.level_at(750), 100);
        assert_eq!(led.level_at(u32::MAX), led.level_at(u32::MAX % 1000));
    }

    #[test]
    fn zero_periods_never_divide_by_zero() {
        let led = LedProfile {
            colour: Rgb::default(),
            brightness: 9,
            pattern: LedPattern::Blink {
                on_ms: 0,
                off_ms: 0,
            },
        };
        assert_eq!(led.level_at(123), 0);
        let led = LedProfile {
            pattern: LedPattern::Breathe { period_ms: 1 },
            ..led
        };
        assert_eq!(led.level_at(7), 9);
        let b = BeaconProfile {
            pulse_ms: 9,
            spacing_ms: 0,
            tx_power_dbm: 0,
        };
        assert_eq!(b.duty_permille(), 0);
        assert!(!b.is_on_at(5));
    }
}
