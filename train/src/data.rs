//! Training data: windows of one or more recordings, split by time blocks per recording,
//! normalised with statistics of the training rows only, and gathered into `[J, B, w]`
//! minibatches for the batched branch layers.

use std::path::PathBuf;

use crate::error::Context;
use burn::tensor::{Device, Tensor, TensorData};
use perceive::checkpoint::{file_sha256, DatasetDigest, InputForm, Normalisation};
use perceive::dataset::windows::{sample_period, OBJECT_FEATURES};
use perceive::dataset::{ReadOptions, Recording, Windows};

use crate::config::DataConfig;
use crate::fit::{Batches, MiniBatch};

/// Windows of all datasets with their split and normalisation.
#[derive(Debug, Clone)]
pub struct TrainingData {
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Windows of every dataset, concatenated (physical units).
    pub windows: Windows,
    /// Visual features per window (rod length, radius), row-major; empty unless requested.
    pub features: Vec<f64>,
    /// Which dataset each window comes from.
    pub source: Vec<usize>,
    /// Training rows.
    pub train: Vec<usize>,
    /// Validation rows.
    pub validation: Vec<usize>,
    /// Statistics of the training rows.
    pub normalisation: Normalisation,
    /// Normalised inputs (f32, per window J × w joint-major).
    pub inputs: Vec<f32>,
    /// Normalised targets (rows × J).
    pub targets: Vec<f32>,
    /// Normalised features (rows × F).
    pub features_normalised: Vec<f32>,
    /// Digests of the datasets.
    pub digests: Vec<DatasetDigest>,
    /// Sample period (s), the median over datasets.
    pub dt: f64,
}

/// Means and standard deviations of columns over training rows, accumulated in two passes
/// (sums, then squared deviations from the means) in row order, so rows visited in memory and
/// rows streamed from files give the same bits.
#[derive(Debug, Clone)]
pub struct ColumnMoments {
    sums: Vec<f64>,
    means: Vec<f64>,
    squares: Vec<f64>,
    rows: usize,
}

impl ColumnMoments {
    /// No rows yet, `columns` columns.
    pub fn new(columns: usize) -> Self {
        Self {
            sums: vec![0.0; columns],
            means: Vec::new(),
            squares: vec![0.0; columns],
            rows: 0,
        }
    }

    /// First pass: adds a row, `value(c)` being column c.
    pub fn add_to_means(&mut self, value: impl Fn(usize) -> f64) {
        for (c, m) in self.sums.iter_mut().enumerate() {
            *m += value(c);
        }
        self.rows += 1;
    }

    /// Ends the first pass.
    pub fn end_means(&mut self) {
        let n = self.rows.max(1) as f64;
        self.means = self.sums.iter().map(|m| m / n).collect();
    }

    /// Second pass: adds the same row again.
    pub fn add_to_variances(&mut self, value: impl Fn(usize) -> f64) {
        for (c, v) in self.squares.iter_mut().enumerate() {
            let d = value(c) - self.means[c];
            *v += d * d;
        }
    }

    /// The means and standard deviations; a constant column keeps a unit scale rather than
    /// dividing by zero.
    pub fn finish(self) -> (Vec<f64>, Vec<f64>) {
        let n = self.rows.max(1) as f64;
        let std = self
            .squares
            .iter()
            .map(|v| {
                let s = (v / n).sqrt();
                if s > 1e-9 {
                    s
                } else {
                    1.0
                }
            })
            .collect();
        (self.means, std)
    }
}

/// The normalisation of training rows, built from their raw values in two passes. Potentiometer
/// windows share one scale per joint (a differentiating filter must see the same units at
/// every tap), taken at the centre sample; the q/q̇/q̈ form scales each channel.
#[derive(Debug, Clone)]
pub struct NormalisationBuilder {
    form: InputForm,
    width: usize,
    before: usize,
    inputs: ColumnMoments,
    targets: ColumnMoments,
    features: ColumnMoments,
}

impl NormalisationBuilder {
    /// For windows of `joints` × `width` readings (`before` samples before the centre) and
    /// `features` features per row.
    pub fn new(
        form: InputForm,
        joints: usize,
        width: usize,
        before: usize,
        features: usize,
    ) -> Self {
        let input_columns = match form {
            InputForm::Potentiometer => joints,
            InputForm::PositionVelocityAcceleration => joints * width,
        };
        Self {
            form,
            width,
            before,
            inputs: ColumnMoments::new(input_columns),
            targets: ColumnMoments::new(joints),
            features: ColumnMoments::new(features),
        }
    }

