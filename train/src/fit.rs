//! The training loop shared by experts and gating networks: Adam over shuffled minibatches, a
//! learning-rate schedule, gradient clipping, validation after every epoch, early stopping,
//! a progress bar with loss and ETA, a log, resumable state, and a stop with the last good
//! checkpoint kept when the loss stops being finite.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::Context;
use burn::module::Module;
use burn::optim::grad_clipping::GradientClippingConfig;
use burn::optim::{AdamConfig, GradientsAccumulator, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use indicatif::{ProgressBar, ProgressStyle};
use perceive::checkpoint::StoredTensor;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::TrainingConfig;
use crate::network::named_values;

/// How this call of [`fit`] runs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Session {
    /// Continue from the run directory's resume state, if any.
    pub resume: bool,
    /// Stop after this many epochs of this call, keeping the resume state.
    pub pause_after: Option<usize>,
}

/// One epoch's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Epoch (0-based).
    pub epoch: usize,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Mean training loss over the epoch's minibatches (normalised MSE).
    pub train_loss: f64,
    /// Validation loss after the epoch.
    pub validation_loss: f64,
}

/// Why training stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// All epochs ran.
    Completed,
    /// Validation stopped improving.
    EarlyStopped,
    /// Paused on request after some epochs, with the resume state kept.
    Paused,
    /// The loss became NaN or infinite.
    Diverged {
        /// Epoch of the bad loss.
        epoch: usize,
        /// Minibatch within the epoch.
        step: usize,
    },
}

/// The state saved after every epoch for resuming.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResumeState {
    /// Epochs done.
    pub epochs_done: usize,
    /// Best validation loss so far.
    pub best_validation_loss: f64,
    /// Its epoch.
    pub best_epoch: Option<usize>,
    /// Epochs since the best.
    pub wait: usize,
    /// Figures so far.
    pub history: Vec<EpochRecord>,
}

/// What [`fit`] returns.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// Best epoch, if any epoch validated.
    pub best_epoch: Option<usize>,
    /// Best validation loss.
    pub best_validation_loss: f64,
    /// Per epoch.
    pub history: Vec<EpochRecord>,
    /// Why it stopped.
    pub stop: Stop,
    /// Whether it continued an earlier, interrupted run.
    pub resumed_from: Option<usize>,
}

/// Paths of the resume state inside a run directory: `state.json` and the weights and optimiser
/// state of the epoch it records (`model-E.safetensors`, `optimizer-E.bpk`, E = epochs done).
/// Each is written under a temporary name and renamed; the state file is written last and the
/// files of earlier epochs are removed after it, and a finished run removes it first, so a run
/// killed at any moment leaves either no state or a state whose own epoch's files are whole.
pub struct ResumeFiles {
    dir: PathBuf,
}

