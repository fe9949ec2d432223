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
    /// All windows of `rec`.
    pub fn from_recording(
        rec: &Recording,
        before: usize,
        after: usize,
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
        let mut inputs = Vec::with_capacity(count * j * w);
        let mut targets = Vec::with_capacity(count * j);
        let mut centers = Vec::with_capacity(count);
        for t in before..n - after {
            for joint in 0..j {
                for s in t - before..=t + after {
                    inputs.push(rec.position[s][joint]);
                }
            }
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

    /// Number of windows.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }

    /// Window width b + f + 1.
    pub fn width(&self) -> usize {
        self.before + self.after + 1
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
        let block_len = block_len.max(1);
        let last = self.centers.last().copied().unwrap_or(0);
        let blocks = last / block_len + 1;
        let mut order: Vec<usize> = (0..blocks).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        let n_val = ((blocks as f64 * validation_fraction).round() as usize).min(blocks);
        let mut is_val = vec![false; blocks];
        for &b in order.iter().take(n_val) {
            is_val[b] = true;
        }
        let guard = self.before + self.after;
        let (mut train, mut val) = (Vec::new(), Vec::new());
        for (i, &c) in self.centers.iter().enumerate() {
            let b = c / block_len;
            let lo = c.saturating_sub(guard) / block_len;
            let hi = (c + guard) / block_len;
            let pure = (lo..=hi.min(blocks - 1)).all(|k| is_val[k] == is_val[b]);
            if !pure {
                continue;
            }
            if is_val[b] {
                val.push(i);
            } else {
                train.push(i);
            }
        }
        (train, val)
    }
}
