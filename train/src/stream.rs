//! Training data streamed from recordings too long to hold in memory (`data.stream`): a day of
//! recordings trains through the same loop as the demo's minutes, with memory bounded by the
//! shuffle buffer, one MCAP chunk and one segment of samples, not by the recordings' length.
//!
//! Preparation reads each recording three times, one segment at a time
//! ([`Recording::stream_segments`]): once for its sample times (the sample period, the windows
//! that span no gap, the time-block split as a rule on a window's centre, [`BlockSplit`]), then
//! twice over the training windows for the normalisation (means, then squared deviations, in
//! the order the in-memory path uses, so both give the same statistics to the bit). The split
//! is the in-memory one too, so a streamed run validates on the same windows.
//!
//! Each epoch a reader thread streams the recordings (in an order shuffled per epoch) and
//! passes the training windows through a shuffle buffer of `data.shuffle_buffer` rows, the
//! approximate shuffle of tf.data and WebDataset: the buffer fills, then each new window
//! replaces a randomly chosen one, which goes to the minibatch. With a buffer at least as large
//! as the training set it is a uniform shuffle. The reader works while the trainer trains, and
//! two minibatches wait between them at most. Validation streams the validation windows in
//! file order.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;

use crate::error::Context;
use perceive::checkpoint::{DatasetDigest, InputForm, Normalisation};
use perceive::dataset::messages::ObjectInfo;
use perceive::dataset::windows::{
    gap_free_centers, median_period, BlockSplit, Role, OBJECT_FEATURES,
};
use perceive::dataset::{ReadOptions, Recording, Windows};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::DataConfig;
use crate::data::{normalise, same_joints, split_of, NormalisationBuilder, RowBlock};
use crate::fit::{epoch_seed, Batches};

/// Samples per segment read at a time (plus the window's overlap).
const SEGMENT_SAMPLES: usize = 8192;

/// Minibatches the reader thread may have ready before the trainer takes them.
const READY_BATCHES: usize = 2;

/// One recording's plan.
#[derive(Debug, Clone)]
struct FilePlan {
    path: PathBuf,
    period: f64,
    split: BlockSplit,
    objects: Vec<(u64, ObjectInfo)>,
}

/// What every pass over the recordings needs.
#[derive(Debug)]
struct Plan {
    files: Vec<FilePlan>,
    form: InputForm,
    before: usize,
    after: usize,
    with_features: bool,
    options: ReadOptions,
    joints: usize,
    width: usize,
    /// Most windows held at once by a reader (shuffle buffer and minibatch being filled).
    peak_rows: AtomicUsize,
}

/// One window as the passes see it: raw inputs, targets and features.
struct RawRow<'a> {
    input: &'a [f64],
    target: &'a [f64],
    features: &'a [f64],
}

impl Plan {
    fn feature_count(&self) -> usize {
        if self.with_features {
            OBJECT_FEATURES.len()
        } else {
            0
        }
    }

