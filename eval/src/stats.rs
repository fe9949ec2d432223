//! The t-tests of the seed's experiments (Tables 5.4, 5.6-5.8) and of the replication
//! protocol: the paired test on trials that share a seed, the one-sample test against a target
//! (both with Cohen's d_z and its 95 % interval), Welch's two-sample test (the seed's own
//! analysis, kept for comparison), and Holm's step-down correction over a suite's findings.
//! Two-sided, with p from Student's t ([`perceive::metrics::two_sided_p`]).

use serde::Serialize;

/// Mean and sample standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Observations.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub sd: f64,
}

impl Sample {
    /// Of `values`; `None` when there are fewer than two, any is not finite, or their mean or
    /// spread overflows (two measures of −10³⁰⁸ sum to −∞).
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.len() < 2 || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let (mean, sd) = perceive::metrics::mean_sd(values)?;
        if !mean.is_finite() || !sd.is_finite() {
            return None;
        }
        Some(Self {
            n: values.len(),
            mean,
            sd,
        })
    }
}

/// A test's statistic, degrees of freedom and two-sided p.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TTest {
    /// t.
    pub t: f64,
    /// Degrees of freedom.
    pub df: f64,
    /// Two-sided p.
    pub p: f64,
}

fn two_sided(t: f64, df: f64) -> Option<TTest> {
    let p = perceive::metrics::two_sided_p(t, df)?;
    Some(TTest { t, df, p })
}

/// Welch's two-sample t-test of a − b; `None` when both samples have no spread.
pub fn welch(a: &Sample, b: &Sample) -> Option<TTest> {
    let (va, vb) = (a.sd * a.sd / a.n as f64, b.sd * b.sd / b.n as f64);
    let se2 = va + vb;
    if se2 <= 0.0 {
        return None;
    }
    let df = se2 * se2 / (va * va / (a.n as f64 - 1.0) + vb * vb / (b.n as f64 - 1.0));
    two_sided((a.mean - b.mean) / se2.sqrt(), df)
}

/// One-sample t-test of the mean against `target`; `None` without spread.
pub fn one_sample(a: &Sample, target: f64) -> Option<TTest> {
    let se = a.sd / (a.n as f64).sqrt();
    if se <= 0.0 {
        return None;
    }
    two_sided((a.mean - target) / se, a.n as f64 - 1.0)
}

/// A test on one sample of values (paired differences, or measures against a target), with
/// its standardised effect.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EffectTest {
    /// Pairs (or values).
    pub n: usize,
    /// Mean difference (or mean minus the target).
    pub mean_difference: f64,
    /// Standard deviation of the differences.
    pub sd_difference: f64,
    /// t with n − 1 degrees of freedom, two-sided p.
    pub test: TTest,
    /// Cohen's d_z: the mean difference over the differences' standard deviation.
    pub d_z: f64,
    /// 95 % confidence interval of d_z: d_z ± t(0.975, n − 1) · √(1/n + d_z²/(2n)), the
    /// large-sample standard error of a standardised mean difference (Hedges & Olkin 1985,
    /// eq. 5.14, for one sample).
    pub ci95: [f64; 2],
}

/// The test of `differences` against zero (after `shift` is subtracted from each); `None`
/// with fewer than two, a value that is not finite, or no spread.
fn effect_test(values: &[f64], shift: f64) -> Option<EffectTest> {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let d: Vec<f64> = values.iter().map(|v| v - shift).collect();
    let s = Sample::of(&d)?;
    let test = one_sample(&s, 0.0)?;
    let n = s.n as f64;
    let d_z = s.mean / s.sd;
    let quantile = StudentsT::new(0.0, 1.0, n - 1.0).ok()?.inverse_cdf(0.975);
    let half = quantile * (1.0 / n + d_z * d_z / (2.0 * n)).sqrt();
    if !d_z.is_finite() || !half.is_finite() {
        return None;
    }
    Some(EffectTest {
        n: s.n,
        mean_difference: s.mean,
        sd_difference: s.sd,
        test,
        d_z,
        ci95: [d_z - half, d_z + half],
    })
}

