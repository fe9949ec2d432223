//! Fixation metrics: the seed's 2AFC (2.3: one fixated and one non-fixated pixel per trial)
//! and the MIT saliency benchmark's AUC-Judd, AUC-Borji, shuffled AUC, NSS, CC, KL divergence,
//! SIM and information gain, after the MIT code (`cvzoya/saliency`, `code_forMetrics`).
//!
//! The MIT code and pysaliency differ in a few choices; [`MetricOptions`] switches them:
//! whether duplicate fixations on one pixel count once (MIT: the fixation map is binary) or
//! each time (pysaliency), whether the negatives of AUC-Judd are the non-fixated pixels (MIT)
//! or all pixels (pysaliency), and the blur that turns fixation points into a map (MIT's
//! `antonioGaussian` low-pass with cut-off `fc` cycles per image, or a Gaussian of σ pixels).
//!
//! Every metric takes the map at its own size and fixations in its pixel grid (0-based
//! column `x`, row `y`); fixations outside the map are an error.

use rand::{Rng, SeedableRng};

use super::image::Plane;
use super::SaliencyError;

/// One fixation in a map's pixel grid (0-based; (0, 0) is the centre of the top-left pixel).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Fixation {
    /// Column.
    pub x: f64,
    /// Row.
    pub y: f64,
}

/// How duplicate fixations on one pixel count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Duplicates {
    /// Once (MIT: a binary fixation map).
    Merge,
    /// Each time (pysaliency).
    Keep,
}

/// Which pixels are the negatives of AUC-Judd.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Negatives {
    /// The pixels no one fixated (MIT).
    NonFixated,
    /// All pixels (pysaliency).
    AllPixels,
}

/// The blur that makes a fixation map from points.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FixationBlur {
    /// MIT's `antonioGaussian`: transfer function `exp(−f²/s²)`, `s = fc/√ln 2`, `f` in
    /// cycles per `n` pixels with `n` the padded power-of-two side; a Gaussian of
    /// `σ = n / (√2 π s)` pixels.
    Antonio {
        /// Cut-off in cycles per image.
        fc: f64,
    },
    /// A Gaussian of `sigma` pixels (pysaliency).
    Gaussian {
        /// Standard deviation in pixels.
        sigma: f64,
    },
}

impl FixationBlur {
    /// The spatial standard deviation in pixels for a `width × height` map.
    pub fn sigma_px(&self, width: usize, height: usize) -> f64 {
        match *self {
            FixationBlur::Gaussian { sigma } => sigma,
            FixationBlur::Antonio { fc } => {
                let mut n = width.max(height);
                n += n % 2;
                let n = n.next_power_of_two() as f64;
                let s = fc / std::f64::consts::LN_2.sqrt();
                n / (std::f64::consts::SQRT_2 * std::f64::consts::PI * s)
            }
        }
    }
}

/// The switches between the MIT code and pysaliency, and the sampling settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricOptions {
    /// Duplicate fixations.
    pub duplicates: Duplicates,
    /// AUC-Judd's negatives.
    pub negatives: Negatives,
    /// Fixation-map blur.
    pub blur: FixationBlur,
    /// Add uniform noise of 1e-7 to the map before AUC-Judd to break ties (MIT does).
    pub jitter: bool,
    /// Random splits of AUC-Borji and shuffled AUC.
    pub splits: usize,
    /// Threshold step of AUC-Borji and shuffled AUC.
    pub step: f64,
    /// Trials of the 2AFC.
    pub trials_2afc: usize,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for MetricOptions {
    fn default() -> Self {
        Self::mit()
    }
}

impl MetricOptions {
    /// The MIT benchmark's choices.
    pub fn mit() -> Self {
        Self {
            duplicates: Duplicates::Merge,
            negatives: Negatives::NonFixated,
            blur: FixationBlur::Antonio { fc: 8.0 },
            jitter: true,
            splits: 100,
            step: 0.1,
            trials_2afc: 10_000,
            seed: 0,
        }
    }

    /// pysaliency's choices.
    pub fn pysaliency() -> Self {
        Self {
            duplicates: Duplicates::Keep,
            negatives: Negatives::AllPixels,
            blur: FixationBlur::Gaussian { sigma: 35.0 },
            jitter: false,
            ..Self::mit()
        }
    }

