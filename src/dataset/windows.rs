//! Training windows (seed 5.2.2, Figure 5.6): for each time t, all joints' potentiometer
//! readings over `t − b … t + f` (b = f = 2 by default, the seed's best) map to the measured
//! pressure differences at t. The train/validation split is by contiguous time blocks, with
//! the windows that would overlap a neighbouring block of the other set dropped, so no
//! validation sample shares readings with a training one.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::reader::Recording;
use super::DatasetError;
use crate::robot::{InputForm, ModelWindow, ObjectFeatures};

/// Names of the visual features of a window, in order ([`Windows::object_features`]).
pub const OBJECT_FEATURES: [&str; 2] = ObjectFeatures::NAMES;

/// Input-output pairs of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Windows {
    /// Samples before t.
    pub before: usize,
    /// Samples after t.
    pub after: usize,
    /// Number of joints J.
    pub joints: usize,
    /// Row-major inputs: per window, joint-major `J × (b + f + 1)` readings (V).
    pub inputs: Vec<f64>,
    /// Row-major targets: per window, J pressure differences (V).
    pub targets: Vec<f64>,
    /// Index of the centre sample of each window in the recording.
    pub centers: Vec<usize>,
}

impl Windows {
    /// All windows of `rec` that do not span a gap in its timestamps.
    pub fn from_recording(
        rec: &Recording,
        before: usize,
        after: usize,
    ) -> Result<Self, DatasetError> {
        let period = if rec.position.len() > 1 {
            sample_period(rec)?
        } else {
            f64::INFINITY
        };
        Self::from_recording_with_period(rec, before, after, period)
    }

    /// [`Windows::from_recording`] with the sample period (s) that gaps are judged by given,
    /// for a segment of a longer recording ([`Recording::stream_segments`]) to judge them as
    /// the whole recording does.
    pub fn from_recording_with_period(
        rec: &Recording,
        before: usize,
        after: usize,
        period: f64,
    ) -> Result<Self, DatasetError> {
        let n = rec.position.len();
        let j = rec.joint_names.len();
        let w = before + after + 1;
        if rec.effort.iter().any(|e| e.len() != j) {
            return Err(DatasetError::Invalid {
                at: "windows".into(),
                what:
                    "every /joint_states message needs one effort (pressure difference) per joint"
                        .into(),
            });
        }
        if n < w {
            return Err(DatasetError::Invalid {
                at: "windows".into(),
                what: format!("{n} samples are fewer than one window of {w}"),
            });
        }
        let count = n - w + 1;
        let shape = ModelWindow::new(j, before, after);
        let mut inputs = Vec::with_capacity(count * j * w);
        let mut targets = Vec::with_capacity(count * j);
        let mut centers = Vec::with_capacity(count);
        // A window never spans a gap in the sample times.
        for t in gap_free_centers(
            &rec.time_ns[..n.min(rec.time_ns.len())],
            before,
            after,
            period,
        ) {
            let start = inputs.len();
            inputs.resize(start + shape.len(), 0.0);
            shape.fill(&rec.position[t - before..=t + after], &mut inputs[start..]);
            targets.extend_from_slice(&rec.effort[t]);
            centers.push(t);
        }
        Ok(Self {
            before,
            after,
            joints: j,
            inputs,
            targets,
            centers,
        })
    }

    /// Windows of `rec` in the given input form: potentiometer windows of `before`/`after`, or
    /// per joint `[q, q̇, q̈]` at t, with q̇ from the recorded velocities when every message has
    /// them and central differences of positions otherwise, q̈ by central differences (of the
    /// velocities, or second differences of the positions). The second form uses one sample on
    /// each side whatever `before`/`after` say.
    pub fn from_recording_as(
        rec: &Recording,
        form: InputForm,
        before: usize,
        after: usize,
    ) -> Result<Self, DatasetError> {
        match form {
            InputForm::Potentiometer => Self::from_recording(rec, before, after),
            InputForm::PositionVelocityAcceleration => {
                Self::position_velocity_acceleration(rec, sample_period(rec)?)
            }
        }
    }

