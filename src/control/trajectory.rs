//! Desired joint trajectories: minimum-jerk segments between keyframes (the scripted trials)
//! and smooth random motions covering the workspace (the seed's 120 s hand-guided recordings).

use rand::Rng;

/// `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, the minimum-jerk blend from 0 to 1 over τ ∈ [0, 1].
#[inline]
pub fn minimum_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// Piecewise minimum-jerk motion through keyframes `(time, angles)`; holds the last.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeTrajectory {
    keys: Vec<(f64, Vec<f64>)>,
}

impl KeyframeTrajectory {
    /// Keyframes sorted by time (the caller checks order and lengths).
    pub fn new(keys: Vec<(f64, Vec<f64>)>) -> Self {
        Self { keys }
    }

    /// Desired angles at time `t`.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let Some(first) = self.keys.first() else {
            return Vec::new();
        };
        if t <= first.0 {
            return first.1.clone();
        }
        for w in self.keys.windows(2) {
            let ((t0, a), (t1, b)) = (&w[0], &w[1]);
            if t < *t1 {
                let s = minimum_jerk((t - t0) / (t1 - t0));
                return a.iter().zip(b).map(|(x, y)| x + (y - x) * s).collect();
            }
        }
        self.keys.last().map(|k| k.1.clone()).unwrap_or_default()
    }
}

/// Smooth random joint motion: per joint a sum of three sinusoids of 0.03-0.25 Hz around the
/// middle of a range, reaching up to `fraction` of the half-range, faded in over 2 s from a
/// start pose.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothRandomTrajectory {
    start: Vec<f64>,
    center: Vec<f64>,
    terms: Vec<[(f64, f64, f64); 3]>,
}

impl SmoothRandomTrajectory {
    /// Draws a trajectory for joints with `ranges`, starting at `start`.
    pub fn new(ranges: &[(f64, f64)], start: &[f64], fraction: f64, rng: &mut impl Rng) -> Self {
        let mut terms = Vec::with_capacity(ranges.len());
        let mut center = Vec::with_capacity(ranges.len());
        for &(lo, hi) in ranges {
            let half = 0.5 * (hi - lo) * fraction;
            center.push(0.5 * (lo + hi));
            let mut t = [(0.0, 0.0, 0.0); 3];
            for term in &mut t {
                let amplitude = half / 3.0 * rng.random_range(0.6..1.0);
                let omega = 2.0 * std::f64::consts::PI * rng.random_range(0.03..0.25);
                let phase = rng.random_range(0.0..2.0 * std::f64::consts::PI);
                *term = (amplitude, omega, phase);
            }
            terms.push(t);
        }
        Self {
            start: start.to_vec(),
            center,
            terms,
        }
    }

    /// Desired angles at time `t`.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let fade = minimum_jerk(t / 2.0);
        self.terms
            .iter()
            .enumerate()
            .map(|(j, terms)| {
                let wave: f64 = terms.iter().map(|(a, w, p)| a * (w * t + p).sin()).sum();
                let target = self.center[j] + wave;
                self.start[j] + (target - self.start[j]) * fade
            })
            .collect()
    }
}
