//! The t-tests of the seed's experiments (Tables 5.4, 5.6-5.8): Welch's two-sample test and the
//! one-sample test against a target, two-sided, with p from Student's t
//! ([`perceive::metrics::two_sided_p`]).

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

#[cfg(test)]
mod tests {
    use super::*;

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