    /// [`Windows::from_recording_as`] with the sample period given (see
    /// [`Windows::from_recording_with_period`]).
    pub fn from_recording_as_with_period(
        rec: &Recording,
        form: InputForm,
        before: usize,
        after: usize,
        period: f64,
    ) -> Result<Self, DatasetError> {
        match form {
            InputForm::Potentiometer => {
                Self::from_recording_with_period(rec, before, after, period)
            }
            InputForm::PositionVelocityAcceleration => {
                Self::position_velocity_acceleration(rec, period)
            }
        }
    }

    /// Samples before and after the centre that windows of `form` span.
    pub fn span(form: InputForm, before: usize, after: usize) -> (usize, usize) {
        match form {
            InputForm::Potentiometer => (before, after),
            InputForm::PositionVelocityAcceleration => (1, 1),
        }
    }

    fn position_velocity_acceleration(rec: &Recording, dt: f64) -> Result<Self, DatasetError> {
        let mut w = Self::from_recording_with_period(rec, 1, 1, dt)?;
        let n = rec.position.len();
        let j = w.joints;
        let has_velocity = rec.velocity.len() == n && rec.velocity.iter().all(|v| v.len() == j);
        w.inputs.clear();
        for &t in &w.centers {
            for joint in 0..j {
                let q = |s: usize| rec.position[s][joint];
                let (qd, qdd) = if has_velocity {
                    let v = |s: usize| rec.velocity[s][joint];
                    (v(t), (v(t + 1) - v(t - 1)) / (2.0 * dt))
                } else {
                    (
                        (q(t + 1) - q(t - 1)) / (2.0 * dt),
                        (q(t + 1) - 2.0 * q(t) + q(t - 1)) / (dt * dt),
                    )
                };
                w.inputs.extend_from_slice(&[q(t), qd, qdd]);
            }
        }
        Ok(w)
    }

    /// Per window the visual features of [`OBJECT_FEATURES`] (rod length and radius, m) of the
    /// object presented at its time: the camera's measurement (an `/object` message with
    /// `measured` set) when the recording has one, else the latest `/object` message at or
    /// before the centre sample, or the first one for windows before any. Row-major, 2 per
    /// window.
    pub fn object_features(&self, rec: &Recording) -> Result<Vec<f64>, DatasetError> {
        if rec.objects.is_empty() {
            return Err(DatasetError::Invalid {
                at: "/object".into(),
                what: "the recording has no /object messages, so its windows have no visual \
                       features"
                    .into(),
            });
        }
        let mut out = Vec::with_capacity(self.len() * ObjectFeatures::COUNT);
        // A camera measurement of the session's object stands for the whole session, as the
        // seed measures each rod before its trials (Table 5.3).
        if let Some((_, o)) = rec.objects.iter().find(|(_, o)| o.measured) {
            for _ in &self.centers {
                out.extend_from_slice(&object_features(o).values());
            }
            return Ok(out);
        }
        let mut k = 0;
        for &c in &self.centers {
            let t = rec.time_ns[c];
            while k + 1 < rec.objects.len() && rec.objects[k + 1].0 <= t {
                k += 1;
            }
            let o = &rec.objects[k].1;
            out.extend_from_slice(&object_features(o).values());
        }
        Ok(out)
    }

    /// Inputs per window (J × width).
    pub fn input_len(&self) -> usize {
        self.inputs.len() / self.len().max(1)
    }

    /// Number of windows.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }

    /// Inputs per joint: b + f + 1 readings, or 3 for position/velocity/acceleration windows.
    pub fn width(&self) -> usize {
        self.input_len() / self.joints.max(1)
    }

    /// Splits window indices into (train, validation) by contiguous blocks of `block_len`
    /// samples; `validation_fraction` of the blocks (chosen with `seed`) validate. Windows
    /// within `b + f` samples of a block of the other set are dropped.
    pub fn block_split(
        &self,
        block_len: usize,
        validation_fraction: f64,
        seed: u64,
    ) -> (Vec<usize>, Vec<usize>) {
        let last = self.centers.last().copied().unwrap_or(0);
        let split = BlockSplit::new(
            last,
            block_len,
            validation_fraction,
            seed,
            self.before + self.after,
        );
        let (mut train, mut val) = (Vec::new(), Vec::new());
        for (i, &c) in self.centers.iter().enumerate() {
            match split.role(c) {
                Some(Role::Train) => train.push(i),
                Some(Role::Validation) => val.push(i),
                None => {}
            }
        }
        (train, val)
    }
}

