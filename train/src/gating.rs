//! The vision gating network (seed Figure 5.7): visual features of the held rod (length,
//! radius) → weights w over E frozen experts, output `Σ_e w_e p_e`, trained on the union of the
//! experts' datasets. The experts are frozen, so their predictions on every window are computed
//! once and the gate is trained on them (the same gradient as backpropagating through frozen
//! experts, at a fraction of the cost). Also: evaluating any checkpoint on a recording (r, nMSE
//! and, for a gate, the mean weights), for the held-out object and the decoy.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use crate::error::Context;
use burn::tensor::{Device, Tensor, TensorData};
use perceive::checkpoint::{
    Architecture, CheckpointFile, ExpertRef, GateOutput, GatingArchitecture, Manifest, ModelKind,
    Normalisation, FORMAT,
};
use perceive::dataset::windows::OBJECT_FEATURES;
use perceive::dataset::{Recording, Windows};
use perceive::metrics::{fit_metrics, FitMetrics};
use serde::Serialize;

use crate::checkpoint::{git_revision, load_expert, load_gating, save, save_best};
use crate::config::{DataConfig, RunConfig};
use crate::data::{normalise, TrainingData};
use crate::expert::{finish, predict_windows};
use crate::fit::{fit, mse, Session, ShuffledRows};
use crate::network::{initial_values, named_values, ExpertNet, GatingNet};
use crate::report::RunLog;

/// `target` relative to the directory `base` (both made absolute).
pub fn relative_path(target: &Path, base: &Path) -> crate::error::Result<PathBuf> {
    let abs = |p: &Path| -> crate::error::Result<PathBuf> {
        p.canonicalize()
            .with_context(|| format!("resolving {}", p.display()))
    };
    let (t, b) = (abs(target)?, abs(base)?);
    let tc: Vec<Component> = t.components().collect();
    let bc: Vec<Component> = b.components().collect();
    let common = tc.iter().zip(&bc).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c.as_os_str());
    }
    Ok(out)
}

/// A frozen expert.
struct Frozen {
    net: ExpertNet,
    file: CheckpointFile,
    dir: PathBuf,
}

fn load_experts(paths: &[PathBuf], device: &Device) -> crate::error::Result<Vec<Frozen>> {
    if paths.is_empty() {
        return Err(crate::error::TrainError::Invalid(
            "the gate needs at least one expert".to_string(),
        ));
    }
    let mut out: Vec<Frozen> = Vec::new();
    for p in paths {
        let (net, file) = load_expert(p, device)?;
        if file.manifest.kind != ModelKind::Expert {
            return Err(crate::error::TrainError::Invalid(format!(
                "{}: the gate mixes plain experts, this is {}",
                p.display(),
                file.manifest.kind.name()
            )));
        }
        if let Some(first) = out.first() {
            let (a, b) = (&first.file.manifest, &file.manifest);
            if !(a.joint_names == b.joint_names
                && a.input_form == b.input_form
                && a.window_before == b.window_before
                && a.window_after == b.window_after)
            {
                return Err(crate::error::TrainError::Invalid(format!(
                    "experts {} and {} differ in joints or input windows",
                    first.dir.display(),
                    p.display()
                )));
            }
        }
        out.push(Frozen {
            net,
            file,
            dir: p.clone(),
        });
    }
    Ok(out)
}

/// The result of a gating run.
#[derive(Debug, Clone, Serialize)]
pub struct GatingResult {
    /// Mixture metrics on the validation rows of all datasets.
    pub mixture: FitMetrics,
    /// Per dataset: path, mean gate weights on its windows, and the mixture's metrics.
    pub per_dataset: Vec<DatasetEvaluation>,
    /// Best epoch (0-based).
    pub best_epoch: usize,
    /// Epochs run.
    pub epochs: usize,
}

