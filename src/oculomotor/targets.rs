//! Default fitting targets from published relations, for when no recordings are at hand (the
//! seed's recordings, [31], are not available):
//!
//! - peak velocity `V(A) = V_max (1 − e^(−A/C))` (Baloh's form), with `V_max` = 500 °/s, where
//!   Collewijn, Erkelens & Steinman (1988) found large saccades to saturate (502 ± 32 °/s for
//!   A ≥ 40°), and `C` = 8° (Dai et al. 2016's MATLAB default);
//! - duration `D(A) = 2.2 ms/° · A + 21 ms`;
//! - acceleration share (time to peak over duration) 0.45 up to 10°, 0.2 from 50° (Collewijn et
//!   al. 1988), linear between: profiles grow more skewed with amplitude.
//!
//! A target profile rises as `V sin^p(π t / 2t_p)` to the peak at `t_p = s D` and falls as
//! `V cos^p(π (t − t_p) / 2(D − t_p))`; the exponent `p` is solved so that the profile's area is
//! the amplitude, `V D I(p) = A` with `I(p) = ∫₀¹ sin^p(π u / 2) du`.

use super::OculomotorError;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::recordings::{read_trials, Trial};

/// Checks saccade amplitudes: degrees in (0, 90], at least one.
pub fn check_amplitudes(amplitudes: &[f64]) -> Result<(), OculomotorError> {
    if amplitudes.is_empty()
        || amplitudes
            .iter()
            .any(|a| !(a.is_finite() && *a > 0.0 && *a <= 90.0))
    {
        return Err(OculomotorError::from(format!(
            "amplitudes: degrees in (0, 90], got {amplitudes:?}"
        )));
    }
    Ok(())
}

/// The targets of a fit: the trials of `recordings`, or else the main-sequence profiles at
/// `amplitudes`; with a description of where they came from.
pub fn fit_targets(
    recordings: Option<&Path>,
    amplitudes: &[f64],
) -> Result<(Vec<Trial>, String), OculomotorError> {
    match recordings {
        Some(p) => Ok((
            read_trials(p).map_err(|e| e.to_string())?,
            p.display().to_string(),
        )),
        None => {
            check_amplitudes(amplitudes)?;
            Ok((
                MainSequence::default().trials(amplitudes)?,
                "the published main sequence (peak 500·(1 − e^(−A/8)) °/s, duration 2.2 ms/° · A + 21 ms, acceleration share 0.45 → 0.2)".into(),
            ))
        }
    }
}

/// The published main-sequence relations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MainSequence {
    /// Saturation peak velocity (°/s).
    pub v_max: f64,
    /// Amplitude constant of the saturation (°).
    pub c: f64,
    /// Duration slope (ms/°).
    pub duration_slope_ms: f64,
    /// Duration intercept (ms).
    pub duration_intercept_ms: f64,
    /// Acceleration share up to `small_amplitude`.
    pub share_small: f64,
    /// Acceleration share from `large_amplitude` on.
    pub share_large: f64,
    /// Where the share starts to fall (°).
    pub small_amplitude: f64,
    /// Where it stops (°).
    pub large_amplitude: f64,
}

impl Default for MainSequence {
    fn default() -> Self {
        Self {
            v_max: 500.0,
            c: 8.0,
            duration_slope_ms: 2.2,
            duration_intercept_ms: 21.0,
            share_small: 0.45,
            share_large: 0.2,
            small_amplitude: 10.0,
            large_amplitude: 50.0,
        }
    }
}

/// `∫₀¹ sin^p(π u / 2) du` by Simpson's rule.
fn lobe_area(p: f64) -> f64 {
    let n = 2000;
    let h = 1.0 / n as f64;
    let f = |u: f64| (std::f64::consts::FRAC_PI_2 * u).sin().powf(p);
    let mut s = f(0.0) + f(1.0);
    for k in 1..n {
        s += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
    }
    s * h / 3.0
}