/// Which set a window belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A training window.
    Train,
    /// A validation window.
    Validation,
}

/// The time-block split of [`Windows::block_split`], as a rule on a window's centre sample,
/// so windows streamed one segment at a time ([`Recording::stream_segments`]) get the roles
/// they would get in the whole recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockSplit {
    block_len: usize,
    guard: usize,
    is_validation: Vec<bool>,
}

impl BlockSplit {
    /// The split of windows whose last centre is `last_center`: blocks of `block_len`
    /// samples, `validation_fraction` of them (chosen with `seed`) validating, and windows
    /// within `guard` samples (b + f) of a block of the other set dropped.
    pub fn new(
        last_center: usize,
        block_len: usize,
        validation_fraction: f64,
        seed: u64,
        guard: usize,
    ) -> Self {
        let block_len = block_len.max(1);
        let blocks = last_center / block_len + 1;
        let mut order: Vec<usize> = (0..blocks).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        let n_val = ((blocks as f64 * validation_fraction).round() as usize).min(blocks);
        let mut is_validation = vec![false; blocks];
        for &b in order.iter().take(n_val) {
            is_validation[b] = true;
        }
        Self {
            block_len,
            guard,
            is_validation,
        }
    }

    /// The role of the window centred on sample `center`, or `None` when it is dropped (or
    /// lies past the last centre the split was made for).
    pub fn role(&self, center: usize) -> Option<Role> {
        let blocks = self.is_validation.len();
        let b = center / self.block_len;
        let here = *self.is_validation.get(b)?;
        let lo = center.saturating_sub(self.guard) / self.block_len;
        let hi = (center + self.guard) / self.block_len;
        let pure = (lo..=hi.min(blocks - 1)).all(|k| self.is_validation[k] == here);
        match (pure, here) {
            (false, _) => None,
            (true, true) => Some(Role::Validation),
            (true, false) => Some(Role::Train),
        }
    }
}

/// The centres t of the windows `t − before … t + after` of samples taken at `time_ns` that
/// span no gap (a step over 1.5 sample periods of `period` s, where a reader skipped messages).
pub fn gap_free_centers(time_ns: &[u64], before: usize, after: usize, period: f64) -> Vec<usize> {
    let n = time_ns.len();
    if n < before + after + 1 {
        return Vec::new();
    }
    let period_ns = period * 1e9;
    // gaps[i] counts the gaps among the first i steps.
    let mut gaps = vec![0usize; n];
    for i in 1..n {
        let gap = time_ns[i].saturating_sub(time_ns[i - 1]) as f64 > 1.5 * period_ns;
        gaps[i] = gaps[i - 1] + usize::from(gap);
    }
    (before..n - after)
        .filter(|&t| gaps[t + after] == gaps[t - before])
        .collect()
}

/// The median sample period of `/joint_states` (s).
pub fn sample_period(rec: &Recording) -> Result<f64, DatasetError> {
    median_period(&rec.time_ns)
}

/// The median step (s) of sample times `time_ns` (ns).
pub fn median_period(time_ns: &[u64]) -> Result<f64, DatasetError> {
    let mut steps: Vec<u64> = time_ns.windows(2).map(|p| p[1] - p[0]).collect();
    if steps.is_empty() {
        return Err(DatasetError::Invalid {
            at: "/joint_states".into(),
            what: "fewer than two messages: no sample period".into(),
        });
    }
    steps.sort_unstable();
    Ok(steps[steps.len() / 2] as f64 * 1e-9)
}

/// The visual features of an `/object` message.
fn object_features(o: &super::messages::ObjectInfo) -> ObjectFeatures {
    ObjectFeatures {
        length_m: o.length_m,
        radius_m: o.radius_m,
    }
}