/// The paired t-test of `a − b`, pair k of the two sharing a seed; `None` when the lengths
/// differ or [`effect_test`] has none.
pub fn paired(a: &[f64], b: &[f64]) -> Option<EffectTest> {
    if a.len() != b.len() {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    effect_test(&d, 0.0)
}

/// The one-sample t-test of `values` against `target`, with d = (mean − target) / sd.
pub fn against_target(values: &[f64], target: f64) -> Option<EffectTest> {
    effect_test(values, target)
}

/// Holm's step-down correction of the p-values of a family of tests: the k-th smallest is
/// multiplied by m − k + 1 (m tests, k from 1), each kept at least as large as the one before
/// and at most 1. A p that is not finite counts as 1.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let clean: Vec<f64> = p
        .iter()
        .map(|v| {
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                1.0
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| clean[a].total_cmp(&clean[b]));
    let mut out = vec![1.0; m];
    let mut running: f64 = 0.0;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * clean[i]).min(1.0));
        out[i] = running;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paired_test_and_its_effect_size() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [0.0; 5];
        let t = paired(&a, &b).expect("spread");
        // mean 3, sd √2.5 = 1.5811: t = 3 / (1.5811/√5) = 4.2426 at 4 df, p = 0.0132.
        assert!((t.test.t - 4.2426).abs() < 1e-4, "{t:?}");
        assert!((t.test.p - 0.01324).abs() < 1e-4, "{t:?}");
        assert!((t.d_z - 1.8974).abs() < 1e-4, "{t:?}");
        // half-width 2.7764 · √(1/5 + 1.8974²/10) = 2.7764 · 0.7483 = 2.0776
        assert!((t.ci95[0] - (1.8974 - 2.0776)).abs() < 1e-3, "{t:?}");
        assert!((t.ci95[1] - (1.8974 + 2.0776)).abs() < 1e-3, "{t:?}");
        // The paired test of a shifted copy: the pairing removes the shared spread.
        let c: Vec<f64> = a.iter().map(|v| v + 0.1 + 0.001 * v * v).collect();
        let shifted = paired(&c, &a).expect("spread");
        assert!(shifted.test.p < 1e-4 && shifted.mean_difference > 0.1);
        assert!(
            welch(&Sample::of(&c).unwrap(), &Sample::of(&a).unwrap()).is_some_and(|w| w.p > 0.5)
        );
        assert!(paired(&a, &b[..4]).is_none());
        assert!(paired(&a, &a).is_none(), "no spread");
        let above = against_target(&[1.5, 1.6, 1.55, 1.45], 1.4).expect("spread");
        assert!((above.test.t - 3.873).abs() < 1e-3 && above.mean_difference > 0.0);
    }

    #[test]
    fn holm_steps_down() {
        // p = 0.01, 0.04, 0.03, 0.005 → sorted 0.005·4, 0.01·3, 0.03·2, 0.04·1
        //                                = 0.02, 0.03, 0.06, 0.06 (kept monotone)
        let h = holm(&[0.01, 0.04, 0.03, 0.005]);
        let want = [0.03, 0.06, 0.06, 0.02];
        for (a, b) in h.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{h:?}");
        }
        assert_eq!(holm(&[0.6, f64::NAN]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn welch_matches_a_worked_example() {
        // Means 19.6 and 21.4, variances 0.45 and 1.0, n = 5 each: se² = 0.29, so
        // t = −1.8/√0.29 = −3.3425 and df = 0.29² / ((0.09² + 0.2²)/4) = 6.9938; the two-sided
        // p lies between 0.01 and 0.02 (t at 7 df is 3.499 for 0.01 and 2.998 for 0.02).
        let a = Sample::of(&[19.1, 20.3, 18.7, 19.9, 20.0]).expect("sample");
        let b = Sample::of(&[21.5, 20.9, 22.8, 20.1, 21.7]).expect("sample");
        let t = welch(&a, &b).expect("spread");
        assert!((t.t + 3.3425).abs() < 1e-3, "{t:?}");
        assert!((t.df - 6.9938).abs() < 1e-3, "{t:?}");
        assert!(t.p > 0.01 && t.p < 0.02, "{t:?}");
    }

    #[test]
    fn one_sample_and_degenerate_cases() {
        let a = Sample::of(&[1.5, 1.6, 1.55, 1.45]).expect("sample");
        let t = one_sample(&a, 1.4).expect("spread");
        // Mean 1.525, sd 0.06455: t = 0.125 / 0.032275 = 3.873 at 3 df, p under 0.05 (3.182).
        assert!((t.t - 3.873).abs() < 1e-3 && t.df == 3.0, "{t:?}");
        assert!(t.p < 0.05 && t.p > 0.02, "{t:?}");
        let flat = Sample::of(&[1.0, 1.0, 1.0]).expect("sample");
        assert!(welch(&flat, &flat).is_none());
        assert!(Sample::of(&[1.0]).is_none());
        assert!(Sample::of(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn samples_whose_mean_overflows_and_statistics_that_are_not_finite_give_no_test() {
        // Found by fuzzing suite_part: two finite measures of −10³⁰⁸ sum to −∞, the spread is
        // NaN, and statrs panicked on the NaN t.
        assert!(Sample::of(&[-1e308, -1e308]).is_none());
        assert!(Sample::of(&[1.7e308, 1.7e308, 1.0]).is_none());
        let huge = Sample {
            n: 2,
            mean: f64::NEG_INFINITY,
            sd: f64::NAN,
        };
        let a = Sample::of(&[1.0, 1.2]).expect("sample");
        assert!(one_sample(&huge, 0.0).is_none());
        assert!(welch(&huge, &a).is_none() && welch(&a, &huge).is_none());
        assert!(two_sided(f64::NAN, 3.0).is_none());
        assert!(two_sided(1.0, f64::NAN).is_none());
        assert!(two_sided(1.0, 0.0).is_none());
        assert!(two_sided(f64::INFINITY, 3.0).is_none());
        let finite = two_sided(0.0, 3.0).expect("t = 0");
        assert_eq!(finite.p, 1.0);
    }
}
