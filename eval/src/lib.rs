//! perceive-eval: the learned inverse models of seed chapter 5 at control time, on candle.
//!
//! A checkpoint written by `perceive-train` is read and checked by
//! [`perceive::checkpoint::CheckpointFile`], the network is rebuilt from its manifest and run
//! forward on candle-core tensors: the expert of Figure 5.6 ([`CandleExpert`]) and the vision
//! gating mixture of Figure 5.7 ([`CandleGating`]). Inputs and outputs are in physical units
//! (potentiometer volts in, pressure-difference volts out); the manifest's normalisation is
//! applied inside. For a controller process set `RAYON_NUM_THREADS=1`: single-sample calls are
//! fastest on one thread.

use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use perceive::checkpoint::{
    Architecture, CheckpointError, CheckpointFile, ExpertArchitecture, GateOutput, Manifest,
};

/// Errors of loading and running learned models.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The checkpoint is unreadable or inconsistent.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A candle operation failed.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
    /// The input does not fit the network.
    #[error("{what}")]
    Input {
        /// What is wrong.
        what: String,
    },
}

struct Layer {
    weight: Tensor,
    bias: Tensor,
}

fn tensor(file: &CheckpointFile, name: &str, device: &Device) -> Result<Tensor, EvalError> {
    let t = &file.tensors[name];
    Ok(Tensor::from_slice(&t.values, t.shape.as_slice(), device)?)
}

fn linear_stack(
    file: &CheckpointFile,
    prefix: &str,
    layers: usize,
    device: &Device,
) -> Result<Vec<Layer>, EvalError> {
    (0..layers)
        .map(|k| {
            Ok(Layer {
                weight: tensor(file, &format!("{prefix}.{k}.weight"), device)?,
                bias: tensor(file, &format!("{prefix}.{k}.bias"), device)?,
            })
        })
        .collect()
}

/// Runs `z` through `layers` with tanh between (not after the last).
fn forward_stack(mut z: Tensor, layers: &[Layer]) -> Result<Tensor, EvalError> {
    let last = layers.len() - 1;
    for (k, l) in layers.iter().enumerate() {
        z = z.matmul(&l.weight)?.broadcast_add(&l.bias)?;
        if k < last {
            z = z.tanh()?;
        }
    }
    Ok(z)
}

/// An inverse-dynamics expert on candle.
pub struct CandleExpert {
    /// The checkpoint's manifest.
    pub manifest: Manifest,
    arch: ExpertArchitecture,
    branch: Vec<Layer>,
    trunk: Vec<Layer>,
    input_mean: Vec<f32>,
    input_scale: Vec<f32>,
    feature_mean: Vec<f32>,
    feature_scale: Vec<f32>,
    device: Device,
}

fn f32s(v: &[f64]) -> Vec<f32> {
    v.iter().map(|x| *x as f32).collect()
}

fn reciprocal(v: &[f64]) -> Vec<f32> {
    v.iter().map(|x| (1.0 / x) as f32).collect()
}

impl CandleExpert {
    /// Loads an expert checkpoint (a run directory or its `model.safetensors`) on the CPU.
    pub fn load(path: &Path) -> Result<Self, EvalError> {
        Self::from_file(CheckpointFile::open(path)?, path)
    }

    /// Builds the network from a checked file.
    pub fn from_file(file: CheckpointFile, path: &Path) -> Result<Self, EvalError> {
        let device = Device::Cpu;
        let Architecture::Expert(arch) = file.manifest.architecture.clone() else {
            return Err(CheckpointError::Mismatch {
                path: path.display().to_string(),
                what: "a gating checkpoint, not an expert".into(),
            }
            .into());
        };
        let branch = (0..arch.branch.len())
            .map(|k| {
                let weight = tensor(&file, &format!("branch.{k}.weight"), &device)?;
                // [J, h] → [J, 1, h] to broadcast over the batch.
                let bias = tensor(&file, &format!("branch.{k}.bias"), &device)?.unsqueeze(1)?;
                Ok(Layer { weight, bias })
            })
            .collect::<Result<Vec<_>, EvalError>>()?;
        let trunk = linear_stack(&file, "trunk", arch.trunk_sizes().len() - 1, &device)?;
        let n = &file.manifest.normalisation;
        Ok(Self {
            input_mean: f32s(&n.input_mean),
            input_scale: reciprocal(&n.input_std),
            feature_mean: f32s(&n.feature_mean),
            feature_scale: reciprocal(&n.feature_std),
            manifest: file.manifest,
            arch,
            branch,
            trunk,
            device,
        })
    }

