//! perceive-eval: the learned inverse models of seed chapter 5 at control time, on candle.
//!
//! A checkpoint written by `perceive-train` is read and checked by
//! [`perceive::checkpoint::CheckpointFile`], the network is rebuilt from its manifest and run
//! forward on candle-core tensors: the expert of Figure 5.6 ([`CandleExpert`]) and the vision
//! gating mixture of Figure 5.7 ([`CandleGating`]). Inputs and outputs are in physical units
//! (potentiometer volts in, pressure-difference volts out); the manifest's normalisation is
//! applied inside. For a controller process set `RAYON_NUM_THREADS=1`: single-sample calls are
//! fastest on one thread.

pub mod controller;
pub mod protocol;
pub mod replicate;
pub mod report;
pub mod stats;
pub mod suite;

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
            z = z.apply_op1_no_bwd(&TanhExp)?;
        }
    }
    Ok(z)
}

/// The F32 values of a contiguous CPU tensor (the custom ops' input).
fn contiguous_f32<'a>(
    storage: &'a candle_core::CpuStorage,
    layout: &candle_core::Layout,
    op: &str,
) -> candle_core::Result<&'a [f32]> {
    let candle_core::CpuStorage::F32(data) = storage else {
        candle_core::bail!("{op} takes F32 inputs");
    };
    let Some((start, end)) = layout.contiguous_offsets() else {
        candle_core::bail!("{op} takes a contiguous input");
    };
    Ok(&data[start..end])
}

/// Elementwise [`tanh_exp`] as a candle CPU op (candle's `tanh` calls libm's `tanhf`).
struct TanhExp;

impl candle_core::CustomOp1 for TanhExp {
    fn name(&self) -> &'static str {
        "perceive-tanh-exp"
    }

    fn cpu_fwd(
        &self,
        storage: &candle_core::CpuStorage,
        layout: &candle_core::Layout,
    ) -> candle_core::Result<(candle_core::CpuStorage, candle_core::Shape)> {
        let out = contiguous_f32(storage, layout, self.name())?
            .iter()
            .map(|v| tanh_exp(*v))
            .collect();
        Ok((candle_core::CpuStorage::F32(out), layout.shape().clone()))
    }
}

/// `tanh(x) = 1 − 2 / (e^{2x} + 1)`: one `expf` (libm's `tanhf` goes through `expm1f` and
/// took a quarter of an inference call in a profile); exact to rounding, ±1 in the limits.
#[inline]
fn tanh_exp(x: f32) -> f32 {
    1.0 - 2.0 / ((2.0 * x).exp() + 1.0)
}

/// The J branches of Figure 5.6 as one fused candle CPU op: a `[B, J·w]` row of normalised
/// windows (joint-major) → `[B, J·h_last]`, each joint's window through its own
/// `w → h1 → h2` tanh layers, written where the trunk reads its concatenation. The J products
/// are tiny (w·h1 + h1·h2 = 100 multiply-adds for the seed's sizes), so a loop beats J
/// matrix-product calls (32 µs → the figure in `make bench` for one J = 38 window).
#[derive(Debug, Clone)]
struct BranchStage {
    joints: usize,
    /// `[w, h1, h2, …]`.
    sizes: Vec<usize>,
    /// Per layer `[J, d_in, d_out]` row-major.
    weights: Vec<Vec<f32>>,
    /// Per layer `[J, d_out]`.
    biases: Vec<Vec<f32>>,
}

impl candle_core::CustomOp1 for BranchStage {
    fn name(&self) -> &'static str {
        "perceive-branch-stage"
    }

    fn cpu_fwd(
        &self,
        storage: &candle_core::CpuStorage,
        layout: &candle_core::Layout,
    ) -> candle_core::Result<(candle_core::CpuStorage, candle_core::Shape)> {
        let x = contiguous_f32(storage, layout, self.name())?;
        let (j, w) = (self.joints, self.sizes[0]);
        let last = *self.sizes.last().unwrap_or(&w);
        let rows = x.len() / (j * w);
        let widest = self.sizes.iter().copied().max().unwrap_or(w);
        let mut out = vec![0.0f32; rows * j * last];
        let (mut a, mut b) = (vec![0.0f32; widest], vec![0.0f32; widest]);
        for r in 0..rows {
            for jj in 0..j {
                let base = (r * j + jj) * w;
                a[..w].copy_from_slice(&x[base..base + w]);
                for (k, pair) in self.sizes.windows(2).enumerate() {
                    let (d_in, d_out) = (pair[0], pair[1]);
                    let wk = &self.weights[k][jj * d_in * d_out..(jj + 1) * d_in * d_out];
                    let bk = &self.biases[k][jj * d_out..(jj + 1) * d_out];
                    b[..d_out].copy_from_slice(bk);
                    for i in 0..d_in {
                        let xi = a[i];
                        let row = &wk[i * d_out..(i + 1) * d_out];
                        for (acc, wv) in b[..d_out].iter_mut().zip(row) {
                            *acc += xi * wv;
                        }
                    }
                    for (dst, v) in a[..d_out].iter_mut().zip(&b[..d_out]) {
                        *dst = tanh_exp(*v);
                    }
                }
                out[(r * j + jj) * last..(r * j + jj + 1) * last].copy_from_slice(&a[..last]);
            }
        }
        Ok((
            candle_core::CpuStorage::F32(out),
            candle_core::Shape::from((rows, j * last)),
        ))
    }
}

/// An inverse-dynamics expert on candle.
pub struct CandleExpert {
    /// The checkpoint's manifest.
    pub manifest: Manifest,
    arch: ExpertArchitecture,
    branch: BranchStage,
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
        let branch = BranchStage {
            joints: arch.joints,
            sizes: std::iter::once(arch.width)
                .chain(arch.branch.iter().copied())
                .collect(),
            weights: (0..arch.branch.len())
                .map(|k| file.tensors[&format!("branch.{k}.weight")].values.clone())
                .collect(),
            biases: (0..arch.branch.len())
                .map(|k| file.tensors[&format!("branch.{k}.bias")].values.clone())
                .collect(),
        };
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
        let x: Vec<f32> = inputs
            .iter()
            .enumerate()
            .map(|(i, v)| (*v as f32 - self.input_mean[i % len]) * self.input_scale[i % len])
            .collect();
        let mut z =
            Tensor::from_vec(x, (rows, len), &self.device)?.apply_op1_no_bwd(&self.branch)?;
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
        let out: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| *v as f64 * n.target_std[i % j] + n.target_mean[i % j])
            .collect();
        // weights that are finite can still overflow f32 on the way through the layers
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(EvalError::Input {
                what: format!(
                    "the network's output {i} is not finite ({}): its weights overflow on these \
                     readings",
                    out[i]
                ),
            });
        }
        Ok(out)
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
        let dir: PathBuf = perceive::checkpoint::run_directory(path);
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