    /// Adds a training row (raw input window, targets, features) in the first pass (`first`)
    /// or the second.
    pub fn add(&mut self, first: bool, input: &[f64], target: &[f64], features: &[f64]) {
        let (form, width, before) = (self.form, self.width, self.before);
        let column = move |c: usize| match form {
            InputForm::Potentiometer => input[c * width + before],
            InputForm::PositionVelocityAcceleration => input[c],
        };
        if first {
            self.inputs.add_to_means(column);
            self.targets.add_to_means(|c| target[c]);
            self.features.add_to_means(|c| features[c]);
        } else {
            self.inputs.add_to_variances(column);
            self.targets.add_to_variances(|c| target[c]);
            self.features.add_to_variances(|c| features[c]);
        }
    }

    /// Ends the first pass.
    pub fn end_first_pass(&mut self) {
        self.inputs.end_means();
        self.targets.end_means();
        self.features.end_means();
    }

    /// The normalisation.
    pub fn finish(self) -> Normalisation {
        let width = self.width;
        let (input_mean, input_std) = match self.form {
            InputForm::Potentiometer => {
                let (m, s) = self.inputs.finish();
                let expand = |v: Vec<f64>| {
                    v.iter()
                        .flat_map(|x| std::iter::repeat_n(*x, width))
                        .collect::<Vec<_>>()
                };
                (expand(m), expand(s))
            }
            InputForm::PositionVelocityAcceleration => self.inputs.finish(),
        };
        let (target_mean, target_std) = self.targets.finish();
        let (feature_mean, feature_std) = self.features.finish();
        Normalisation {
            input_mean,
            input_std,
            target_mean,
            target_std,
            feature_mean,
            feature_std,
        }
    }
}

/// The time-block split of the recording at `path` sampled every `dt` s: its SHA-256, the
/// block length in samples and the split's seed. The split depends on the seed and the file
/// only, so a recording keeps its validation blocks whether it is trained alone (an expert)
/// or in a union (the gate), in memory or streamed: no expert's training windows leak into the
/// gate's validation.
pub fn split_of(
    path: &std::path::Path,
    config: &DataConfig,
    seed: u64,
    dt: f64,
) -> crate::error::Result<(String, usize, u64)> {
    let block = ((config.block_seconds / dt).round() as usize).max(1);
    let sha256 = file_sha256(path)?;
    let file_seed = u64::from_str_radix(&sha256[..16], 16).unwrap_or(0);
    Ok((sha256, block, seed ^ file_seed))
}

/// Keeps the first dataset's joint names in `first` (dataset `k` = 0) and refuses a later
/// dataset whose `names` differ.
pub fn same_joints(
    first: &mut Vec<String>,
    k: usize,
    path: &std::path::Path,
    names: &[String],
) -> crate::error::Result<()> {
    if k == 0 {
        *first = names.to_vec();
    } else if names != first.as_slice() {
        return Err(crate::error::TrainError::Invalid(format!(
            "dataset {} has joints {:?}, the first dataset {:?}",
            path.display(),
            names,
            first
        )));
    }
    Ok(())
}

