//! Fit metrics of predicted against measured signals, per output column: Pearson's r (the
//! seed's figure for the inverse models, 5.2.2) and the normalised mean squared error
//! `nMSE = MSE / Var(target)` (1 for predicting the mean).

/// Ranks of `v` from 0, ties sharing their mean rank.
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        for k in i..=j {
            r[idx[k]] = (i + j) as f64 / 2.0;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of `a` and `b` (Pearson's r of their ranks).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    fit_metrics(&ra, &rb, 1).pearson_r[0]
}

/// A one-sample t-test of differences against zero (a paired test of two conditions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TTest {
    /// Mean difference.
    pub mean: f64,
    /// t statistic.
    pub t: f64,
    /// Degrees of freedom (n − 1).
    pub df: usize,
    /// Two-sided p.
    pub p: f64,
}

/// The t-test of `differences` against 0 (None for fewer than two, no spread, or a mean or
/// spread that is not finite, as when a value is NaN or the sum of finite values overflows).
pub fn one_sample_t(differences: &[f64]) -> Option<TTest> {
    let (mean, sd) = mean_sd(differences)?;
    let n = differences.len();
    if n < 2 || sd <= 0.0 {
        return None;
    }
    let t = mean / (sd / (n as f64).sqrt());
    Some(TTest {
        mean,
        t,
        df: n - 1,
        p: two_sided_p(t, (n - 1) as f64)?,
    })
}

/// The two-sided p of `t` under Student's t with `df` degrees of freedom (statrs), at most 1;
/// `None` unless `t` is finite and `df` positive and finite. Every t-test of the project takes
/// its p here: statrs's distribution functions panic on a NaN argument (its regularized beta
/// function unwraps an out-of-range error), so they must never see one.
pub fn two_sided_p(t: f64, df: f64) -> Option<f64> {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if !t.is_finite() || !df.is_finite() || df <= 0.0 {
        return None;
    }
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    Some((2.0 * dist.sf(t.abs())).min(1.0))
}

/// Mean and sample standard deviation (n − 1; 0 for one value) of `values`; `None` when empty.
pub fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = if values.len() > 1 {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Some((mean, sd))
}

/// Per-column and overall metrics of row-major `predicted` against `target` (rows × columns).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FitMetrics {
    /// Pearson r per column.
    pub pearson_r: Vec<f64>,
    /// nMSE per column.
    pub nmse: Vec<f64>,
    /// Mean of the per-column r over columns that vary (the seed's one figure).
    pub overall_r: f64,
    /// Mean of the per-column nMSE.
    pub overall_nmse: f64,
}

/// Computes [`FitMetrics`]; columns with zero variance get r = 0 and nMSE from a unit variance.
pub fn fit_metrics(predicted: &[f64], target: &[f64], columns: usize) -> FitMetrics {
    let rows = target.len().checked_div(columns).unwrap_or(0);
    let mut pearson_r = Vec::with_capacity(columns);
    let mut nmse = Vec::with_capacity(columns);
    let (mut r_sum, mut varying) = (0.0f64, 0usize);
    for c in 0..columns {
        let col = |v: &[f64]| {
            (0..rows)
                .map(move |r| v[r * columns + c])
                .collect::<Vec<_>>()
        };
        let (p, t) = (col(predicted), col(target));
        let n = rows.max(1) as f64;
        let (mp, mt) = (p.iter().sum::<f64>() / n, t.iter().sum::<f64>() / n);
        let (mut cxy, mut cxx, mut cyy, mut se) = (0.0, 0.0, 0.0, 0.0);
        for (a, b) in p.iter().zip(&t) {
            cxy += (a - mp) * (b - mt);
            cxx += (a - mp) * (a - mp);
            cyy += (b - mt) * (b - mt);
            se += (a - b) * (a - b);
        }
        let r = if cxx > 0.0 && cyy > 0.0 {
            cxy / (cxx * cyy).sqrt()
        } else {
            0.0
        };
        pearson_r.push(r);
        let var = if cyy > 0.0 { cyy / n } else { 1.0 };
        nmse.push(se / n / var);
        if cxx > 0.0 && cyy > 0.0 {
            r_sum += r;
            varying += 1;
        }
    }
    let overall_r = if varying > 0 {
        r_sum / varying as f64
    } else {
        0.0
    };
    let overall_nmse = nmse.iter().sum::<f64>() / columns.max(1) as f64;
    FitMetrics {
        pearson_r,
        nmse,
        overall_r,
        overall_nmse,
    }
}

/// [`FitMetrics`] accumulated one row at a time (Welford's co-moments), for validation sets
/// streamed from files rather than held in memory. Agrees with [`fit_metrics`] to rounding.
#[derive(Debug, Clone, PartialEq)]
pub struct FitAccumulator {
    rows: usize,
    mean_predicted: Vec<f64>,
    mean_target: Vec<f64>,
    cxy: Vec<f64>,
    cxx: Vec<f64>,
    cyy: Vec<f64>,
    squared_error: Vec<f64>,
}

impl FitAccumulator {
    /// No rows yet, `columns` columns.
    pub fn new(columns: usize) -> Self {
        let zeros = vec![0.0; columns];
        Self {
            rows: 0,
            mean_predicted: zeros.clone(),
            mean_target: zeros.clone(),
            cxy: zeros.clone(),
            cxx: zeros.clone(),
            cyy: zeros.clone(),
            squared_error: zeros,
        }
    }

