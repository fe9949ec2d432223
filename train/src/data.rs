//! Training data: windows of one or more recordings, split by time blocks per recording,
//! normalised with statistics of the training rows only, and gathered into `[J, B, w]`
//! minibatches for the batched branch layers.

use std::path::PathBuf;

use anyhow::Context;
use burn::tensor::{Device, Tensor, TensorData};
use perceive::checkpoint::{file_sha256, DatasetDigest, InputForm, Normalisation};
use perceive::dataset::windows::{sample_period, OBJECT_FEATURES};
use perceive::dataset::{ReadOptions, Recording, Windows};

use crate::config::DataConfig;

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

fn mean_std(
    columns: usize,
    rows: &[usize],
    value: impl Fn(usize, usize) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = rows.len().max(1) as f64;
    let mut mean = vec![0.0; columns];
    let mut var = vec![0.0; columns];
    for &r in rows {
        for (c, m) in mean.iter_mut().enumerate() {
            *m += value(r, c);
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    for &r in rows {
        for (c, v) in var.iter_mut().enumerate() {
            let d = value(r, c) - mean[c];
            *v += d * d;
        }
    }
    // A constant column keeps a unit scale rather than dividing by zero.
    let std = var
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
    (mean, std)
}

impl TrainingData {
    /// Reads `paths`, builds windows and splits them. `with_features` adds the recorded rod
    /// features of every window (needed by gating and feature-input runs).
    pub fn load(
        paths: &[PathBuf],
        config: &DataConfig,
        seed: u64,
        with_features: bool,
    ) -> anyhow::Result<Self> {
        anyhow::ensure!(!paths.is_empty(), "no dataset given");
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
                anyhow::bail!("dataset {} has no /joint_states messages", path.display());
            }
            if k == 0 {
                joint_names = rec.joint_names.clone();
            } else if rec.joint_names != joint_names {
                anyhow::bail!(
                    "dataset {} has joints {:?}, the first dataset {:?}",
                    path.display(),
                    rec.joint_names,
                    joint_names
                );
            }
            if rec.effort.iter().any(|e| e.is_empty()) {
                anyhow::bail!(
                    "dataset {}: /joint_states messages without efforts (the targets)",
                    path.display()
                );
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
            let block = ((config.block_seconds / dt).round() as usize).max(1);
            // The split depends on the seed and the file only, so a recording keeps its
            // validation blocks whether it is trained alone (an expert) or in a union (the
            // gate): no expert's training windows leak into the gate's validation.
            let sha256 = file_sha256(path)?;
            let file_seed = u64::from_str_radix(&sha256[..16], 16).unwrap_or(0);
            let (tr, va) = w.block_split(block, config.validation_fraction, seed ^ file_seed);
            anyhow::ensure!(
                !tr.is_empty() && !va.is_empty(),
                "dataset {}: {} windows give {} training and {} validation rows with {} s blocks; record longer or shorten data.block_seconds",
                path.display(),
                w.len(),
                tr.len(),
                va.len(),
                config.block_seconds
            );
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

    /// `[J, B, w]` normalised inputs of `rows`.
    pub fn input_batch(&self, rows: &[usize], device: &Device) -> Tensor<3> {
        let (j, w) = (self.joints(), self.width());
        Tensor::from_data(
            TensorData::new(
                gather_joint_major(&self.inputs, rows, j, w),
                [j, rows.len(), w],
            ),
            device,
        )
    }

    /// `[B, J]` normalised targets of `rows`.
    pub fn target_batch(&self, rows: &[usize], device: &Device) -> Tensor<2> {
        gather_rows(&self.targets, rows, self.joints(), device)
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

/// The normalisation of the training rows `train`. Potentiometer windows share one scale per
/// joint (a differentiating filter must see the same units at every tap); the q/q̇/q̈ form
/// scales each channel.
fn statistics(
    windows: &Windows,
    features: &[f64],
    train: &[usize],
    form: InputForm,
) -> Normalisation {
    let j = windows.joints;
    let width = windows.width();
    let len = windows.input_len();
    let (input_mean, input_std) = match form {
        InputForm::Potentiometer => {
            let (m, s) = mean_std(j, train, |r, c| {
                windows.inputs[r * len + c * width + windows.before]
            });
            let expand = |v: Vec<f64>| {
                v.iter()
                    .flat_map(|x| std::iter::repeat_n(*x, width))
                    .collect::<Vec<_>>()
            };
            (expand(m), expand(s))
        }
        InputForm::PositionVelocityAcceleration => {
            mean_std(len, train, |r, c| windows.inputs[r * len + c])
        }
    };
    let (target_mean, target_std) = mean_std(j, train, |r, c| windows.targets[r * j + c]);
    let f = if features.is_empty() {
        0
    } else {
        OBJECT_FEATURES.len()
    };
    let (feature_mean, feature_std) = mean_std(f, train, |r, c| features[r * f + c]);
    Normalisation {
        input_mean,
        input_std,
        target_mean,
        target_std,
        feature_mean,
        feature_std,
    }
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
