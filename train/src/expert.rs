//! Training an inverse-dynamics expert (seed 5.2.2, Figure 5.6, Table 5.2) on one or more
//! recordings, with the parametric physics model fitted on the same windows as the baseline,
//! and the run directory: `model.safetensors` (best epoch), `config.toml`, `train.log`,
//! `metrics.json`, `report.md` and `loss.svg`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::Context;
use burn::tensor::{Device, Tensor, TensorData};
use perceive::checkpoint::{
    Architecture, DatasetDigest, ExpertArchitecture, Manifest, ModelKind, Normalisation, FORMAT,
};
use perceive::control::PhysicsInverseModel;
use perceive::dataset::windows::OBJECT_FEATURES;
use perceive::dataset::Windows;
use perceive::metrics::{fit_metrics, FitAccumulator, FitMetrics};
use perceive::sim::ArmConfig;
use serde::Serialize;

use crate::checkpoint::{git_revision, load_expert, save, save_best};
use crate::config::RunConfig;
use crate::data::{gather_joint_major, normalise, RowBlock, TrainingData};
use crate::fit::{fit, mse, Batches, FitOutcome, MiniBatch, Session, Stop};
use crate::network::{initial_values, named_values, ExpertNet};
use crate::report::RunLog;
use crate::stream::StreamingData;

/// Rows evaluated per forward pass outside training.
const EVAL_CHUNK: usize = 4096;

/// Predictions of `net` for `rows` of `data`, in physical units (rows × J).
pub fn predict(net: &ExpertNet, data: &TrainingData, rows: &[usize], device: &Device) -> Vec<f64> {
    predict_windows(
        net,
        &data.normalisation,
        &data.windows,
        &data.features,
        rows,
        device,
    )
}

/// Predictions of `net` (trained with normalisation `norm`) for `rows` of raw `windows` and
/// their `features` (rows × F, or empty), in physical units.
pub fn predict_windows(
    net: &ExpertNet,
    norm: &Normalisation,
    windows: &Windows,
    features: &[f64],
    rows: &[usize],
    device: &Device,
) -> Vec<f64> {
    let j = windows.joints;
    let w = windows.width();
    let f = norm.feature_mean.len();
    let mut out = Vec::with_capacity(rows.len() * j);
    for chunk in rows.chunks(EVAL_CHUNK) {
        let mut x = Vec::with_capacity(chunk.len() * j * w);
        let mut fv = Vec::with_capacity(chunk.len() * f);
        for &r in chunk {
            x.extend(normalise(
                &windows.inputs[r * j * w..(r + 1) * j * w],
                &norm.input_mean,
                &norm.input_std,
            ));
            if f > 0 {
                fv.extend(normalise(
                    &features[r * f..(r + 1) * f],
                    &norm.feature_mean,
                    &norm.feature_std,
                ));
            }
        }
        let all: Vec<usize> = (0..chunk.len()).collect();
        let x = Tensor::from_data(
            TensorData::new(gather_joint_major(&x, &all, j, w), [j, chunk.len(), w]),
            device,
        );
        let ft = (f > 0).then(|| Tensor::from_data(TensorData::new(fv, [chunk.len(), f]), device));
        let y = net.forward(x, ft).into_data();
        let values = y.as_slice::<f32>().map(|s| s.to_vec()).unwrap_or_default();
        for (i, v) in values.iter().enumerate() {
            let c = i % j;
            out.push(*v as f64 * norm.target_std[c] + norm.target_mean[c]);
        }
    }
    out
}

/// Targets of `rows` in physical units.
pub fn targets(data: &TrainingData, rows: &[usize]) -> Vec<f64> {
    let j = data.joints();
    rows.iter()
        .flat_map(|&r| data.windows.targets[r * j..(r + 1) * j].iter().copied())
        .collect()
}

/// The result of an expert run.
#[derive(Debug, Clone, Serialize)]
pub struct ExpertResult {
    /// Network metrics on the validation rows.
    pub network: FitMetrics,
    /// Physics model metrics on the same rows (when configured).
    pub physics: Option<FitMetrics>,
    /// Best epoch (0-based).
    pub best_epoch: usize,
    /// Epochs run.
    pub epochs: usize,
    /// Validation rows.
    pub validation_rows: usize,
    /// Training rows.
    pub training_rows: usize,
    /// Why training stopped.
    pub stop: Stop,
}