    /// Joints J.
    pub fn joints(&self) -> usize {
        self.arch.joints
    }

    /// Inputs per window (J × w).
    pub fn input_len(&self) -> usize {
        self.arch.joints * self.arch.width
    }

    /// Visual features F.
    pub fn features(&self) -> usize {
        self.arch.features
    }

    /// Predicted pressure differences (V, rows × J) for `rows` windows (row-major, joint-major
    /// J × w readings each) and their features (rows × F; empty for a plain expert).
    pub fn predict_batch(&self, inputs: &[f64], features: &[f64]) -> Result<Vec<f64>, EvalError> {
        let (j, w, f) = (self.arch.joints, self.arch.width, self.arch.features);
        let len = j * w;
        if inputs.is_empty() || !inputs.len().is_multiple_of(len) {
            return Err(EvalError::Input {
                what: format!(
                    "{} input values are not a whole number of windows of {j} joints × {w}",
                    inputs.len()
                ),
            });
        }
        let rows = inputs.len() / len;
        if features.len() != rows * f {
            return Err(EvalError::Input {
                what: format!(
                    "{} feature values for {rows} windows of {f} features",
                    features.len()
                ),
            });
        }
        if let Some(i) = inputs.iter().chain(features).position(|v| !v.is_finite()) {
            return Err(EvalError::Input {
                what: format!("input value {i} is not finite"),
            });
        }
        // Normalise and lay out as [J, B, w] for the batched branch product.
        let mut x = vec![0.0f32; rows * len];
        for r in 0..rows {
            for jj in 0..j {
                for s in 0..w {
                    let i = jj * w + s;
                    x[(jj * rows + r) * w + s] =
                        (inputs[r * len + i] as f32 - self.input_mean[i]) * self.input_scale[i];
                }
            }
        }
        let mut h = Tensor::from_vec(x, (j, rows, w), &self.device)?;
        for l in &self.branch {
            h = h.matmul(&l.weight)?.broadcast_add(&l.bias)?.tanh()?;
        }
        let last = h.dim(2)?;
        let mut z = h.transpose(0, 1)?.contiguous()?.reshape((rows, j * last))?;
        if f > 0 {
            let fv: Vec<f32> = features
                .iter()
                .enumerate()
                .map(|(i, v)| (*v as f32 - self.feature_mean[i % f]) * self.feature_scale[i % f])
                .collect();
            z = Tensor::cat(&[z, Tensor::from_vec(fv, (rows, f), &self.device)?], 1)?;
        }
        let y = forward_stack(z, &self.trunk)?.to_dtype(DType::F32)?;
        let y: Vec<f32> = y.flatten_all()?.to_vec1()?;
        let n = &self.manifest.normalisation;
        Ok(y.iter()
            .enumerate()
            .map(|(i, v)| *v as f64 * n.target_std[i % j] + n.target_mean[i % j])
            .collect())
    }

    /// One window (J × w readings) → J pressure differences (V).
    pub fn predict(&self, window: &[f64], features: &[f64]) -> Result<Vec<f64>, EvalError> {
        if window.len() != self.input_len() {
            return Err(EvalError::Input {
                what: format!(
                    "a window of {} values, the network takes {} ({} joints × {})",
                    window.len(),
                    self.input_len(),
                    self.arch.joints,
                    self.arch.width
                ),
            });
        }
        self.predict_batch(window, features)
    }
}