/// A checkpoint evaluated on one recording.
#[derive(Debug, Clone, Serialize)]
pub struct DatasetEvaluation {
    /// Recording.
    pub dataset: String,
    /// Rod features of the recording's windows (the camera's measurement when recorded), if
    /// any.
    pub features: Vec<f64>,
    /// Mean gate weights (gating only).
    pub mean_weights: Vec<f64>,
    /// Fit on the evaluated rows.
    pub metrics: FitMetrics,
    /// Mean predicted pressure difference per joint (V): how the model responds to the object.
    pub mean_prediction: Vec<f64>,
    /// Mean measured pressure difference per joint (V).
    pub mean_measured: Vec<f64>,
    /// SHA-256 of the recording.
    pub sha256: String,
    /// Whether the recording trained the model or any of its experts (by digest, from the
    /// manifests): in sample, not held out.
    pub in_sample: bool,
}

impl DatasetEvaluation {
    /// Mean over joints of (mean predicted − mean measured) (V): positive when the model
    /// expects more effort than the object takes (the decoy's over-lift).
    pub fn mean_bias(&self) -> f64 {
        let n = self.mean_prediction.len().max(1) as f64;
        self.mean_prediction
            .iter()
            .zip(&self.mean_measured)
            .map(|(p, m)| p - m)
            .sum::<f64>()
            / n
    }
}

fn column_means(values: &[f64], columns: usize) -> Vec<f64> {
    let rows = values.len().checked_div(columns).unwrap_or(0).max(1) as f64;
    (0..columns)
        .map(|c| values.iter().skip(c).step_by(columns.max(1)).sum::<f64>() / rows)
        .collect()
}

/// Gate data: features and the experts' predictions scaled by the target std.
struct GateData<'a> {
    data: &'a TrainingData,
    /// `[N, E, J]` flattened: `p_e / σ_j`.
    scaled_predictions: Vec<f32>,
    /// `[N, J]`: `y / σ_j`.
    scaled_targets: Vec<f32>,
    experts: usize,
}

impl GateData<'_> {
    fn batch(&self, rows: &[usize], device: &Device) -> (Tensor<2>, Tensor<3>, Tensor<2>) {
        let (j, e) = (self.data.joints(), self.experts);
        let mut p = Vec::with_capacity(rows.len() * e * j);
        let mut y = Vec::with_capacity(rows.len() * j);
        for &r in rows {
            p.extend_from_slice(&self.scaled_predictions[r * e * j..(r + 1) * e * j]);
            y.extend_from_slice(&self.scaled_targets[r * j..(r + 1) * j]);
        }
        (
            self.data.feature_batch(rows, device),
            Tensor::from_data(TensorData::new(p, [rows.len(), e, j]), device),
            Tensor::from_data(TensorData::new(y, [rows.len(), j]), device),
        )
    }
}

/// `Σ_e w_e p_e` for `[B, E]` weights and `[B, E, J]` predictions.
fn mix(weights: Tensor<2>, predictions: Tensor<3>) -> Tensor<2> {
    let [b, _, j] = predictions.dims();
    (weights.unsqueeze_dim::<3>(2) * predictions)
        .sum_dim(1)
        .reshape([b, j])
}