impl ResumeFiles {
    /// The resume files of `run_dir`.
    pub fn new(run_dir: &Path) -> Self {
        Self {
            dir: run_dir.join("resume"),
        }
    }
    fn state(&self) -> PathBuf {
        self.dir.join("state.json")
    }
    fn model(&self, epochs_done: usize) -> PathBuf {
        self.dir.join(format!("model-{epochs_done}.safetensors"))
    }
    fn optimizer(&self, epochs_done: usize) -> PathBuf {
        self.dir.join(format!("optimizer-{epochs_done}.bpk"))
    }
    /// Writes the resume state after `state.epochs_done` epochs.
    fn save<M: Module>(
        &self,
        state: &ResumeState,
        model: &M,
        optim: &ModuleOptimizer,
    ) -> crate::error::Result<()> {
        let done = state.epochs_done;
        write_tensors(&self.model(done), &named_values(model))?;
        let optimizer = self.optimizer(done);
        let bytes = optim.into_bytes().map_err(|e| {
            crate::error::TrainError::Invalid(format!("saving {}: {e:?}", optimizer.display()))
        })?;
        perceive::io::write_atomic(&optimizer, &bytes)?;
        perceive::io::write_atomic(&self.state(), serde_json::to_string(state)?.as_bytes())?;
        // Earlier epochs' files (and any a killed run left half-way) are no longer needed.
        let keep = [self.model(done), self.optimizer(done), self.state()];
        for entry in std::fs::read_dir(&self.dir)
            .with_context(|| format!("reading {}", self.dir.display()))?
            .filter_map(Result::ok)
        {
            if !keep.contains(&entry.path()) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
        Ok(())
    }
    /// Whether an interrupted run left state.
    pub fn exists(&self) -> bool {
        self.state().is_file()
    }
    /// Removes the state (after a finished run). `state.json` goes first, so a run killed
    /// while the rest is removed leaves no state naming files that are already gone; the
    /// leftovers are ignored by a later run (and removed by its first [`Self::save`]).
    pub fn remove(&self) -> crate::error::Result<()> {
        if self.exists() {
            std::fs::remove_file(self.state())
                .with_context(|| format!("removing {}", self.state().display()))?;
        }
        if self.dir.exists() {
            std::fs::remove_dir_all(&self.dir)
                .with_context(|| format!("removing {}", self.dir.display()))?;
        }
        Ok(())
    }
}

/// Writes named tensors as a plain safetensors file, atomically.
pub fn write_tensors(
    path: &Path,
    tensors: &BTreeMap<String, StoredTensor>,
) -> crate::error::Result<()> {
    let bytes = perceive::checkpoint::tensors_to_bytes(tensors, None)?;
    perceive::io::write_atomic(path, &bytes)?;
    Ok(())
}

/// Reads a plain safetensors file of F32 tensors.
pub fn read_tensors(path: &Path) -> crate::error::Result<BTreeMap<String, StoredTensor>> {
    let bytes = perceive::io::read_bounded(path, perceive::io::MAX_LARGE_INPUT_BYTES)
        .with_context(|| format!("reading {}", path.display()))?;
    Ok(perceive::checkpoint::tensors_from_bytes(path, &bytes)?)
}

/// Trains `model` on `devices` (autodiff devices; the model lives on the first).
///
/// - `loss(model, rows, device)`: the minibatch loss of `rows`, with the batch made on
///   `device` (the model's);
/// - `validate(model)`: the validation loss of an inference copy;
/// - `on_best(model, record)`: called with an inference copy whenever validation improves
///   (writes the checkpoint);
/// - `rebuild(values)`: the model from saved values (resuming).
///
/// With `session.resume` set and state present in `run_dir/resume`, training continues after
/// the last finished epoch with the saved weights and optimiser state; `session.pause_after`
/// stops after that many epochs of this call (a preemptible job's slice), keeping the state.
///
/// With more than one device every minibatch is trained data-parallel ([`data_parallel_step`]).
#[allow(clippy::too_many_arguments)]
pub fn fit<M: Module, S: Batches>(
    mut model: M,
    config: &TrainingConfig,
    devices: &[Device],
    batches: &S,
    run_dir: &Path,
    session: Session,
    loss: impl Fn(&M, &S::Batch, &Device) -> Tensor<1> + Sync,
    validate: impl Fn(&M) -> crate::error::Result<f64>,
    mut on_best: impl FnMut(&M, &EpochRecord) -> crate::error::Result<()>,
    rebuild: impl Fn(&BTreeMap<String, StoredTensor>) -> M,
    mut log: impl FnMut(&str) -> crate::error::Result<()>,
) -> crate::error::Result<FitOutcome> {
    let main_device = devices
        .first()
        .context("training needs at least one device")?;
    let mut adam = AdamConfig::new();
    if config.clip_norm > 0.0 {
        adam = adam.with_grad_clipping(Some(GradientClippingConfig::Norm(config.clip_norm as f32)));
    }
    let mut optim = adam.init();
    let files = ResumeFiles::new(run_dir);
    let mut state = ResumeState {
        epochs_done: 0,
        best_validation_loss: f64::INFINITY,
        best_epoch: None,
        wait: 0,
        history: Vec::new(),
    };
    let mut resumed_from = None;
    if session.resume && files.exists() {
        let text = perceive::io::read_text(&files.state())
            .with_context(|| format!("reading {}", files.state().display()))?;
        state = serde_json::from_str(&text)
            .with_context(|| format!("parsing {}", files.state().display()))?;
        let saved = read_tensors(&files.model(state.epochs_done))?;
        // The saved weights must be this architecture's, tensor for tensor.
        for (name, t) in named_values(&model) {
            match saved.get(&name) {
                Some(s) if s.shape == t.shape && s.values.iter().all(|v| v.is_finite()) => {}
                Some(s) => return Err(crate::error::TrainError::Invalid(format!("{}: tensor {name:?} has shape {:?} or non-finite values; the run's architecture needs {:?}",
                    files.model(state.epochs_done).display(),
                    s.shape,
                    t.shape))),
                None => return Err(crate::error::TrainError::Invalid(format!("{}: tensor {name:?} is missing; was the run's configuration changed?",
                    files.model(state.epochs_done).display()))),
            }
        }
        model = rebuild(&saved);
        let optimizer = files.optimizer(state.epochs_done);
        optim = optim.load(&optimizer).map_err(|e| {
            crate::error::TrainError::Invalid(format!("loading {}: {e:?}", optimizer.display()))
        })?;
        resumed_from = Some(state.epochs_done);
        log(&format!("resumed after epoch {}", state.epochs_done))?;
    }
    let train_rows = batches.rows();
    let steps_per_epoch = train_rows.div_ceil(config.batch);
    let remaining = config.epochs.saturating_sub(state.epochs_done);
    let bar = ProgressBar::new((remaining * steps_per_epoch) as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps  ETA {eta}  {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut stop = Stop::Completed;
    for epoch in state.epochs_done..config.epochs {
        let lr = config.learning_rate_at(epoch);
        let (mut sum, mut seen) = (0.0, 0usize);
        for (step, batch) in batches.epoch(epoch, config.seed, config.batch).enumerate() {
            let batch = batch?;
            seen += batch.rows();
            let (value, grads) = if devices.len() > 1 {
                data_parallel_step::<M, S>(&model, &batch, devices, &loss)?
            } else {
                let l = loss(&model, &batch, main_device);
                let value = l.clone().into_scalar::<f32>() as f64;
                (
                    value,
                    value
                        .is_finite()
                        .then(|| GradientsParams::from_grads(l.backward(), &model)),
                )
            };
            let Some(grads) = grads.filter(|_| value.is_finite()) else {
                stop = Stop::Diverged { epoch, step };
                break;
            };
            sum += value * batch.rows() as f64;
            model = optim.step(lr, model, grads);
            bar.inc(1);
        }
        if stop != Stop::Completed {
            break;
        }
        if seen != train_rows {
            return Err(crate::error::TrainError::Invalid(format!(
                "epoch {} gave {seen} training rows, not the {train_rows} the data holds",
                epoch + 1
            )));
        }
        let train_loss = sum / train_rows.max(1) as f64;
        let inference = model.valid();
        let validation_loss = validate(&inference)?;
        if !validation_loss.is_finite() {
            stop = Stop::Diverged {
                epoch,
                step: steps_per_epoch,
            };
            break;
        }
        let record = EpochRecord {
            epoch,
            learning_rate: lr,
            train_loss,
            validation_loss,
        };
        bar.set_message(format!(
            "epoch {} loss {train_loss:.4} val {validation_loss:.4}",
            epoch + 1
        ));
        let improved = validation_loss < state.best_validation_loss;
        if improved {
            state.best_validation_loss = validation_loss;
            state.best_epoch = Some(epoch);
            state.wait = 0;
            on_best(&inference, &record)?;
        } else {
            state.wait += 1;
        }
        log(&format!(
            "epoch {:4}  lr {:.2e}  train {:.6}  validation {:.6}{}",
            epoch + 1,
            lr,
            train_loss,
            validation_loss,
            if improved { "  best" } else { "" }
        ))?;
        state.history.push(record);
        state.epochs_done = epoch + 1;
        files.save(&state, &model, &optim)?;
        if config.patience > 0 && state.wait >= config.patience {
            stop = Stop::EarlyStopped;
            break;
        }
        if session
            .pause_after
            .is_some_and(|n| epoch + 1 - resumed_from.unwrap_or(0) >= n)
            && epoch + 1 < config.epochs
        {
            stop = Stop::Paused;
            break;
        }
    }
    bar.finish_and_clear();
    Ok(FitOutcome {
        best_epoch: state.best_epoch,
        best_validation_loss: state.best_validation_loss,
        history: state.history,
        stop,
        resumed_from,
    })
}

/// Where a run's minibatches come from, epoch by epoch: rows held in memory
/// ([`ShuffledRows`], [`crate::data::TrainingData`]) or windows streamed from the recordings
/// ([`crate::stream::StreamingData`]).
pub trait Batches: Sync {
    /// A minibatch.
    type Batch: MiniBatch;
    /// Training rows per epoch.
    fn rows(&self) -> usize;
    /// The minibatches of `epoch`, `batch` rows each (the last may be short), shuffled with
    /// `seed`.
    fn epoch(
        &self,
        epoch: usize,
        seed: u64,
        batch: usize,
    ) -> Box<dyn Iterator<Item = crate::error::Result<Self::Batch>> + '_>;
}

/// A minibatch as the loop sees it: its size, and its parts for data-parallel steps.
pub trait MiniBatch: Send + Sync + Sized {
    /// Rows.
    fn rows(&self) -> usize;
    /// `parts` contiguous parts ([`split_rows`]).
    fn split(&self, parts: usize) -> Vec<Self>;
}

impl MiniBatch for Vec<usize> {
    fn rows(&self) -> usize {
        self.len()
    }
    fn split(&self, parts: usize) -> Vec<Self> {
        split_rows(self, parts)
            .into_iter()
            .map(<[usize]>::to_vec)
            .collect()
    }
}

/// Rows in memory in `epoch`'s order ([`epoch_order`]), in minibatches of `batch` rows.
pub fn epoch_chunks(rows: &[usize], seed: u64, epoch: usize, batch: usize) -> Vec<Vec<usize>> {
    epoch_order(rows, seed, epoch)
        .chunks(batch.max(1))
        .map(<[usize]>::to_vec)
        .collect()
}

/// The seed of `epoch`'s shuffle.
pub fn epoch_seed(seed: u64, epoch: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9).wrapping_add(epoch as u64)
}

/// Rows in memory in `epoch`'s order: all of them shuffled with [`epoch_seed`].
pub fn epoch_order(rows: &[usize], seed: u64, epoch: usize) -> Vec<usize> {
    let mut order = rows.to_vec();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(epoch_seed(seed, epoch)));
    order
}

/// Training rows held in memory; a minibatch is their indices.
pub struct ShuffledRows<'a>(pub &'a [usize]);