    /// Adds rows of predictions and targets (row-major, `columns` per row).
    pub fn add(&mut self, predicted: &[f64], target: &[f64]) {
        let columns = self.mean_predicted.len();
        for (p_row, t_row) in predicted
            .chunks_exact(columns.max(1))
            .zip(target.chunks_exact(columns.max(1)))
        {
            self.rows += 1;
            let n = self.rows as f64;
            for c in 0..columns {
                let (p, t) = (p_row[c], t_row[c]);
                let dp = p - self.mean_predicted[c];
                let dt = t - self.mean_target[c];
                self.mean_predicted[c] += dp / n;
                self.mean_target[c] += dt / n;
                self.cxx[c] += dp * (p - self.mean_predicted[c]);
                self.cyy[c] += dt * (t - self.mean_target[c]);
                self.cxy[c] += dp * (t - self.mean_target[c]);
                self.squared_error[c] += (p - t) * (p - t);
            }
        }
    }

    /// Rows added.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The metrics of the rows added, by [`fit_metrics`]'s rules.
    pub fn finish(&self) -> FitMetrics {
        let n = self.rows.max(1) as f64;
        let columns = self.mean_predicted.len();
        let (mut pearson_r, mut nmse) = (Vec::with_capacity(columns), Vec::with_capacity(columns));
        let (mut r_sum, mut varying) = (0.0f64, 0usize);
        for c in 0..columns {
            let (cxx, cyy) = (self.cxx[c], self.cyy[c]);
            let r = if cxx > 0.0 && cyy > 0.0 {
                self.cxy[c] / (cxx * cyy).sqrt()
            } else {
                0.0
            };
            pearson_r.push(r);
            let var = if cyy > 0.0 { cyy / n } else { 1.0 };
            nmse.push(self.squared_error[c] / n / var);
            if cxx > 0.0 && cyy > 0.0 {
                r_sum += r;
                varying += 1;
            }
        }
        FitMetrics {
            overall_r: if varying > 0 {
                r_sum / varying as f64
            } else {
                0.0
            },
            overall_nmse: nmse.iter().sum::<f64>() / columns.max(1) as f64,
            pearson_r,
            nmse,
        }
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn spearman_ranks_with_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![2.5, 0.0, 2.5, 1.0]);
        assert!((spearman(&[1.0, 2.0, 3.0], &[30.0, 20.0, 10.0]) + 1.0).abs() < 1e-12);
        // monotone but not linear: still 1
        assert!((spearman(&[1.0, 2.0, 3.0, 4.0], &[1.0, 8.0, 27.0, 1e3]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_streamed_metrics_agree_with_the_whole_set() {
        let columns = 3;
        let target: Vec<f64> = (0..600)
            .map(|i| ((i * 37) % 101) as f64 * 0.1 - 3.0)
            .collect();
        let predicted: Vec<f64> = target
            .iter()
            .enumerate()
            .map(|(i, t)| 0.8 * t + ((i * 13) % 7) as f64 * 0.05 + 100.0)
            .collect();
        let whole = fit_metrics(&predicted, &target, columns);
        let mut acc = FitAccumulator::new(columns);
        for (p, t) in predicted.chunks(45).zip(target.chunks(45)) {
            acc.add(p, t);
        }
        assert_eq!(acc.rows(), 200);
        let streamed = acc.finish();
        for c in 0..columns {
            assert!((whole.pearson_r[c] - streamed.pearson_r[c]).abs() < 1e-12);
            assert!((whole.nmse[c] - streamed.nmse[c]).abs() < 1e-9, "{c}");
        }
        assert!(whole.overall_r > 0.5 && whole.overall_r < 1.0);
    }

    use super::*;

    #[test]
    fn perfect_and_mean_predictions() {
        let target = [1.0, 10.0, 2.0, 20.0, 3.0, 35.0];
        let m = fit_metrics(&target, &target, 2);
        assert!((m.overall_r - 1.0).abs() < 1e-12);
        assert!(m.overall_nmse < 1e-12);
        let mean = [2.0, 65.0 / 3.0, 2.0, 65.0 / 3.0, 2.0, 65.0 / 3.0];
        let m = fit_metrics(&mean, &target, 2);
        assert!((m.nmse[0] - 1.0).abs() < 1e-12 && (m.nmse[1] - 1.0).abs() < 1e-12);
        assert_eq!(m.pearson_r, vec![0.0, 0.0]);
        let neg = [3.0, 0.0, 2.0, -10.0, 1.0, -25.0];
        assert!((fit_metrics(&neg, &target, 2).pearson_r[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn t_tests_of_values_that_are_not_finite_or_overflow_give_none_rather_than_panic() {
        // statrs panics on a NaN t; a NaN difference or a sum that overflows makes one.
        assert!(one_sample_t(&[0.1, f64::NAN, 0.3]).is_none());
        assert!(one_sample_t(&[-1e308, -1e308]).is_none());
        assert!(one_sample_t(&[f64::INFINITY, 1.0]).is_none());
        assert!(two_sided_p(f64::NAN, 4.0).is_none() && two_sided_p(2.0, f64::INFINITY).is_none());
        // Differences 0.1, 0.2, 0.3: t = 0.2 / (0.1/√3) = 3.464 at 2 df, p = 0.0742.
        let t = one_sample_t(&[0.1, 0.2, 0.3]).expect("spread");
        assert!((t.t - 3.4641).abs() < 1e-3 && t.df == 2, "{t:?}");
        assert!((t.p - 0.0742).abs() < 1e-3, "{t:?}");
    }
}
