//! Scores saliency models on a fixation dataset (seed 2.3): every model's map of every
//! stimulus at a working size, the fixation metrics per image, their means, and paired
//! t-tests between a reference model (EMI) and each other model over images, as the seed
//! compares EMI with Itti and SUN (`t(428) = 18.46`, `t(428) = 2.48`).

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::dataset::{DatasetItem, FixationDataset};
use super::image::{Plane, RgbImage};
use super::metrics::{self, Fixation, MetricOptions};
use super::models::{center_bias, ModelKind, Models};
use super::SaliencyError;

/// What to evaluate and how.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EvalSettings {
    /// The models, in report order.
    pub models: Vec<ModelKind>,
    /// The model the others are tested against.
    pub reference: ModelKind,
    /// Longest side of the working size every map is computed and scored at.
    pub max_side: usize,
    /// Metric switches and seeds.
    pub metrics: MetricOptions,
}

/// The metrics, by the names the tables use.
pub const POINT_METRICS: [&str; 6] = ["2afc", "auc_judd", "auc_borji", "sauc", "nss", "ig"];
/// The metrics of map against map.
pub const MAP_METRICS: [&str; 3] = ["cc", "kl", "sim"];

/// One model's scores on one image.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ImageScores {
    /// Stimulus name.
    pub image: String,
    /// Metric → value.
    pub scores: BTreeMap<String, f64>,
}

/// One model's scores.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModelScores {
    /// The model.
    pub model: ModelKind,
    /// Per image, in dataset order.
    pub per_image: Vec<ImageScores>,
    /// Metric → (mean, sample sd) over images.
    pub summary: BTreeMap<String, (f64, f64)>,
}

/// A paired t-test over images of `reference − other` on one metric.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PairedTest {
    /// Metric.
    pub metric: String,
    /// The reference model.
    pub reference: ModelKind,
    /// The other model.
    pub other: ModelKind,
    /// Mean difference reference − other.
    pub mean_difference: f64,
    /// t statistic.
    pub t: f64,
    /// Degrees of freedom (images − 1).
    pub df: usize,
    /// Two-sided p.
    pub p: f64,
}

/// The whole evaluation.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Evaluation {
    /// The settings.
    pub settings: EvalSettings,
    /// Stimuli scored.
    pub images: usize,
    /// Fixation points dropped for lying outside their image.
    pub dropped_fixations: usize,
    /// Per model.
    pub models: Vec<ModelScores>,
    /// Reference against each other model, per metric.
    pub tests: Vec<PairedTest>,
}

/// One stimulus prepared at the working size.
pub struct Prepared {
    /// The stimulus at the working size.
    pub image: RgbImage,
    /// Its fixations in the working grid.
    pub fixations: Vec<Fixation>,
    /// The fixation map at the working size (the dataset's, or blurred points).
    pub fixation_map: Plane,
}

fn to_grid(f: &Fixation, sx: f64, sy: f64, w: usize, h: usize) -> Fixation {
    Fixation {
        x: ((f.x + 0.5) * sx - 0.5).clamp(0.0, w as f64 - 1.0),
        y: ((f.y + 0.5) * sy - 0.5).clamp(0.0, h as f64 - 1.0),
    }
}

/// Reads a stimulus and its fixation data at the working size.
pub fn prepare(
    item: &DatasetItem,
    max_side: usize,
    options: &MetricOptions,
) -> Result<Prepared, SaliencyError> {
    let original = RgbImage::read(&item.image)?;
    let image = original.fit_within(max_side);
    let (w, h) = (image.width, image.height);
    let (sx, sy) = (w as f64 / item.width as f64, h as f64 / item.height as f64);
    let fixations: Vec<Fixation> = item
        .fixations
        .iter()
        .map(|f| to_grid(f, sx, sy, w, h))
        .collect();
    let fixation_map = match &item.fixation_map {
        Some(path) => Plane::read(path)?.resized(w, h),
        None => metrics::fixation_map(&fixations, w, h, options)?,
    };
    Ok(Prepared {
        image,
        fixations,
        fixation_map,
    })
}