impl MainSequence {
    /// Peak velocity (°/s) of a saccade of `amplitude` degrees.
    pub fn peak_velocity(&self, amplitude: f64) -> f64 {
        self.v_max * (1.0 - (-amplitude.abs() / self.c).exp())
    }

    /// Duration (s).
    pub fn duration(&self, amplitude: f64) -> f64 {
        (self.duration_slope_ms * amplitude.abs() + self.duration_intercept_ms) / 1000.0
    }

    /// Time to peak over duration.
    pub fn acceleration_share(&self, amplitude: f64) -> f64 {
        let a = amplitude.abs();
        let f = ((a - self.small_amplitude) / (self.large_amplitude - self.small_amplitude))
            .clamp(0.0, 1.0);
        self.share_small + f * (self.share_large - self.share_small)
    }

    /// The exponent `p` whose profile has the area of `amplitude`, or an error when the
    /// relations ask for more area than a flat top gives.
    pub fn exponent(&self, amplitude: f64) -> Result<f64, OculomotorError> {
        let want = amplitude.abs() / (self.peak_velocity(amplitude) * self.duration(amplitude));
        if !(want.is_finite() && want > 0.0 && want < 1.0) {
            return Err(OculomotorError::from(format!(
                "a {amplitude}° saccade of peak {:.0} °/s and {:.0} ms needs an area ratio {want:.3}, outside (0, 1)",
                self.peak_velocity(amplitude),
                self.duration(amplitude) * 1e3
            )));
        }
        let (mut lo, mut hi) = (1e-3, 60.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if lobe_area(mid) > want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// The target profile of `amplitude`, sampled every `dt` s, with `lead` s of fixation before
    /// and `fixation` s after, as a [`Trial`] named after the amplitude.
    pub fn trial(
        &self,
        amplitude: f64,
        dt: f64,
        lead: f64,
        fixation: f64,
    ) -> Result<Trial, OculomotorError> {
        if !(dt.is_finite() && dt > 0.0 && lead >= 0.0 && fixation >= 0.0) {
            return Err(OculomotorError::from(format!(
                "sampling dt = {dt} s, lead {lead} s and fixation {fixation} s must be positive"
            )));
        }
        let p = self.exponent(amplitude)?;
        let (v, d) = (self.peak_velocity(amplitude), self.duration(amplitude));
        let tp = self.acceleration_share(amplitude) * d;
        let n = ((lead + d + fixation) / dt).round() as usize + 1;
        let half_pi = std::f64::consts::FRAC_PI_2;
        let velocity: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt - lead;
                if t <= 0.0 || t >= d {
                    0.0
                } else if t < tp {
                    v * (half_pi * t / tp).sin().powf(p)
                } else {
                    v * (half_pi * (t - tp) / (d - tp)).cos().powf(p)
                }
            })
            .collect();
        let mut position = vec![0.0];
        for w in velocity.windows(2) {
            position.push(position.last().copied().unwrap_or(0.0) + 0.5 * (w[0] + w[1]) * dt);
        }
        Ok(Trial {
            name: format!("main sequence {amplitude}°"),
            time: (0..n).map(|k| k as f64 * dt).collect(),
            position,
            velocity,
        })
    }

    /// Target profiles for each of `amplitudes` (1 ms sampling, 10 ms lead, 50 ms fixation).
    pub fn trials(&self, amplitudes: &[f64]) -> Result<Vec<Trial>, OculomotorError> {
        amplitudes
            .iter()
            .map(|&a| self.trial(a, 0.001, 0.01, 0.05))
            .collect()
    }
}

/// The shape of a velocity profile sampled at a fixed step, measured as the saccades report
/// measures it: the movement runs from its onset ([`super::fit::onset`], the first sample
/// above 5 % of the peak, where the RSE aligns profiles) to the first
/// sample after the peak below it, and the acceleration share is the time to the peak over
/// that duration (0.5 symmetric; below 0.5 skewed, the peak early).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileShape {
    /// Index of the peak.
    pub peak_index: usize,
    /// Peak velocity.
    pub peak: f64,
    /// Index where the movement starts.
    pub start: usize,
    /// Index where it stops (the last sample when it never falls below the threshold).
    pub stop: usize,
}