/// Trains the gate over `experts` on `datasets` into `out`.
pub fn train_gating(
    config: &RunConfig,
    experts: &[PathBuf],
    datasets: &[PathBuf],
    out: &Path,
    session: Session,
) -> crate::error::Result<GatingResult> {
    let mut log = RunLog::start(out, config, session.resume)?;
    if config.data.stream {
        return Err(crate::error::TrainError::Invalid("data.stream is for expert runs: the gate trains on its experts' predictions of the windows, held in memory".to_string()));
    }
    let (eval_device, train_devices) = crate::device::training_devices(&config.training)?;
    let frozen = load_experts(experts, &eval_device)?;
    let first = &frozen[0].file.manifest;
    let data_cfg = DataConfig {
        input_form: first.input_form,
        window_before: first.window_before,
        window_after: first.window_after,
        ..config.data.clone()
    };
    let seed = config.training.seed;
    let data = TrainingData::load(datasets, &data_cfg, seed, true)?;
    for f in &frozen {
        f.file.check_joints(&f.dir, &data.joint_names)?;
    }
    let (n, j, e) = (data.windows.len(), data.joints(), frozen.len());
    let all: Vec<usize> = (0..n).collect();
    let per_expert: Vec<Vec<f64>> = frozen
        .iter()
        .map(|f| {
            predict_windows(
                &f.net,
                &f.file.manifest.normalisation,
                &data.windows,
                &[],
                &all,
                &eval_device,
            )
        })
        .collect();
    let sigma = &data.normalisation.target_std;
    let mut scaled_predictions = Vec::with_capacity(n * e * j);
    for r in 0..n {
        for p in &per_expert {
            for c in 0..j {
                scaled_predictions.push((p[r * j + c] / sigma[c]) as f32);
            }
        }
    }
    let scaled_targets: Vec<f32> = data
        .windows
        .targets
        .iter()
        .enumerate()
        .map(|(i, y)| (y / sigma[i % j]) as f32)
        .collect();
    let gd = GateData {
        data: &data,
        scaled_predictions,
        scaled_targets,
        experts: e,
    };
    log.line(&format!(
        "gate over {e} experts on {} windows from {} dataset(s): {} training, {} validation",
        n,
        datasets.len(),
        data.train.len(),
        data.validation.len()
    ))?;
    let arch = GatingArchitecture {
        features: OBJECT_FEATURES.len(),
        hidden: config.gate.hidden.clone(),
        experts: e,
        output: config.gate.output,
    };
    let refs = frozen
        .iter()
        .map(|f| {
            Ok(ExpertRef {
                dir: relative_path(&f.dir, out)?.display().to_string(),
                sha256: f.file.sha256.clone(),
            })
        })
        .collect::<crate::error::Result<Vec<_>>>()?;
    let manifest = Manifest {
        format: FORMAT.into(),
        kind: ModelKind::Gating,
        architecture: Architecture::Gating(arch.clone()),
        input_form: first.input_form,
        window_before: first.window_before,
        window_after: first.window_after,
        joint_names: data.joint_names.clone(),
        feature_names: OBJECT_FEATURES.iter().map(|s| s.to_string()).collect(),
        normalisation: Normalisation {
            input_mean: Vec::new(),
            input_std: Vec::new(),
            target_mean: data.normalisation.target_mean.clone(),
            target_std: data.normalisation.target_std.clone(),
            feature_mean: data.normalisation.feature_mean.clone(),
            feature_std: data.normalisation.feature_std.clone(),
        },
        datasets: data.digests.clone(),
        experts: refs,
        git_revision: git_revision(),
        software_version: env!("CARGO_PKG_VERSION").into(),
        seed,
        epochs: 0,
        metrics: BTreeMap::new(),
    };
    let train_device = train_devices[0].clone();
    let output = config.gate.output;
    let gate = GatingNet::from_values(&arch, &initial_values(&arch.tensors(), seed), &train_device);
    let outcome = fit(
        gate,
        &config.training,
        &train_devices,
        &ShuffledRows(&data.train),
        out,
        session,
        |g: &GatingNet, rows: &Vec<usize>, device: &Device| {
            let (f, p, y) = gd.batch(rows, device);
            mse(mix(g.weights(f, output), p), y)
        },
        |g: &GatingNet| {
            let (f, p, y) = gd.batch(&data.validation, &eval_device);
            Ok(mse(mix(g.weights(f, output), p), y).into_scalar::<f32>() as f64)
        },
        |g: &GatingNet, record| save_best(out, &manifest, record, &named_values(g)),
        |values| GatingNet::from_values(&arch, values, &train_device),
        |line| log.line(line),
    )?;
    finish(out, &mut log, &outcome)?;
    let best_epoch = outcome.best_epoch.context("no epoch finished")?;
    let (gate, file) = load_gating(out, &eval_device)?;
    // Weights and mixture of validation rows, all together and per dataset.
    let evaluate_rows = |rows: &[usize]| {
        let w = gate_weights(&gate, output, data.feature_batch(rows, &eval_device));
        let predicted = mix_rows(&w, &per_expert, rows, j);
        (predicted, mean_weights(&w, e))
    };
    let (predicted, _) = evaluate_rows(&data.validation);
    let measured = crate::expert::targets(&data, &data.validation);
    let mixture = fit_metrics(&predicted, &measured, j);
    let mut per_dataset = Vec::new();
    for (k, path) in datasets.iter().enumerate() {
        let rows: Vec<usize> = data
            .validation
            .iter()
            .copied()
            .filter(|&r| data.source[r] == k)
            .collect();
        let (predicted, weights) = evaluate_rows(&rows);
        let features = rows
            .first()
            .map(|&r| data.features[r * 2..r * 2 + 2].to_vec())
            .unwrap_or_default();
        let measured = crate::expert::targets(&data, &rows);
        per_dataset.push(DatasetEvaluation::new(
            path, features, weights, &predicted, &measured, j,
        ));
    }
    let mut m = file.manifest.clone();
    m.metrics.insert("pearson_r".into(), mixture.overall_r);
    m.metrics.insert("nmse".into(), mixture.overall_nmse);
    save(out, &m, &file.tensors)?;
    let result = GatingResult {
        mixture,
        per_dataset,
        best_epoch,
        epochs: outcome.history.len(),
    };
    crate::report::write_loss_plot(&out.join("loss.svg"), &outcome.history)?;
    perceive::io::write_atomic(
        &out.join("metrics.json"),
        serde_json::to_string_pretty(&result)?.as_bytes(),
    )?;
    log.line(&format!(
        "validation Pearson r {:.4} (nMSE {:.4})",
        result.mixture.overall_r, result.mixture.overall_nmse
    ))?;
    Ok(result)
}