/// Scores every model on every stimulus; `progress` is called once per stimulus.
pub fn evaluate(
    dataset: &FixationDataset,
    models: &Models,
    settings: &EvalSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<Evaluation, SaliencyError> {
    if settings.models.is_empty() {
        return Err(SaliencyError::Settings("no models to evaluate".into()));
    }
    // every image's fixations in [0, 1] coordinates, for the shuffled AUC's negatives
    let unit: Vec<Vec<(f64, f64)>> = dataset
        .items
        .iter()
        .map(|it| {
            it.fixations
                .iter()
                .map(|f| {
                    (
                        (f.x + 0.5) / it.width as f64,
                        (f.y + 0.5) / it.height as f64,
                    )
                })
                .collect()
        })
        .collect();
    let per_image: Vec<Vec<ImageScores>> = dataset
        .items
        .par_iter()
        .enumerate()
        .map(|(index, item)| {
            let options = MetricOptions {
                seed: settings.metrics.seed.wrapping_add(index as u64),
                ..settings.metrics.clone()
            };
            let prepared = prepare(item, settings.max_side, &options)?;
            let (w, h) = (prepared.image.width, prepared.image.height);
            let others: Vec<Fixation> = unit
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != index)
                .flat_map(|(_, f)| f.iter())
                .map(|&(u, v)| Fixation {
                    x: (u * w as f64 - 0.5).clamp(0.0, w as f64 - 1.0),
                    y: (v * h as f64 - 0.5).clamp(0.0, h as f64 - 1.0),
                })
                .collect();
            let baseline = center_bias(w, h, models.center_sigma);
            let mut out = Vec::with_capacity(settings.models.len());
            for &kind in &settings.models {
                let map = models.map(kind, &prepared.image)?;
                let named = |e: SaliencyError| SaliencyError::Format {
                    path: item.image.clone(),
                    reason: format!("{kind}: {e}"),
                };
                let mut scores = BTreeMap::new();
                if !prepared.fixations.is_empty() {
                    let f = &prepared.fixations;
                    scores.insert(
                        "2afc".into(),
                        metrics::two_afc(&map, f, &options).map_err(named)?,
                    );
                    scores.insert(
                        "auc_judd".into(),
                        metrics::auc_judd(&map, f, &options).map_err(named)?,
                    );
                    scores.insert(
                        "auc_borji".into(),
                        metrics::auc_borji(&map, f, &options).map_err(named)?,
                    );
                    if !others.is_empty() {
                        scores.insert(
                            "sauc".into(),
                            metrics::auc_shuffled(&map, f, &others, &options).map_err(named)?,
                        );
                    }
                    scores.insert(
                        "nss".into(),
                        metrics::nss(&map, f, &options).map_err(named)?,
                    );
                    scores.insert(
                        "ig".into(),
                        metrics::information_gain(&map, &baseline, f, &options).map_err(named)?,
                    );
                }
                let fm = &prepared.fixation_map;
                scores.insert("cc".into(), metrics::cc(&map, fm).map_err(named)?);
                scores.insert(
                    "kl".into(),
                    metrics::kl_divergence(&map, fm).map_err(named)?,
                );
                scores.insert("sim".into(), metrics::sim(&map, fm).map_err(named)?);
                if let Some((name, v)) = scores.iter().find(|(_, v)| !v.is_finite()) {
                    return Err(SaliencyError::Format {
                        path: item.image.clone(),
                        reason: format!("{kind}: {name} is {v}"),
                    });
                }
                out.push(ImageScores {
                    image: item.name.clone(),
                    scores,
                });
            }
            progress();
            Ok(out)
        })
        .collect::<Result<_, SaliencyError>>()?;
    let mut model_scores = Vec::new();
    for (m, &kind) in settings.models.iter().enumerate() {
        let per: Vec<ImageScores> = per_image.iter().map(|row| row[m].clone()).collect();
        let mut summary = BTreeMap::new();
        for metric in POINT_METRICS.iter().chain(&MAP_METRICS) {
            let v: Vec<f64> = per
                .iter()
                .filter_map(|s| s.scores.get(*metric).copied())
                .collect();
            if let Some(ms) = crate::metrics::mean_sd(&v) {
                summary.insert(metric.to_string(), ms);
            }
        }
        model_scores.push(ModelScores {
            model: kind,
            per_image: per,
            summary,
        });
    }
    let tests = paired_tests(&model_scores, settings.reference);
    Ok(Evaluation {
        settings: settings.clone(),
        images: dataset.items.len(),
        dropped_fixations: dataset.items.iter().map(|i| i.dropped).sum(),
        models: model_scores,
        tests,
    })
}

/// Paired two-sided t-tests of the reference against every other model, per metric.
fn paired_tests(models: &[ModelScores], reference: ModelKind) -> Vec<PairedTest> {
    let Some(refm) = models.iter().find(|m| m.model == reference) else {
        return Vec::new();
    };
    let mut tests = Vec::new();
    for other in models.iter().filter(|m| m.model != reference) {
        for metric in POINT_METRICS.iter().chain(&MAP_METRICS) {
            let diffs: Vec<f64> = refm
                .per_image
                .iter()
                .zip(&other.per_image)
                .filter_map(|(a, b)| Some(a.scores.get(*metric)? - b.scores.get(*metric)?))
                .collect();
            if let Some(test) = paired_t(&diffs) {
                tests.push(PairedTest {
                    metric: metric.to_string(),
                    reference,
                    other: other.model,
                    ..test
                });
            }
        }
    }
    tests
}

/// The one-sample t-test of `differences` against 0 (None for fewer than two or no spread).
pub fn paired_t(differences: &[f64]) -> Option<PairedTest> {
    let test = crate::metrics::one_sample_t(differences)?;
    Some(PairedTest {
        metric: String::new(),
        reference: ModelKind::Emi,
        other: ModelKind::Emi,
        mean_difference: test.mean,
        t: test.t,
        df: test.df,
        p: test.p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paired_t_golden() {
        // differences 1, 2, 3: mean 2, sd 1, t = 2 / (1/√3) = 3.4641, df 2, p = 0.0742
        let t = paired_t(&[1.0, 2.0, 3.0]).unwrap();
        assert!((t.t - 3.4641).abs() < 1e-4 && t.df == 2, "{t:?}");
        assert!((t.p - 0.0742).abs() < 1e-3, "{}", t.p);
        assert!(paired_t(&[1.0]).is_none());
    }
}