impl Batches for ShuffledRows<'_> {
    type Batch = Vec<usize>;
    fn rows(&self) -> usize {
        self.0.len()
    }
    fn epoch(
        &self,
        epoch: usize,
        seed: u64,
        batch: usize,
    ) -> Box<dyn Iterator<Item = crate::error::Result<Vec<usize>>> + '_> {
        Box::new(epoch_chunks(self.0, seed, epoch, batch).into_iter().map(Ok))
    }
}

/// The contiguous parts of a minibatch for `parts` devices: sizes differ by at most one, the
/// larger first, and a batch smaller than the device count leaves the last devices idle.
pub fn split_rows(rows: &[usize], parts: usize) -> Vec<&[usize]> {
    let parts = parts.clamp(1, rows.len().max(1));
    let (size, extra) = (rows.len() / parts, rows.len() % parts);
    let mut out = Vec::with_capacity(parts);
    let mut start = 0;
    for k in 0..parts {
        let end = start + size + usize::from(k < extra);
        out.push(&rows[start..end]);
        start = end;
    }
    out
}

/// One data-parallel minibatch step with burn's multi-device mechanism, the one burn-train's
/// `MultiDeviceOptim::OptimMainDevice` strategy uses: the batch is split over the devices
/// ([`split_rows`]); on its own thread each device trains a replica made by `Module::fork`
/// on its part, with the part's loss weighted by its share of the batch; the gradients are
/// moved to the main device (`GradientsParams::to_device`) and summed there in device order
/// (`GradientsAccumulator`). The sum is the whole batch's mean-loss gradient, so one step on
/// D devices equals one step on one device up to float rounding, and the summing order makes
/// it the same bytes every time. (burn's collective all-reduce, its other mechanism, is not
/// implemented by the Flex CPU backend.)
///
/// Returns the batch loss and, when it is finite, the gradients on the main device.
pub fn data_parallel_step<M: Module, S: Batches>(
    model: &M,
    batch: &S::Batch,
    devices: &[Device],
    loss: &(impl Fn(&M, &S::Batch, &Device) -> Tensor<1> + Sync),
) -> crate::error::Result<(f64, Option<GradientsParams>)> {
    let main_device = devices
        .first()
        .context("training needs at least one device")?;
    let parts = batch.split(devices.len());
    let total = batch.rows().max(1) as f64;
    let outputs: Vec<_> = std::thread::scope(|scope| {
        let workers: Vec<_> = parts
            .iter()
            .zip(devices)
            .map(|(part, device)| {
                let replica = model.clone();
                scope.spawn(move || {
                    let replica = replica.fork(device);
                    let share = part.rows() as f64 / total;
                    let l = loss(&replica, part, device).mul_scalar(share);
                    let value = l.clone().into_scalar::<f32>() as f64;
                    let grads = value.is_finite().then(|| {
                        GradientsParams::from_grads(l.backward(), &replica)
                            .to_device(main_device, &replica)
                    });
                    (value, grads)
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join()).collect()
    });
    let mut accumulator = GradientsAccumulator::<M>::new();
    let mut value = 0.0;
    let mut finite = true;
    for (k, output) in outputs.into_iter().enumerate() {
        let (part_value, grads) = output.map_err(|_| {
            crate::error::TrainError::Invalid(format!(
                "the training worker on device {k} ({:?}) panicked",
                devices[k]
            ))
        })?;
        value += part_value;
        match grads {
            Some(g) => accumulator.accumulate(model, g),
            None => finite = false,
        }
    }
    Ok((value, finite.then(|| accumulator.grads())))
}

/// Mean squared error of `[B, J]` predictions.
pub fn mse(predicted: Tensor<2>, target: Tensor<2>) -> Tensor<1> {
    (predicted - target).powi_scalar(2).mean()
}