impl ProfileShape {
    /// The shape of `velocity`; `None` for an empty profile or one that never rises above 0.
    pub fn of(velocity: &[f64]) -> Option<Self> {
        let (peak_index, peak) =
            velocity
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |a, (i, v)| if v > a.1 { (i, v) } else { a },
                );
        if peak.is_nan() || peak <= 0.0 {
            return None;
        }
        let threshold = 0.05 * peak;
        let start = super::fit::onset(velocity);
        let stop = velocity[peak_index..]
            .iter()
            .position(|&v| v < threshold)
            .map_or(velocity.len() - 1, |k| peak_index + k);
        Some(Self {
            peak_index,
            peak,
            start,
            stop,
        })
    }

    /// Samples from start to stop.
    pub fn duration_samples(&self) -> usize {
        self.stop - self.start
    }

    /// Time to the peak over the duration.
    pub fn acceleration_share(&self) -> f64 {
        (self.peak_index - self.start) as f64 / self.duration_samples().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_profiles_cover_their_amplitude_with_the_published_peak_and_skew() {
        let ms = MainSequence::default();
        let mut shares = Vec::new();
        for a in [5.0, 10.0, 20.0, 30.0, 40.0, 50.0] {
            let t = ms.trial(a, 1e-4, 0.01, 0.05).unwrap();
            let end = *t.position.last().unwrap();
            assert!((end - a).abs() < 0.01 * a, "{a}: ends at {end}");
            let (at, peak) =
                t.velocity
                    .iter()
                    .enumerate()
                    .fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
            assert!((peak - ms.peak_velocity(a)).abs() < 0.01 * peak);
            let start = t.velocity.iter().position(|&v| v > 0.0).unwrap();
            let stop = t.velocity.iter().rposition(|&v| v > 0.0).unwrap();
            assert!(((stop - start) as f64 * 1e-4 - ms.duration(a)).abs() < 1e-3);
            shares.push((at - start) as f64 / (stop - start) as f64);
        }
        // more skewed as the amplitude grows; saturating near 500 °/s
        assert!(
            shares.windows(2).all(|w| w[1] <= w[0] + 0.005),
            "{shares:?}"
        );
        assert!((shares[0] - 0.45).abs() < 0.01 && (shares[5] - 0.2).abs() < 0.01);
        assert!((ms.peak_velocity(50.0) - 500.0).abs() < 2.0);
    }

    #[test]
    fn profile_shapes_measure_the_skew() {
        // a triangle rising over 2 samples and falling over 6: share 2 / 8 (from the sample
        // above 5 % of the peak to the first below it)
        let v = [0.0, 0.0, 5.0, 10.0, 8.0, 6.0, 4.0, 2.0, 0.0, 0.0];
        let shape = ProfileShape::of(&v).unwrap();
        assert_eq!((shape.start, shape.peak_index, shape.stop), (2, 3, 8));
        assert!((shape.acceleration_share() - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(shape.peak, 10.0);
        assert!(ProfileShape::of(&[]).is_none() && ProfileShape::of(&[0.0, -1.0]).is_none());
        // the published targets: 0.45 at 5° falling to 0.2 at 50°
        let ms = MainSequence::default();
        let share = |a| {
            let t = ms.trial(a, 1e-4, 0.01, 0.05).unwrap();
            ProfileShape::of(&t.velocity).unwrap().acceleration_share()
        };
        assert!((share(5.0) - 0.45).abs() < 0.02 && (share(50.0) - 0.2).abs() < 0.02);
    }

    #[test]
    fn impossible_relations_are_an_error() {
        let slow = MainSequence {
            v_max: 50.0,
            ..MainSequence::default()
        };
        assert!(slow
            .exponent(40.0)
            .unwrap_err()
            .to_string()
            .contains("area ratio"));
        assert!(MainSequence::default().trial(10.0, 0.0, 0.0, 0.0).is_err());
    }
}