/// What an expert run needs of its data: windows held in memory ([`TrainingData`]) or
/// streamed from the recordings ([`StreamingData`]).
pub trait ExpertData: Batches<Batch = RowBlock> {
    /// Joint names.
    fn joint_names(&self) -> &[String];
    /// Digests of the datasets.
    fn digests(&self) -> &[DatasetDigest];
    /// Statistics of the training windows.
    fn normalisation(&self) -> &Normalisation;
    /// Samples before and after a window's centre.
    fn window(&self) -> (usize, usize);
    /// Joints J.
    fn joints(&self) -> usize;
    /// Inputs per joint w.
    fn width(&self) -> usize;
    /// Features per window F (0 without).
    fn feature_count(&self) -> usize;
    /// All windows of the datasets.
    fn window_count(&self) -> usize;
    /// Validation windows.
    fn validation_rows(&self) -> usize;
    /// The validation windows in blocks of [`EVAL_CHUNK`] rows, with physical targets.
    fn validation_blocks(&self) -> Box<dyn Iterator<Item = crate::error::Result<RowBlock>> + '_>;
    /// The physics baseline's validation metrics, when configured and possible.
    fn physics(
        &self,
        config: &RunConfig,
        log: &mut RunLog,
    ) -> crate::error::Result<Option<FitMetrics>>;

    /// Normalised validation loss of `net`.
    fn validation_loss(&self, net: &ExpertNet, device: &Device) -> crate::error::Result<f64> {
        let mut total = 0.0;
        for block in self.validation_blocks() {
            let block = block?;
            let l = mse(
                net.forward(block.input_tensor(device), block.feature_tensor(device)),
                block.target_tensor(device),
            );
            total += l.into_scalar::<f32>() as f64 * block.rows() as f64;
        }
        Ok(total / self.validation_rows().max(1) as f64)
    }

    /// Pearson r and nMSE of `net` on the validation windows, in physical units.
    fn validation_metrics(
        &self,
        net: &ExpertNet,
        device: &Device,
    ) -> crate::error::Result<FitMetrics> {
        let norm = self.normalisation();
        let j = self.joints();
        let mut metrics = FitAccumulator::new(j);
        for block in self.validation_blocks() {
            let block = block?;
            let y = net
                .forward(block.input_tensor(device), block.feature_tensor(device))
                .into_data();
            let values = y.as_slice::<f32>().map(|s| s.to_vec()).unwrap_or_default();
            let predicted: Vec<f64> = values
                .iter()
                .enumerate()
                .map(|(i, v)| *v as f64 * norm.target_std[i % j] + norm.target_mean[i % j])
                .collect();
            metrics.add(&predicted, &block.raw_targets);
        }
        Ok(metrics.finish())
    }
}

impl ExpertData for TrainingData {
    fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    fn digests(&self) -> &[DatasetDigest] {
        &self.digests
    }
    fn normalisation(&self) -> &Normalisation {
        &self.normalisation
    }
    fn window(&self) -> (usize, usize) {
        (self.windows.before, self.windows.after)
    }
    fn joints(&self) -> usize {
        TrainingData::joints(self)
    }
    fn width(&self) -> usize {
        TrainingData::width(self)
    }
    fn feature_count(&self) -> usize {
        TrainingData::feature_count(self)
    }
    fn window_count(&self) -> usize {
        self.windows.len()
    }
    fn validation_rows(&self) -> usize {
        self.validation.len()
    }
    fn validation_blocks(&self) -> Box<dyn Iterator<Item = crate::error::Result<RowBlock>> + '_> {
        Box::new(
            self.validation
                .chunks(EVAL_CHUNK)
                .map(|rows| Ok(self.block(rows, true))),
        )
    }
    /// The whole validation set at once ([`fit_metrics`]).
    fn validation_metrics(
        &self,
        net: &ExpertNet,
        device: &Device,
    ) -> crate::error::Result<FitMetrics> {
        let predicted = predict(net, self, &self.validation, device);
        let measured = targets(self, &self.validation);
        Ok(fit_metrics(
            &predicted,
            &measured,
            TrainingData::joints(self),
        ))
    }
    fn physics(
        &self,
        config: &RunConfig,
        log: &mut RunLog,
    ) -> crate::error::Result<Option<FitMetrics>> {
        match (&config.physics, config.data.input_form) {
            (Some(p), perceive::checkpoint::InputForm::Potentiometer) => {
                let arm = ArmConfig::load(&p.robot)
                    .with_context(|| format!("physics baseline robot {}", p.robot.display()))?;
                let mut model = PhysicsInverseModel::fit(
                    &arm.description(),
                    &self.joint_names,
                    &self.windows,
                    &self.train,
                    self.dt,
                )?;
                let predicted = model.predict_rows(&self.windows, &self.validation)?;
                let measured = targets(self, &self.validation);
                Ok(Some(fit_metrics(
                    &predicted,
                    &measured,
                    TrainingData::joints(self),
                )))
            }
            (Some(_), form) => {
                log.line(&format!(
                    "physics baseline skipped: it needs potentiometer windows, not {form:?}"
                ))?;
                Ok(None)
            }
            (None, _) => Ok(None),
        }
    }
}