/// The vision gating network with its frozen experts (Figure 5.7): `p = Σ_e w_e(features) p_e`.
pub struct CandleGating {
    /// The gating checkpoint's manifest.
    pub manifest: Manifest,
    gate: Vec<Layer>,
    output: GateOutput,
    /// The experts, in the manifest's order.
    pub experts: Vec<CandleExpert>,
    feature_mean: Vec<f32>,
    feature_scale: Vec<f32>,
    device: Device,
}

impl CandleGating {
    /// Loads a gating checkpoint and its experts (directories relative to the gating run's
    /// directory, checked against the recorded digests).
    pub fn load(path: &Path) -> Result<Self, EvalError> {
        let file = CheckpointFile::open(path)?;
        let dir: PathBuf = if path.is_dir() {
            path.to_path_buf()
        } else {
            path.parent().map(Path::to_path_buf).unwrap_or_default()
        };
        let Architecture::Gating(arch) = file.manifest.architecture.clone() else {
            return Err(CheckpointError::Mismatch {
                path: path.display().to_string(),
                what: "an expert checkpoint, not a gating network".into(),
            }
            .into());
        };
        let mut experts = Vec::new();
        for e in &file.manifest.experts {
            let p = dir.join(&e.dir);
            let ef = CheckpointFile::open(&p)?;
            if ef.sha256 != e.sha256 {
                return Err(CheckpointError::Mismatch {
                    path: path.display().to_string(),
                    what: format!(
                        "expert {} has changed since the gate was trained (sha256 {} != {})",
                        p.display(),
                        ef.sha256,
                        e.sha256
                    ),
                }
                .into());
            }
            ef.check_joints(&p, &file.manifest.joint_names)?;
            experts.push(CandleExpert::from_file(ef, &p)?);
        }
        let device = Device::Cpu;
        let gate = linear_stack(&file, "gate", arch.sizes().len() - 1, &device)?;
        let n = &file.manifest.normalisation;
        Ok(Self {
            feature_mean: f32s(&n.feature_mean),
            feature_scale: reciprocal(&n.feature_std),
            output: arch.output,
            manifest: file.manifest,
            gate,
            experts,
            device,
        })
    }

    /// Mixture weights for one set of features.
    pub fn weights(&self, features: &[f64]) -> Result<Vec<f64>, EvalError> {
        let f = self.feature_mean.len();
        if features.len() != f || features.iter().any(|v| !v.is_finite()) {
            return Err(EvalError::Input {
                what: format!(
                    "the gate takes {f} finite features {:?}, got {features:?}",
                    self.manifest.feature_names
                ),
            });
        }
        let x: Vec<f32> = features
            .iter()
            .enumerate()
            .map(|(i, v)| (*v as f32 - self.feature_mean[i]) * self.feature_scale[i])
            .collect();
        let mut z = forward_stack(Tensor::from_vec(x, (1, f), &self.device)?, &self.gate)?;
        if self.output == GateOutput::Softmax {
            let e = z.broadcast_sub(&z.max_keepdim(1)?)?.exp()?;
            z = e.broadcast_div(&e.sum_keepdim(1)?)?;
        }
        let w: Vec<f32> = z.flatten_all()?.to_vec1()?;
        Ok(w.iter().map(|v| *v as f64).collect())
    }

    /// The mixture's pressure differences for one window and its features.
    pub fn predict(&self, window: &[f64], features: &[f64]) -> Result<Vec<f64>, EvalError> {
        let w = self.weights(features)?;
        let mut out = vec![0.0; self.manifest.joint_names.len()];
        for (e, we) in self.experts.iter().zip(&w) {
            let p = e.predict(window, &[])?;
            for (o, v) in out.iter_mut().zip(p) {
                *o += we * v;
            }
        }
        Ok(out)
    }
}