impl TrainingData {
    /// Reads `paths`, builds windows and splits them. `with_features` adds the recorded rod
    /// features of every window (needed by gating and feature-input runs).
    pub fn load(
        paths: &[PathBuf],
        config: &DataConfig,
        seed: u64,
        with_features: bool,
    ) -> crate::error::Result<Self> {
        if paths.is_empty() {
            return Err(crate::error::TrainError::Invalid(
                "no dataset given".to_string(),
            ));
        }
        let mut all: Option<Windows> = None;
        let mut features = Vec::new();
        let mut source = Vec::new();
        let (mut train, mut validation) = (Vec::new(), Vec::new());
        let mut digests = Vec::new();
        let mut joint_names: Vec<String> = Vec::new();
        let mut periods = Vec::new();
        for (k, path) in paths.iter().enumerate() {
            let options = ReadOptions {
                skip_bad_samples: config.skip_bad_samples,
            };
            let rec = Recording::read_with(path, options)
                .with_context(|| format!("dataset {}", path.display()))?;
            if rec.position.is_empty() {
                return Err(crate::error::TrainError::Invalid(format!(
                    "dataset {} has no /joint_states messages",
                    path.display()
                )));
            }
            same_joints(&mut joint_names, k, path, &rec.joint_names)?;
            if rec.effort.iter().any(|e| e.is_empty()) {
                return Err(crate::error::TrainError::Invalid(format!(
                    "dataset {}: /joint_states messages without efforts (the targets)",
                    path.display()
                )));
            }
            let dt = sample_period(&rec).with_context(|| format!("dataset {}", path.display()))?;
            periods.push(dt);
            let w = Windows::from_recording_as(
                &rec,
                config.input_form,
                config.window_before,
                config.window_after,
            )
            .with_context(|| format!("dataset {}", path.display()))?;
            let (sha256, block, split_seed) = split_of(path, config, seed, dt)?;
            let (tr, va) = w.block_split(block, config.validation_fraction, split_seed);
            if !(!tr.is_empty() && !va.is_empty()) {
                return Err(crate::error::TrainError::Invalid(format!("dataset {}: {} windows give {} training and {} validation rows with {} s blocks; record longer or shorten data.block_seconds",
                path.display(),
                w.len(),
                tr.len(),
                va.len(),
                config.block_seconds)));
            }
            if with_features {
                features.extend(
                    w.object_features(&rec)
                        .with_context(|| format!("dataset {}", path.display()))?,
                );
            }
            let offset = all.as_ref().map_or(0, |a| a.len());
            train.extend(tr.iter().map(|r| r + offset));
            validation.extend(va.iter().map(|r| r + offset));
            source.extend(std::iter::repeat_n(k, w.len()));
            digests.push(DatasetDigest {
                path: path.display().to_string(),
                sha256,
            });
            match &mut all {
                None => all = Some(w),
                Some(a) => {
                    a.inputs.extend(w.inputs);
                    a.targets.extend(w.targets);
                    a.centers.extend(w.centers);
                }
            }
        }
        let windows = all.context("no windows")?;
        periods.sort_by(f64::total_cmp);
        let dt = periods[periods.len() / 2];
        let normalisation = statistics(&windows, &features, &train, config.input_form);
        Ok(Self {
            inputs: normalise(
                &windows.inputs,
                &normalisation.input_mean,
                &normalisation.input_std,
            ),
            targets: normalise(
                &windows.targets,
                &normalisation.target_mean,
                &normalisation.target_std,
            ),
            features_normalised: normalise(
                &features,
                &normalisation.feature_mean,
                &normalisation.feature_std,
            ),
            joint_names,
            windows,
            features,
            source,
            train,
            validation,
            normalisation,
            digests,
            dt,
        })
    }

    /// Joints J.
    pub fn joints(&self) -> usize {
        self.windows.joints
    }

    /// Inputs per joint w.
    pub fn width(&self) -> usize {
        self.windows.width()
    }

    /// Number of features F (0 without).
    pub fn feature_count(&self) -> usize {
        if self.features.is_empty() {
            0
        } else {
            OBJECT_FEATURES.len()
        }
    }

    /// `[B, F]` normalised features of `rows`.
    pub fn feature_batch(&self, rows: &[usize], device: &Device) -> Tensor<2> {
        gather_rows(
            &self.features_normalised,
            rows,
            self.feature_count(),
            device,
        )
    }
}

/// The normalisation of the training rows `train` ([`NormalisationBuilder`]).
fn statistics(
    windows: &Windows,
    features: &[f64],
    train: &[usize],
    form: InputForm,
) -> Normalisation {
    let (j, len) = (windows.joints, windows.input_len());
    let f = if features.is_empty() {
        0
    } else {
        OBJECT_FEATURES.len()
    };
    let mut builder = NormalisationBuilder::new(form, j, windows.width(), windows.before, f);
    for first in [true, false] {
        for &r in train {
            builder.add(
                first,
                &windows.inputs[r * len..(r + 1) * len],
                &windows.targets[r * j..(r + 1) * j],
                &features[r * f..(r + 1) * f],
            );
        }
        if first {
            builder.end_first_pass();
        }
    }
    builder.finish()
}

/// `(x − mean) / std` elementwise, cycling the statistics over rows.
pub fn normalise(values: &[f64], mean: &[f64], std: &[f64]) -> Vec<f32> {
    if mean.is_empty() {
        return Vec::new();
    }
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let c = i % mean.len();
            ((v - mean[c]) / std[c]) as f32
        })
        .collect()
}

/// Rows `rows` of a row-major `[N, J, w]` array as `[J, B, w]`.
pub fn gather_joint_major(values: &[f32], rows: &[usize], joints: usize, width: usize) -> Vec<f32> {
    let len = joints * width;
    let b = rows.len();
    let mut out = vec![0.0f32; len * b];
    for (k, &r) in rows.iter().enumerate() {
        let src = &values[r * len..(r + 1) * len];
        for j in 0..joints {
            let dst = (j * b + k) * width;
            out[dst..dst + width].copy_from_slice(&src[j * width..(j + 1) * width]);
        }
    }
    out
}

fn gather_rows(values: &[f32], rows: &[usize], columns: usize, device: &Device) -> Tensor<2> {
    let mut out = Vec::with_capacity(rows.len() * columns);
    for &r in rows {
        out.extend_from_slice(&values[r * columns..(r + 1) * columns]);
    }
    Tensor::from_data(TensorData::new(out, [rows.len(), columns]), device)
}