    /// Calls `visit` with each window of `role` of the files in `order`, in file order.
    fn for_each_window(
        &self,
        order: &[usize],
        role: Role,
        mut visit: impl FnMut(RawRow<'_>) -> crate::error::Result<()>,
    ) -> crate::error::Result<()> {
        let (before, after) = Windows::span(self.form, self.before, self.after);
        let overlap = before + after;
        let (j, f) = (self.joints, self.feature_count());
        for &k in order {
            let file = &self.files[k];
            let here = || format!("dataset {}", file.path.display());
            Recording::stream_segments::<crate::error::TrainError>(
                &file.path,
                self.options,
                SEGMENT_SAMPLES,
                overlap,
                |segment, first| {
                    if segment.position.len() <= overlap {
                        return Ok(());
                    }
                    let windows = Windows::from_recording_as_with_period(
                        segment,
                        self.form,
                        self.before,
                        self.after,
                        file.period,
                    )
                    .with_context(here)?;
                    let features = if self.with_features {
                        let times = Recording {
                            time_ns: segment.time_ns.clone(),
                            objects: file.objects.clone(),
                            ..Recording::default()
                        };
                        windows.object_features(&times).with_context(here)?
                    } else {
                        Vec::new()
                    };
                    let len = windows.input_len();
                    for (i, &c) in windows.centers.iter().enumerate() {
                        // A window belongs to the segment it starts in.
                        if c - before >= SEGMENT_SAMPLES || file.split.role(first + c) != Some(role)
                        {
                            continue;
                        }
                        visit(RawRow {
                            input: &windows.inputs[i * len..(i + 1) * len],
                            target: &windows.targets[i * j..(i + 1) * j],
                            features: &features[i * f..(i + 1) * f],
                        })?;
                    }
                    Ok(())
                },
            )
            .with_context(here)?;
        }
        Ok(())
    }
}

/// Recordings prepared for streaming (see the module docs).
#[derive(Debug, Clone)]
pub struct StreamingData {
    plan: Arc<Plan>,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Statistics of the training windows.
    pub normalisation: Normalisation,
    /// Digests of the datasets.
    pub digests: Vec<DatasetDigest>,
    /// Sample period (s), the median over datasets.
    pub dt: f64,
    /// Training windows.
    pub training_rows: usize,
    /// Validation windows.
    pub validation_rows: usize,
    /// Windows per recording (all, before the split drops any).
    pub windows: usize,
    shuffle_buffer: usize,
}

impl StreamingData {
    /// Prepares `paths` for streaming with `config` (see the module docs); `with_features`
    /// adds the recorded rod features of every window.
    pub fn prepare(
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
        let options = ReadOptions {
            skip_bad_samples: config.skip_bad_samples,
        };
        let (before, after) =
            Windows::span(config.input_form, config.window_before, config.window_after);
        let mut files = Vec::new();
        let mut digests = Vec::new();
        let mut joint_names: Vec<String> = Vec::new();
        let mut periods = Vec::new();
        let (mut training_rows, mut validation_rows, mut windows) = (0, 0, 0);
        for (k, path) in paths.iter().enumerate() {
            let (times, last) = sample_times(path, options)?;
            same_joints(&mut joint_names, k, path, &last.joint_names)?;
            let period =
                median_period(&times).with_context(|| format!("dataset {}", path.display()))?;
            periods.push(period);
            let centers = gap_free_centers(&times, before, after, period);
            let w = before + after + 1;
            if centers.is_empty() {
                return Err(crate::error::TrainError::Invalid(format!(
                    "dataset {}: {} samples give no window of {w} samples without a gap",
                    path.display(),
                    times.len()
                )));
            }
            let (sha256, block, split_seed) = split_of(path, config, seed, period)?;
            let split = BlockSplit::new(
                centers.last().copied().unwrap_or(0),
                block,
                config.validation_fraction,
                split_seed,
                before + after,
            );
            let (mut tr, mut va) = (0usize, 0usize);
            for &c in &centers {
                match split.role(c) {
                    Some(Role::Train) => tr += 1,
                    Some(Role::Validation) => va += 1,
                    None => {}
                }
            }
            if !(tr > 0 && va > 0) {
                return Err(crate::error::TrainError::Invalid(format!("dataset {}: {} windows give {tr} training and {va} validation rows with {} s blocks; record longer or shorten data.block_seconds",
                path.display(),
                centers.len(),
                config.block_seconds)));
            }
            if with_features && last.objects.is_empty() {
                return Err(crate::error::TrainError::Invalid(format!("dataset {}: the recording has no /object messages, so its windows have no visual features",
                    path.display())));
            }
            training_rows += tr;
            validation_rows += va;
            windows += centers.len();
            digests.push(DatasetDigest {
                path: path.display().to_string(),
                sha256,
            });
            files.push(FilePlan {
                path: path.clone(),
                period,
                split,
                objects: if with_features {
                    last.objects
                } else {
                    Vec::new()
                },
            });
        }
        periods.sort_by(f64::total_cmp);
        let dt = periods[periods.len() / 2];
        let plan = Plan {
            files,
            form: config.input_form,
            before: config.window_before,
            after: config.window_after,
            with_features,
            options,
            joints: joint_names.len(),
            width: match config.input_form {
                InputForm::Potentiometer => config.window_before + config.window_after + 1,
                InputForm::PositionVelocityAcceleration => 3,
            },
            peak_rows: AtomicUsize::new(0),
        };
        let order: Vec<usize> = (0..plan.files.len()).collect();
        let mut builder = NormalisationBuilder::new(
            plan.form,
            plan.joints,
            plan.width,
            before,
            plan.feature_count(),
        );
        for first in [true, false] {
            plan.for_each_window(&order, Role::Train, |row| {
                builder.add(first, row.input, row.target, row.features);
                Ok(())
            })?;
            if first {
                builder.end_first_pass();
            }
        }
        Ok(Self {
            plan: Arc::new(plan),
            joint_names,
            normalisation: builder.finish(),
            digests,
            dt,
            training_rows,
            validation_rows,
            windows,
            shuffle_buffer: config.shuffle_buffer.max(1),
        })
    }