impl ExpertData for StreamingData {
    fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    fn digests(&self) -> &[DatasetDigest] {
        &self.digests
    }
    fn normalisation(&self) -> &Normalisation {
        &self.normalisation
    }
    fn window(&self) -> (usize, usize) {
        StreamingData::window(self)
    }
    fn joints(&self) -> usize {
        StreamingData::joints(self)
    }
    fn width(&self) -> usize {
        StreamingData::width(self)
    }
    fn feature_count(&self) -> usize {
        StreamingData::feature_count(self)
    }
    fn window_count(&self) -> usize {
        self.windows
    }
    fn validation_rows(&self) -> usize {
        self.validation_rows
    }
    fn validation_blocks(&self) -> Box<dyn Iterator<Item = crate::error::Result<RowBlock>> + '_> {
        Box::new(StreamingData::validation_blocks(self, EVAL_CHUNK))
    }
    fn physics(
        &self,
        config: &RunConfig,
        log: &mut RunLog,
    ) -> crate::error::Result<Option<FitMetrics>> {
        if config.physics.is_some() {
            log.line(
                "physics baseline skipped: its least-squares fit holds the training windows in memory, and this run streams them (data.stream)",
            )?;
        }
        Ok(None)
    }
}

/// Trains an expert on `datasets` into `out` (see the module docs). `with_features` trains the
/// baseline that takes the rod's length and radius as extra inputs. With `data.stream` the
/// windows are streamed from the recordings ([`StreamingData`]) instead of loaded.
pub fn train_expert(
    config: &RunConfig,
    datasets: &[PathBuf],
    out: &Path,
    session: Session,
    with_features: bool,
) -> crate::error::Result<ExpertResult> {
    let mut log = RunLog::start(out, config, session.resume)?;
    let seed = config.training.seed;
    if config.data.stream {
        let data = StreamingData::prepare(datasets, &config.data, seed, with_features)?;
        log.line(&format!(
            "streaming the windows from the recordings, shuffle buffer {} windows",
            config.data.shuffle_buffer
        ))?;
        let result = train_on(
            config,
            &data,
            datasets.len(),
            out,
            session,
            with_features,
            &mut log,
        )?;
        log.line(&format!(
            "streamed: at most {} windows held at once in training, blocks of {EVAL_CHUNK} in validation",
            data.peak_rows()
        ))?;
        Ok(result)
    } else {
        let data = TrainingData::load(datasets, &config.data, seed, with_features)?;
        train_on(
            config,
            &data,
            datasets.len(),
            out,
            session,
            with_features,
            &mut log,
        )
    }
}