    fn rng(&self, salt: u64) -> rand_chacha::ChaCha8Rng {
        rand_chacha::ChaCha8Rng::seed_from_u64(self.seed ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }
}

/// The pixel indices of `fixations` in a `width × height` map, merged or kept as asked;
/// errors on an empty set or a fixation outside the map.
pub fn fixation_pixels(
    fixations: &[Fixation],
    width: usize,
    height: usize,
    duplicates: Duplicates,
) -> Result<Vec<usize>, SaliencyError> {
    if fixations.is_empty() {
        return Err(SaliencyError::Mismatch("no fixations".into()));
    }
    let mut pixels = Vec::with_capacity(fixations.len());
    for f in fixations {
        let (x, y) = (f.x.round(), f.y.round());
        if !(x >= 0.0 && y >= 0.0 && (x as usize) < width && (y as usize) < height) {
            return Err(SaliencyError::Mismatch(format!(
                "fixation ({}, {}) outside the {width}×{height} map",
                f.x, f.y
            )));
        }
        pixels.push(y as usize * width + x as usize);
    }
    if duplicates == Duplicates::Merge {
        pixels.sort_unstable();
        pixels.dedup();
    }
    Ok(pixels)
}

/// A fixation map: per-pixel counts (or 1 per fixated pixel when merged) blurred as asked.
pub fn fixation_map(
    fixations: &[Fixation],
    width: usize,
    height: usize,
    options: &MetricOptions,
) -> Result<Plane, SaliencyError> {
    let mut map = Plane::zeros(width, height);
    for i in fixation_pixels(fixations, width, height, options.duplicates)? {
        map.data[i] += 1.0;
    }
    Ok(map.gaussian_blurred(options.blur.sigma_px(width, height) as f32))
}

fn values(map: &Plane) -> Vec<f64> {
    map.data.iter().map(|&v| v as f64).collect()
}

fn rescale01(v: &mut [f64]) {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let span = hi - lo;
    for x in v.iter_mut() {
        *x = if span > 0.0 { (*x - lo) / span } else { 0.0 };
    }
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

fn trapz(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| (x[1] - x[0]) * (y[0] + y[1]) / 2.0)
        .sum()
}

fn check_same_size(a: &Plane, b: &Plane) -> Result<(), SaliencyError> {
    if a.width != b.width || a.height != b.height {
        return Err(SaliencyError::Mismatch(format!(
            "a {}×{} saliency map against a {}×{} fixation map",
            a.width, a.height, b.width, b.height
        )));
    }
    Ok(())
}

/// The fixations' pixels and the map's values rescaled to [0, 1] (after MIT's tie-breaking
/// jitter when `jitter`).
fn rescaled_with_fixations(
    map: &Plane,
    fixations: &[Fixation],
    options: &MetricOptions,
    jitter: bool,
) -> Result<(Vec<usize>, Vec<f64>), SaliencyError> {
    let fix = fixation_pixels(fixations, map.width, map.height, options.duplicates)?;
    let mut s = values(map);
    if jitter {
        let mut rng = options.rng(1);
        for v in s.iter_mut() {
            *v += rng.random::<f64>() / 1e7;
        }
    }
    rescale01(&mut s);
    Ok((fix, s))
}

/// AUC-Judd (MIT `AUC_Judd.m`): thresholds at the saliency of each fixation; the true-positive
/// rate is the share of fixations above, the false-positive rate the share of negatives above.
pub fn auc_judd(
    map: &Plane,
    fixations: &[Fixation],
    options: &MetricOptions,
) -> Result<f64, SaliencyError> {
    let (fix, s) = rescaled_with_fixations(map, fixations, options, options.jitter)?;
    let mut thresholds: Vec<f64> = fix.iter().map(|&i| s[i]).collect();
    thresholds.sort_by(|a, b| b.total_cmp(a));
    let n_fix = thresholds.len();
    let n_pix = s.len();
    let mut sorted = s.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut tp = vec![0.0; n_fix + 2];
    let mut fp = vec![0.0; n_fix + 2];
    tp[n_fix + 1] = 1.0;
    fp[n_fix + 1] = 1.0;
    for (i, &t) in thresholds.iter().enumerate() {
        // pixels at or above the threshold: the partition point of the descending order
        let above = sorted.partition_point(|&v| v >= t);
        tp[i + 1] = (i + 1) as f64 / n_fix as f64;
        fp[i + 1] = match options.negatives {
            Negatives::NonFixated => {
                (above as f64 - (i + 1) as f64) / (n_pix as f64 - n_fix as f64).max(1.0)
            }
            Negatives::AllPixels => above as f64 / n_pix as f64,
        };
    }
    Ok(trapz(&fp, &tp))
}

/// The ROC area of `positives` against `negatives` sampled `splits` times, at thresholds
/// `0, step, …` up to the largest value (MIT `AUC_Borji.m`, `AUC_shuffled.m`).
fn auc_sampled(
    positives: &[f64],
    mut negatives: impl FnMut(&mut rand_chacha::ChaCha8Rng) -> Vec<f64>,
    options: &MetricOptions,
    salt: u64,
) -> f64 {
    let mut rng = options.rng(salt);
    let n = positives.len() as f64;
    let mut total = 0.0;
    for _ in 0..options.splits.max(1) {
        let neg = negatives(&mut rng);
        let top = positives
            .iter()
            .chain(&neg)
            .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let steps = (top / options.step).floor().max(0.0) as usize;
        let mut thresholds: Vec<f64> = (0..=steps).map(|k| k as f64 * options.step).collect();
        thresholds.reverse();
        let mut tp = vec![0.0];
        let mut fp = vec![0.0];
        for t in thresholds {
            tp.push(positives.iter().filter(|&&v| v >= t).count() as f64 / n);
            fp.push(neg.iter().filter(|&&v| v >= t).count() as f64 / neg.len().max(1) as f64);
        }
        tp.push(1.0);
        fp.push(1.0);
        total += trapz(&fp, &tp);
    }
    total / options.splits.max(1) as f64
}

/// AUC-Borji: negatives drawn uniformly from all pixels, as many as fixations, per split.
pub fn auc_borji(
    map: &Plane,
    fixations: &[Fixation],
    options: &MetricOptions,
) -> Result<f64, SaliencyError> {
    let (fix, s) = rescaled_with_fixations(map, fixations, options, false)?;
    let pos: Vec<f64> = fix.iter().map(|&i| s[i]).collect();
    let n = pos.len();
    Ok(auc_sampled(
        &pos,
        |rng| (0..n).map(|_| s[rng.random_range(0..s.len())]).collect(),
        options,
        2,
    ))
}

/// Shuffled AUC: negatives drawn from `other_fixations` (other images' fixations, in this
/// map's grid), which removes the centre bias the fixations share.
pub fn auc_shuffled(
    map: &Plane,
    fixations: &[Fixation],
    other_fixations: &[Fixation],
    options: &MetricOptions,
) -> Result<f64, SaliencyError> {
    let (fix, s) = rescaled_with_fixations(map, fixations, options, false)?;
    let other = fixation_pixels(other_fixations, map.width, map.height, Duplicates::Merge)
        .map_err(|e| SaliencyError::Mismatch(format!("shuffled AUC's other fixations: {e}")))?;
    let pos: Vec<f64> = fix.iter().map(|&i| s[i]).collect();
    let n = pos.len().min(other.len());
    Ok(auc_sampled(
        &pos,
        |rng| {
            let mut idx = other.clone();
            // partial Fisher-Yates: the first n of a random permutation
            for i in 0..n {
                let j = rng.random_range(i..idx.len());
                idx.swap(i, j);
            }
            idx[..n].iter().map(|&i| s[i]).collect()
        },
        options,
        3,
    ))
}

/// Normalised scanpath saliency: the mean z-scored saliency at the fixations.
pub fn nss(
    map: &Plane,
    fixations: &[Fixation],
    options: &MetricOptions,
) -> Result<f64, SaliencyError> {
    let fix = fixation_pixels(fixations, map.width, map.height, options.duplicates)?;
    let s = values(map);
    let (mean, std) = mean_std(&s);
    if std == 0.0 {
        return Ok(0.0);
    }
    Ok(fix.iter().map(|&i| (s[i] - mean) / std).sum::<f64>() / fix.len() as f64)
}

/// Pearson's correlation coefficient of the saliency map and a fixation map.
pub fn cc(map: &Plane, fixation_map: &Plane) -> Result<f64, SaliencyError> {
    check_same_size(map, fixation_map)?;
    let (a, b) = (values(map), values(fixation_map));
    let (ma, sa) = mean_std(&a);
    let (mb, sb) = mean_std(&b);
    if sa == 0.0 || sb == 0.0 {
        return Ok(0.0);
    }
    let n = a.len() as f64;
    Ok(a.iter()
        .zip(&b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / ((n - 1.0) * sa * sb))
}

const EPS: f64 = f64::EPSILON;

/// KL divergence of the saliency distribution from the fixation distribution (MIT `KLdiv.m`:
/// `Σ F log(ε + F/(S + ε))`, both maps normalised to sum 1, a map with negative values first
/// shifted to a minimum of 0); 0 is perfect.
pub fn kl_divergence(map: &Plane, fixation_map: &Plane) -> Result<f64, SaliencyError> {
    check_same_size(map, fixation_map)?;
    let (s, f) = (
        to_distribution(non_negative(values(map))),
        to_distribution(non_negative(values(fixation_map))),
    );
    Ok(f.iter()
        .zip(&s)
        .map(|(&q, &p)| q * (EPS + q / (p + EPS)).ln())
        .sum())
}

/// Similarity (histogram intersection) of the two maps, each rescaled to [0, 1] and then to
/// sum 1; 1 is identical.
pub fn sim(map: &Plane, fixation_map: &Plane) -> Result<f64, SaliencyError> {
    check_same_size(map, fixation_map)?;
    let mut a = values(map);
    let mut b = values(fixation_map);
    rescale01(&mut a);
    rescale01(&mut b);
    let (a, b) = (to_distribution(a), to_distribution(b));
    Ok(a.iter().zip(&b).map(|(x, y)| x.min(*y)).sum())
}

/// Shifts a map with negative values up to a minimum of 0 (the MIT code assumes maps ≥ 0).
fn non_negative(mut v: Vec<f64>) -> Vec<f64> {
    let lo = v.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    if lo < 0.0 {
        v.iter_mut().for_each(|x| *x -= lo);
    }
    v
}

fn to_distribution(mut v: Vec<f64>) -> Vec<f64> {
    let sum: f64 = v.iter().sum();
    if sum > 0.0 {
        v.iter_mut().for_each(|x| *x /= sum);
    }
    v
}

/// Information gain over a baseline map, in bits per fixation (MIT `InfoGain.m`): both maps
/// rescaled to [0, 1] and then to sum 1; `mean log₂(ε + S(f)) − log₂(ε + B(f))`.
pub fn information_gain(
    map: &Plane,
    baseline: &Plane,
    fixations: &[Fixation],
    options: &MetricOptions,
) -> Result<f64, SaliencyError> {
    check_same_size(map, baseline)?;
    let fix = fixation_pixels(fixations, map.width, map.height, options.duplicates)?;
    let prob = |p: &Plane| {
        let mut v = values(p);
        rescale01(&mut v);
        to_distribution(v)
    };
    let (s, b) = (prob(map), prob(baseline));
    Ok(fix
        .iter()
        .map(|&i| (EPS + s[i]).log2() - (EPS + b[i]).log2())
        .sum::<f64>()
        / fix.len() as f64)
}

/// The seed's 2AFC (2.3): on each trial one pixel fixated by someone and one fixated by no one
/// are drawn; the model is right when the fixated one is more salient (ties count half).
/// Returns the share right, in [0, 1].
pub fn two_afc(
    map: &Plane,
    fixations: &[Fixation],
    options: &MetricOptions,
) -> Result<f64, SaliencyError> {
    let fixated = fixation_pixels(fixations, map.width, map.height, Duplicates::Merge)?;
    let n = map.data.len();
    if fixated.len() == n {
        return Err(SaliencyError::Mismatch(
            "2AFC: every pixel is fixated, no negatives".into(),
        ));
    }
    let mut is_fixated = vec![false; n];
    for &i in &fixated {
        is_fixated[i] = true;
    }
    let mut rng = options.rng(4);
    let mut score = 0.0;
    for _ in 0..options.trials_2afc.max(1) {
        let p = fixated[rng.random_range(0..fixated.len())];
        let q = loop {
            let q = rng.random_range(0..n);
            if !is_fixated[q] {
                break q;
            }
        };
        let (a, b) = (map.data[p], map.data[q]);
        score += if a > b {
            1.0
        } else if a == b {
            0.5
        } else {
            0.0
        };
    }
    Ok(score / options.trials_2afc.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(w: usize, h: usize, v: &[f32]) -> Plane {
        Plane::new(w, h, v.to_vec()).unwrap()
    }

    fn fx(points: &[(f64, f64)]) -> Vec<Fixation> {
        points.iter().map(|&(x, y)| Fixation { x, y }).collect()
    }

    fn exact() -> MetricOptions {
        MetricOptions {
            jitter: false,
            ..MetricOptions::mit()
        }
    }

    #[test]
    fn nss_golden() {
        // map 0..8 on 3×3: mean 4, sample sd sqrt(7.5); fixations on 8 and 6
        let m = plane(3, 3, &[0., 1., 2., 3., 4., 5., 6., 7., 8.]);
        let got = nss(&m, &fx(&[(2.0, 2.0), (0.0, 2.0)]), &exact()).unwrap();
        let want = ((8.0 - 4.0) + (6.0 - 4.0)) / 2.0 / 7.5f64.sqrt();
        assert!((got - want).abs() < 1e-12, "{got} {want}");
        // duplicates: merged count once, kept twice
        let dup = fx(&[(2.0, 2.0), (2.0, 2.0), (0.0, 0.0)]);
        let merged = nss(&m, &dup, &exact()).unwrap();
        let kept = nss(&m, &dup, &MetricOptions::pysaliency()).unwrap();
        assert!((merged - 0.0).abs() < 1e-12, "{merged}");
        assert!((kept - (4.0 + 4.0 - 4.0) / 3.0 / 7.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn auc_judd_golden() {
        // 2×2 map [0.9 0.1; 0.5 0.3], fixation on 0.5 (rescaled 0.5):
        // threshold 0.5: pixels ≥ 0.5 are 2, tp = 1, fp = (2−1)/(4−1) = 1/3;
        // curve (0,0) (1/3,1) (1,1): area = 1/3·½ + 2/3 = 5/6
        let m = plane(2, 2, &[0.9, 0.1, 0.5, 0.3]);
        let f = fx(&[(0.0, 1.0)]);
        let got = auc_judd(&m, &f, &exact()).unwrap();
        assert!((got - 5.0 / 6.0).abs() < 1e-12, "{got}");
        // all pixels as negatives: fp = 2/4: area = ½·½ + ½ = 3/4
        let all = MetricOptions {
            negatives: Negatives::AllPixels,
            ..exact()
        };
        assert!((auc_judd(&m, &f, &all).unwrap() - 0.75).abs() < 1e-12);
        // jitter moves the value by far less than the ties it breaks
        assert!((auc_judd(&m, &f, &MetricOptions::mit()).unwrap() - 5.0 / 6.0).abs() < 1e-6);
    }

    #[test]
    fn cc_kl_sim_golden() {
        let a = plane(2, 1, &[1.0, 3.0]);
        let b = plane(2, 1, &[2.0, 6.0]);
        assert!((cc(&a, &b).unwrap() - 1.0).abs() < 1e-12);
        assert!((cc(&a, &plane(2, 1, &[6.0, 2.0])).unwrap() + 1.0).abs() < 1e-12);
        // KL: S = (¼, ¾), F = (½, ½): ½ ln 2 + ½ ln(2/3)
        let kl = kl_divergence(&a, &plane(2, 1, &[1.0, 1.0])).unwrap();
        let want = 0.5 * (0.5f64 / 0.25).ln() + 0.5 * (0.5f64 / 0.75).ln();
        assert!((kl - want).abs() < 1e-9, "{kl} {want}");
        assert!(kl_divergence(&a, &b).unwrap().abs() < 1e-9);
        // SIM: rescaled a = (0, 1) → (0, 1); c = (1, 2, 4) rescaled (0, 1/3, 1) → (0, ¼, ¾)
        let c = plane(3, 1, &[1.0, 2.0, 4.0]);
        let d = plane(3, 1, &[0.0, 1.0, 1.0]);
        assert!((sim(&c, &d).unwrap() - (0.25 + 0.5)).abs() < 1e-9);
        assert!(cc(&a, &c).is_err(), "size mismatch must be an error");
    }

    #[test]
    fn information_gain_golden() {
        // map (0,1,1,0) → (0,½,½,0), baseline uniform (1,2,2,1) → (0,½,½,0)... use a
        // baseline (1,0,2,1) → rescaled (½,0,1,½) → (¼,0,½,¼)
        let m = plane(2, 2, &[0.0, 1.0, 1.0, 0.0]);
        let b = plane(2, 2, &[1.0, 0.0, 2.0, 1.0]);
        let got = information_gain(&m, &b, &fx(&[(0.0, 1.0)]), &exact()).unwrap();
        let want = (0.5f64 + EPS).log2() - (0.5f64 + EPS).log2();
        assert!((got - want).abs() < 1e-9);
        let got = information_gain(&m, &b, &fx(&[(1.0, 0.0)]), &exact()).unwrap();
        assert!(got > 40.0, "a fixation the baseline gives zero: {got}");
    }

    #[test]
    fn perfect_and_inverted_maps() {
        let (w, h) = (20, 20);
        let fix = fx(&[(5.0, 5.0), (6.0, 5.0), (14.0, 12.0)]);
        let opts = MetricOptions {
            splits: 20,
            trials_2afc: 2000,
            ..MetricOptions::mit()
        };
        let fmap = fixation_map(&fix, w, h, &opts).unwrap();
        let inverted = Plane {
            data: fmap.data.iter().map(|v| -v).collect(),
            ..fmap.clone()
        };
        assert!(auc_judd(&fmap, &fix, &opts).unwrap() > 0.95);
        // with three fixations the curve starts at (≈1, ⅓): the least area is about ⅙
        assert!(auc_judd(&inverted, &fix, &opts).unwrap() < 0.2);
        assert!(auc_borji(&fmap, &fix, &opts).unwrap() > 0.9);
        assert!(two_afc(&fmap, &fix, &opts).unwrap() > 0.95);
        assert!(two_afc(&inverted, &fix, &opts).unwrap() < 0.05);
        let other = fx(&[(2.0, 18.0), (18.0, 2.0), (10.0, 10.0)]);
        assert!(auc_shuffled(&fmap, &fix, &other, &opts).unwrap() > 0.8);
        assert!(nss(&fmap, &fix, &opts).unwrap() > 2.0);
        assert!((cc(&fmap, &fmap).unwrap() - 1.0).abs() < 1e-9);
        assert!((sim(&fmap, &fmap).unwrap() - 1.0).abs() < 1e-9);
        // sampled metrics are seeded: same options, same value
        assert_eq!(
            auc_borji(&fmap, &fix, &opts).unwrap(),
            auc_borji(&fmap, &fix, &opts).unwrap()
        );
    }

    #[test]
    fn antonio_blur_width() {
        // 1024×768 → n = 1024; fc = 8: s = 8/√ln2 = 9.609, σ = 1024/(√2 π s) = 23.98 px
        let sigma = FixationBlur::Antonio { fc: 8.0 }.sigma_px(1024, 768);
        assert!((sigma - 23.98).abs() < 0.01, "{sigma}");
    }

    #[test]
    fn bad_fixations_are_errors() {
        let m = plane(2, 2, &[0.0; 4]);
        assert!(nss(&m, &[], &exact()).is_err());
        let e = nss(&m, &fx(&[(5.0, 0.0)]), &exact()).unwrap_err();
        assert!(e.to_string().contains("outside"), "{e}");
    }
}