    /// Joints J.
    pub fn joints(&self) -> usize {
        self.plan.joints
    }

    /// Inputs per joint w.
    pub fn width(&self) -> usize {
        self.plan.width
    }

    /// Features per window F (0 without).
    pub fn feature_count(&self) -> usize {
        self.plan.feature_count()
    }

    /// Samples before and after a window's centre (the manifest's window).
    pub fn window(&self) -> (usize, usize) {
        Windows::span(self.plan.form, self.plan.before, self.plan.after)
    }

    /// The most windows a training reader has held at once so far (shuffle buffer plus the
    /// minibatch being filled): the memory bound in rows (validation holds one block).
    pub fn peak_rows(&self) -> usize {
        self.plan.peak_rows.load(Ordering::Relaxed)
    }

    /// The validation windows in file order, `chunk` rows per block, with physical targets.
    pub fn validation_blocks(
        &self,
        chunk: usize,
    ) -> impl Iterator<Item = crate::error::Result<RowBlock>> + use<> {
        self.spawn_reader(Role::Validation, None, chunk.max(1))
    }

    /// Starts a reader thread; `shuffle` is the epoch's seed and the buffer's rows.
    fn spawn_reader(
        &self,
        role: Role,
        shuffle: Option<(u64, usize)>,
        batch: usize,
    ) -> impl Iterator<Item = crate::error::Result<RowBlock>> + use<> {
        let (sender, receiver) = sync_channel(READY_BATCHES);
        let plan = Arc::clone(&self.plan);
        let norm = self.normalisation.clone();
        std::thread::spawn(move || {
            let result = read_blocks(&plan, &norm, role, shuffle, batch, &sender);
            if let Err(e) = result {
                if !matches!(e.root(), crate::error::TrainError::TrainerGone) {
                    let _ = sender.send(Err(e));
                }
            }
        });
        receiver.into_iter()
    }
}

/// The sample times of `path` and its last segment (joint names, `/object` messages).
fn sample_times(path: &Path, options: ReadOptions) -> crate::error::Result<(Vec<u64>, Recording)> {
    let mut times = Vec::new();
    let (_, last) = Recording::stream_segments::<crate::error::TrainError>(
        path,
        options,
        SEGMENT_SAMPLES,
        0,
        |segment, _| {
            if segment.effort.iter().any(|e| e.is_empty()) {
                return Err(crate::error::TrainError::Invalid(format!(
                    "dataset {}: /joint_states messages without efforts (the targets)",
                    path.display()
                )));
            }
            times.extend_from_slice(&segment.time_ns);
            Ok(())
        },
    )
    .with_context(|| format!("dataset {}", path.display()))?;
    Ok((times, last))
}

/// Normalised rows of fixed stride (inputs, targets, features, raw targets).
struct RowArena {
    stride: usize,
    values: Vec<f64>,
}

impl RowArena {
    fn rows(&self) -> usize {
        self.values.len() / self.stride
    }
    fn push(&mut self, row: &[f64]) {
        self.values.extend_from_slice(row);
    }
    /// Removes row `k`, the last row taking its place, and appends it to `out`.
    fn take_into(&mut self, k: usize, out: &mut Vec<f64>) {
        let s = self.stride;
        out.extend_from_slice(&self.values[k * s..(k + 1) * s]);
        let last = self.rows() - 1;
        if k != last {
            self.values.copy_within(last * s..(last + 1) * s, k * s);
        }
        self.values.truncate(last * s);
    }
}

/// The reader thread's work: streams `role`'s windows, normalised, through the shuffle buffer
/// when `shuffle` is given, and sends blocks of `batch` rows.
fn read_blocks(
    plan: &Plan,
    norm: &Normalisation,
    role: Role,
    shuffle: Option<(u64, usize)>,
    batch: usize,
    sender: &SyncSender<crate::error::Result<RowBlock>>,
) -> crate::error::Result<()> {
    let (j, f) = (plan.joints, plan.feature_count());
    let len = j * plan.width;
    let stride = len + 2 * j + f;
    let raw = role == Role::Validation;
    let mut order: Vec<usize> = (0..plan.files.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(shuffle.map_or(0, |(seed, _)| seed));
    if shuffle.is_some() {
        order.shuffle(&mut rng);
    }
    let capacity = shuffle.map_or(0, |(_, rows)| rows);
    let mut buffer = RowArena {
        stride,
        values: Vec::with_capacity(capacity.min(1 << 20) * stride),
    };
    let mut pending: Vec<f64> = Vec::with_capacity(batch * stride);
    let mut row = Vec::with_capacity(stride);
    let send = |pending: &mut Vec<f64>| -> crate::error::Result<()> {
        let block = to_block(pending, plan, raw);
        pending.clear();
        sender
            .send(Ok(block))
            .map_err(|_| crate::error::TrainError::TrainerGone)
    };
    // Validation holds one block of `batch` rows; training readers record their peak.
    let note_peak = |rows: usize| {
        if capacity > 0 {
            plan.peak_rows.fetch_max(rows, Ordering::Relaxed);
        }
    };
    plan.for_each_window(&order, role, |window| {
        row.clear();
        row.extend(
            normalise(window.input, &norm.input_mean, &norm.input_std)
                .iter()
                .map(|&v| f64::from(v)),
        );
        row.extend(
            normalise(window.target, &norm.target_mean, &norm.target_std)
                .iter()
                .map(|&v| f64::from(v)),
        );
        row.extend(window.target);
        row.extend(
            normalise(window.features, &norm.feature_mean, &norm.feature_std)
                .iter()
                .map(|&v| f64::from(v)),
        );
        if capacity == 0 {
            pending.extend_from_slice(&row);
        } else {
            buffer.push(&row);
            note_peak(buffer.rows() + pending.len() / stride);
            if buffer.rows() > capacity {
                let k = rng.random_range(0..buffer.rows());
                buffer.take_into(k, &mut pending);
            }
        }
        note_peak(buffer.rows() + pending.len() / stride);
        if pending.len() / stride == batch {
            send(&mut pending)?;
        }
        Ok(())
    })?;
    while buffer.rows() > 0 {
        let k = rng.random_range(0..buffer.rows());
        buffer.take_into(k, &mut pending);
        if pending.len() / stride == batch {
            send(&mut pending)?;
        }
    }
    if !pending.is_empty() {
        send(&mut pending)?;
    }
    Ok(())
}

/// A block from rows of the reader's stride.
fn to_block(rows: &[f64], plan: &Plan, raw: bool) -> RowBlock {
    let (j, f) = (plan.joints, plan.feature_count());
    let len = j * plan.width;
    let stride = len + 2 * j + f;
    let mut block = RowBlock::empty(j, plan.width, f);
    for row in rows.chunks_exact(stride) {
        block.inputs.extend(row[..len].iter().map(|&v| v as f32));
        block
            .targets
            .extend(row[len..len + j].iter().map(|&v| v as f32));
        if raw {
            block
                .raw_targets
                .extend_from_slice(&row[len + j..len + 2 * j]);
        }
        block
            .features
            .extend(row[len + 2 * j..].iter().map(|&v| v as f32));
    }
    block
}

impl Batches for StreamingData {
    type Batch = RowBlock;
    fn rows(&self) -> usize {
        self.training_rows
    }
    fn epoch(
        &self,
        epoch: usize,
        seed: u64,
        batch: usize,
    ) -> Box<dyn Iterator<Item = crate::error::Result<RowBlock>> + '_> {
        Box::new(self.spawn_reader(
            Role::Train,
            Some((epoch_seed(seed, epoch), self.shuffle_buffer)),
            batch.max(1),
        ))
    }
}