/// [`train_expert`] on prepared data.
fn train_on(
    config: &RunConfig,
    data: &impl ExpertData,
    dataset_count: usize,
    out: &Path,
    session: Session,
    with_features: bool,
    log: &mut RunLog,
) -> crate::error::Result<ExpertResult> {
    let seed = config.training.seed;
    log.line(&format!(
        "{} windows from {} dataset(s): {} training, {} validation; J = {}, w = {}",
        data.window_count(),
        dataset_count,
        data.rows(),
        data.validation_rows(),
        data.joints(),
        data.width()
    ))?;
    let arch = ExpertArchitecture {
        joints: data.joints(),
        width: data.width(),
        branch: config.network.branch.clone(),
        trunk: config.network.trunk.clone(),
        features: data.feature_count(),
    };
    let (window_before, window_after) = data.window();
    let mut manifest = Manifest {
        format: FORMAT.into(),
        kind: if with_features {
            ModelKind::ExpertWithFeatures
        } else {
            ModelKind::Expert
        },
        architecture: Architecture::Expert(arch.clone()),
        input_form: config.data.input_form,
        window_before,
        window_after,
        joint_names: data.joint_names().to_vec(),
        feature_names: if with_features {
            OBJECT_FEATURES.iter().map(|s| s.to_string()).collect()
        } else {
            Vec::new()
        },
        normalisation: data.normalisation().clone(),
        datasets: data.digests().to_vec(),
        experts: Vec::new(),
        git_revision: git_revision(),
        software_version: env!("CARGO_PKG_VERSION").into(),
        seed,
        epochs: 0,
        metrics: BTreeMap::new(),
    };
    let (eval_device, train_devices) = crate::device::training_devices(&config.training)?;
    let train_device = train_devices[0].clone();
    let model =
        ExpertNet::from_values(&arch, &initial_values(&arch.tensors(), seed), &train_device);
    let outcome: FitOutcome = fit(
        model,
        &config.training,
        &train_devices,
        data,
        out,
        session,
        |m: &ExpertNet, block: &RowBlock, device: &Device| {
            mse(
                m.forward(block.input_tensor(device), block.feature_tensor(device)),
                block.target_tensor(device),
            )
        },
        |m: &ExpertNet| data.validation_loss(m, &eval_device),
        |m: &ExpertNet, record| save_best(out, &manifest, record, &named_values(m)),
        |values| ExpertNet::from_values(&arch, values, &train_device),
        |line| log.line(line),
    )?;
    finish(out, log, &outcome)?;
    let best_epoch = outcome.best_epoch.context("no epoch finished")?;
    let (net, file) = load_expert(out, &eval_device)?;
    let network = data.validation_metrics(&net, &eval_device)?;
    let physics = data.physics(config, log)?;
    manifest = file.manifest.clone();
    manifest
        .metrics
        .insert("pearson_r".into(), network.overall_r);
    manifest.metrics.insert("nmse".into(), network.overall_nmse);
    // Per joint, for the suite's network-versus-physics rule.
    let joints = data.joint_names().to_vec();
    for (name, r) in joints.iter().zip(&network.pearson_r) {
        manifest.metrics.insert(format!("pearson_r.{name}"), *r);
    }
    if let Some(p) = &physics {
        for (name, r) in joints.iter().zip(&p.pearson_r) {
            manifest
                .metrics
                .insert(format!("physics_pearson_r.{name}"), *r);
        }
        manifest
            .metrics
            .insert("physics_pearson_r".into(), p.overall_r);
        manifest
            .metrics
            .insert("physics_nmse".into(), p.overall_nmse);
    }
    save(out, &manifest, &file.tensors)?;
    let result = ExpertResult {
        network,
        physics,
        best_epoch,
        epochs: outcome.history.len(),
        validation_rows: data.validation_rows(),
        training_rows: data.rows(),
        stop: outcome.stop.clone(),
    };
    crate::report::write_expert_report(out, data.digests(), data.joint_names(), &result, &outcome)?;
    log.line(&format!(
        "validation Pearson r {:.4} (nMSE {:.4}){}",
        result.network.overall_r,
        result.network.overall_nmse,
        result
            .physics
            .as_ref()
            .map(|p| format!(
                "; physics model r {:.4} (nMSE {:.4})",
                p.overall_r, p.overall_nmse
            ))
            .unwrap_or_default()
    ))?;
    Ok(result)
}

/// Logs why training stopped; a diverged run is an error after the last good checkpoint is
/// kept.
pub fn finish(out: &Path, log: &mut RunLog, outcome: &FitOutcome) -> crate::error::Result<()> {
    let weights = out.join(perceive::checkpoint::WEIGHTS_FILE);
    match &outcome.stop {
        Stop::Diverged { epoch, step } => {
            let kept = match outcome.best_epoch {
                Some(b) if weights.is_file() => format!(
                    "kept the checkpoint of epoch {} (validation {:.6}) at {}",
                    b + 1,
                    outcome.best_validation_loss,
                    weights.display()
                ),
                _ => "no epoch finished, so there is no checkpoint".into(),
            };
            let msg = format!(
                "training diverged: the loss became non-finite at epoch {} minibatch {step}; {kept}. Lower training.learning_rate or enable training.clip_norm.",
                epoch + 1
            );
            log.line(&msg)?;
            return Err(crate::error::TrainError::Invalid(msg));
        }
        Stop::Paused => {
            log.line(&format!(
                "paused after epoch {}; continue with --resume",
                outcome.history.len()
            ))?;
            return Ok(());
        }
        Stop::EarlyStopped => log.line(&format!(
            "early stop after epoch {}: no validation improvement for the patience; best epoch {}",
            outcome.history.len(),
            outcome.best_epoch.map_or(0, |b| b + 1)
        ))?,
        Stop::Completed => log.line(&format!(
            "completed {} epochs; best epoch {}",
            outcome.history.len(),
            outcome.best_epoch.map_or(0, |b| b + 1)
        ))?,
    }
    crate::fit::ResumeFiles::new(out).remove()
}