/// A minibatch of windows held by value: normalised inputs (per row `J × w`, joint-major),
/// targets and features, and for evaluation the targets in physical units. Made from rows in
/// memory ([`TrainingData::block`]) or from windows streamed off the files
/// ([`crate::stream::StreamingData`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RowBlock {
    /// Joints J.
    pub joints: usize,
    /// Inputs per joint w.
    pub width: usize,
    /// Features per row F (0 without).
    pub feature_count: usize,
    /// Normalised inputs, rows × J × w.
    pub inputs: Vec<f32>,
    /// Normalised targets, rows × J.
    pub targets: Vec<f32>,
    /// Normalised features, rows × F.
    pub features: Vec<f32>,
    /// Targets in physical units, rows × J (evaluation blocks; empty in training).
    pub raw_targets: Vec<f64>,
}

impl RowBlock {
    /// An empty block of this shape.
    pub fn empty(joints: usize, width: usize, feature_count: usize) -> Self {
        Self {
            joints,
            width,
            feature_count,
            ..Self::default()
        }
    }

    /// `[J, B, w]` inputs.
    pub fn input_tensor(&self, device: &Device) -> Tensor<3> {
        let (j, w, b) = (self.joints, self.width, self.rows());
        let all: Vec<usize> = (0..b).collect();
        Tensor::from_data(
            TensorData::new(gather_joint_major(&self.inputs, &all, j, w), [j, b, w]),
            device,
        )
    }

    /// `[B, J]` targets.
    pub fn target_tensor(&self, device: &Device) -> Tensor<2> {
        Tensor::from_data(
            TensorData::new(self.targets.clone(), [self.rows(), self.joints]),
            device,
        )
    }

    /// `[B, F]` features, or `None` without features.
    pub fn feature_tensor(&self, device: &Device) -> Option<Tensor<2>> {
        (self.feature_count > 0).then(|| {
            Tensor::from_data(
                TensorData::new(self.features.clone(), [self.rows(), self.feature_count]),
                device,
            )
        })
    }
}

impl MiniBatch for RowBlock {
    /// Rows B.
    fn rows(&self) -> usize {
        self.targets.len() / self.joints.max(1)
    }

    /// `parts` contiguous blocks of near-equal size (data-parallel training).
    fn split(&self, parts: usize) -> Vec<RowBlock> {
        let all: Vec<usize> = (0..self.rows()).collect();
        crate::fit::split_rows(&all, parts)
            .into_iter()
            .map(|rows| {
                let (lo, hi) = (rows.first().copied().unwrap_or(0), rows.len());
                let take = |v: &[f32], n: usize| v[lo * n..(lo + hi) * n].to_vec();
                RowBlock {
                    inputs: take(&self.inputs, self.joints * self.width),
                    targets: take(&self.targets, self.joints),
                    features: take(&self.features, self.feature_count),
                    raw_targets: if self.raw_targets.is_empty() {
                        Vec::new()
                    } else {
                        self.raw_targets[lo * self.joints..(lo + hi) * self.joints].to_vec()
                    },
                    ..RowBlock::empty(self.joints, self.width, self.feature_count)
                }
            })
            .collect()
    }
}

impl TrainingData {
    /// `rows` as a block (in this order), with their physical targets when `raw` is set.
    pub fn block(&self, rows: &[usize], raw: bool) -> RowBlock {
        let (j, len, f) = (
            self.joints(),
            self.joints() * self.width(),
            self.feature_count(),
        );
        let mut block = RowBlock::empty(j, self.width(), f);
        for &r in rows {
            block
                .inputs
                .extend_from_slice(&self.inputs[r * len..(r + 1) * len]);
            block
                .targets
                .extend_from_slice(&self.targets[r * j..(r + 1) * j]);
            block
                .features
                .extend_from_slice(&self.features_normalised[r * f..(r + 1) * f]);
            if raw {
                block
                    .raw_targets
                    .extend_from_slice(&self.windows.targets[r * j..(r + 1) * j]);
            }
        }
        block
    }
}

impl Batches for TrainingData {
    type Batch = RowBlock;
    fn rows(&self) -> usize {
        self.train.len()
    }
    fn epoch(
        &self,
        epoch: usize,
        seed: u64,
        batch: usize,
    ) -> Box<dyn Iterator<Item = crate::error::Result<RowBlock>> + '_> {
        Box::new(
            crate::fit::epoch_chunks(&self.train, seed, epoch, batch)
                .into_iter()
                .map(move |rows| Ok(self.block(&rows, false))),
        )
    }
}