/// Gate weights `[rows, E]` (row-major) for normalised features `[rows, F]`.
fn gate_weights(gate: &GatingNet, output: GateOutput, features: Tensor<2>) -> Vec<f32> {
    let w = gate.weights(features, output).into_data();
    w.as_slice::<f32>().map(|s| s.to_vec()).unwrap_or_default()
}

/// `Σ_e w_e p_e` per row: `weights` `[k, E]` for the k-th of `rows`, `per_expert[e]` indexed by
/// the row itself (`[rows, J]`).
fn mix_rows(weights: &[f32], per_expert: &[Vec<f64>], rows: &[usize], joints: usize) -> Vec<f64> {
    let e = per_expert.len();
    let mut out = vec![0.0; rows.len() * joints];
    for (k, &r) in rows.iter().enumerate() {
        for (x, p) in per_expert.iter().enumerate() {
            let we = weights[k * e + x] as f64;
            for c in 0..joints {
                out[k * joints + c] += we * p[r * joints + c];
            }
        }
    }
    out
}

/// Per-expert means of row-major `[rows, E]` weights.
fn mean_weights(weights: &[f32], experts: usize) -> Vec<f64> {
    let w: Vec<f64> = weights.iter().map(|v| *v as f64).collect();
    column_means(&w, experts)
}

impl DatasetEvaluation {
    fn new(
        dataset: &Path,
        features: Vec<f64>,
        mean_weights: Vec<f64>,
        predicted: &[f64],
        measured: &[f64],
        joints: usize,
    ) -> Self {
        Self {
            dataset: dataset.display().to_string(),
            features,
            mean_weights,
            metrics: fit_metrics(predicted, measured, joints),
            mean_prediction: column_means(predicted, joints),
            mean_measured: column_means(measured, joints),
            sha256: String::new(),
            in_sample: false,
        }
    }
}

