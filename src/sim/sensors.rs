//! Sensor models (seed 5.1; PARAMETERS.md §5): potentiometers `q = γθ + β` and pressure
//! sensors `p = ν π + η` (π gauge), each with Gaussian noise and quantisation by an ADC over
//! 0-5 V. Calibration offsets (a pot's β off from its nominal value) are one of the effects a
//! nominal model does not know.

use rand::Rng;
use rand_distr::{Distribution, Normal};

/// A linear sensor with noise and quantisation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearSensor {
    /// Gain (V per unit).
    pub gain: f64,
    /// Offset (V).
    pub offset: f64,
    /// Noise standard deviation (V).
    pub noise_volts: f64,
    /// ADC resolution in bits over 0-5 V; 0 for no quantisation.
    pub bits: u32,
}

impl LinearSensor {
    /// The reading for `value`, with noise from `rng`, quantised and clamped to 0-5 V.
    pub fn read(&self, value: f64, rng: &mut impl Rng) -> f64 {
        let mut v = self.gain * value + self.offset;
        if self.noise_volts > 0.0 {
            // A zero-mean normal with a positive finite deviation never fails to build.
            if let Ok(n) = Normal::new(0.0, self.noise_volts) {
                v += n.sample(rng);
            }
        }
        let v = v.clamp(0.0, 5.0);
        if self.bits == 0 {
            return v;
        }
        let levels = ((1u64 << self.bits.min(24)) - 1) as f64;
        (v / 5.0 * levels).round() / levels * 5.0
    }

    /// The value a reading stands for under this calibration.
    pub fn value_of(&self, volts: f64) -> f64 {
        (volts - self.offset) / self.gain
    }
}