/// Evaluates a checkpoint of any kind on every window of a recording.
pub fn evaluate(checkpoint: &Path, dataset: &Path) -> crate::error::Result<DatasetEvaluation> {
    let device = Device::flex();
    let file = CheckpointFile::open(checkpoint)?;
    let m = &file.manifest;
    let rec = Recording::read(dataset).with_context(|| format!("dataset {}", dataset.display()))?;
    file.check_joints(checkpoint, &rec.joint_names)?;
    let windows = Windows::from_recording_as(&rec, m.input_form, m.window_before, m.window_after)?;
    let rows: Vec<usize> = (0..windows.len()).collect();
    let features = match m.kind {
        ModelKind::Expert => Vec::new(),
        _ => windows.object_features(&rec)?,
    };
    let j = windows.joints;
    let measured: Vec<f64> = windows.targets.clone();
    let (predicted, weights) = match m.kind {
        ModelKind::Expert | ModelKind::ExpertWithFeatures => {
            let (net, _) = load_expert(checkpoint, &device)?;
            (
                predict_windows(&net, &m.normalisation, &windows, &features, &rows, &device),
                Vec::new(),
            )
        }
        ModelKind::Gating => {
            let (gate, _) = load_gating(checkpoint, &device)?;
            let Architecture::Gating(arch) = &m.architecture else {
                return Err(crate::error::TrainError::Invalid(
                    "inconsistent gating manifest".to_string(),
                ));
            };
            let dir = perceive::checkpoint::run_directory(checkpoint);
            let mut per_expert = Vec::new();
            for r in &m.experts {
                let (net, ef) = load_expert(&dir.join(&r.dir), &device)?;
                if ef.sha256 != r.sha256 {
                    return Err(crate::error::TrainError::Invalid(format!(
                        "expert {} changed since the gate was trained",
                        r.dir
                    )));
                }
                per_expert.push(predict_windows(
                    &net,
                    &ef.manifest.normalisation,
                    &windows,
                    &[],
                    &rows,
                    &device,
                ));
            }
            let fnorm = normalise(
                &features,
                &m.normalisation.feature_mean,
                &m.normalisation.feature_std,
            );
            let f = OBJECT_FEATURES.len();
            let ft = Tensor::from_data(TensorData::new(fnorm, [rows.len(), f]), &device);
            let w = gate_weights(&gate, arch.output, ft);
            (
                mix_rows(&w, &per_expert, &rows, j),
                mean_weights(&w, per_expert.len()),
            )
        }
    };
    // The features the windows carry: the camera's measurement when the recording has one.
    let feats = windows
        .object_features(&rec)
        .ok()
        .and_then(|f| f.get(..OBJECT_FEATURES.len()).map(<[f64]>::to_vec))
        .unwrap_or_default();
    let sha256 = perceive::checkpoint::sha256_hex(
        &std::fs::read(dataset).with_context(|| format!("dataset {}", dataset.display()))?,
    );
    let trained_on = training_digests(checkpoint)?;
    Ok(DatasetEvaluation {
        in_sample: trained_on.contains(&sha256),
        sha256,
        ..DatasetEvaluation::new(dataset, feats, weights, &predicted, &measured, j)
    })
}

/// The SHA-256 of every recording that trained the checkpoint at `checkpoint` or, for a gate,
/// any of its experts (their manifests' `datasets`).
pub fn training_digests(
    checkpoint: &Path,
) -> crate::error::Result<std::collections::BTreeSet<String>> {
    let file = CheckpointFile::open(checkpoint)?;
    let dir = perceive::checkpoint::run_directory(checkpoint);
    let mut out: std::collections::BTreeSet<String> = file
        .manifest
        .datasets
        .iter()
        .map(|d| d.sha256.clone())
        .collect();
    for e in &file.manifest.experts {
        out.extend(training_digests(&dir.join(&e.dir))?);
    }
    Ok(out)
}
