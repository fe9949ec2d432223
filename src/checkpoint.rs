//! Checkpoint contract shared by training (burn, `train/`) and inference (candle, `eval/`):
//! a `model.safetensors` file whose `__metadata__` holds a JSON [`Manifest`] under
//! [`MANIFEST_KEY`] (DESIGN.md, "Checkpoints").
//!
//! The manifest says what network the tensors belong to (an inverse-dynamics expert of seed
//! Figure 5.6 / Table 5.2, the same with visual features as extra inputs, or the gating network
//! of Figure 5.7), how inputs and outputs are normalised, which joints and datasets it was
//! trained on, and its metrics. [`CheckpointFile::open`] checks every tensor the architecture
//! implies (name, shape, dtype, finite values) so that a bad file is refused with the name of the
//! tensor at fault before any framework touches it.
//!
//! Tensor names mirror the burn module fields; `Linear` weights are `[d_in, d_out]` (`y = x·W + b`):
//! - expert: `branch.0.weight [J, w, h1]`, `branch.0.bias [J, h1]`, `branch.1.weight [J, h1, h2]`,
//!   `branch.1.bias [J, h2]`, then `trunk.k.weight`, `trunk.k.bias` for `J·h2 (+ F) → … → J`;
//! - gating: `gate.k.weight`, `gate.k.bias` for `F → … → E`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::io::InvalidValue;

/// Key of the JSON manifest in the safetensors `__metadata__`.
pub const MANIFEST_KEY: &str = "perceive_manifest";
/// The manifest format this build writes and reads.
pub const FORMAT: &str = "perceive-checkpoint/1";
/// File name of the weights inside a run directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";

/// Errors of checkpoint reading and checking; each names the file and, where one is at fault, the
/// tensor.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckpointError {
    /// The file could not be read.
    #[error("reading checkpoint {path}: {source}")]
    Io {
        /// File.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
    /// Not a safetensors file, or a truncated or corrupted one.
    #[error("checkpoint {path} is not a readable safetensors file: {what}")]
    Format {
        /// File.
        path: String,
        /// What the parser said.
        what: String,
    },
    /// The manifest is missing or does not parse.
    #[error("checkpoint {path}: manifest: {what}")]
    Manifest {
        /// File.
        path: String,
        /// What is wrong.
        what: String,
    },
    /// A tensor the architecture needs is absent.
    #[error("checkpoint {path}: tensor {tensor:?} is missing (the {kind} architecture needs it)")]
    MissingTensor {
        /// File.
        path: String,
        /// Tensor name.
        tensor: String,
        /// Model kind.
        kind: String,
    },
    /// A tensor the architecture does not have.
    #[error("checkpoint {path}: tensor {tensor:?} is not part of the {kind} architecture")]
    UnexpectedTensor {
        /// File.
        path: String,
        /// Tensor name.
        tensor: String,
        /// Model kind.
        kind: String,
    },
    /// A tensor has the wrong shape.
    #[error("checkpoint {path}: tensor {tensor:?} has shape {found:?}, the manifest's architecture needs {expected:?}")]
    Shape {
        /// File.
        path: String,
        /// Tensor name.
        tensor: String,
        /// Expected shape.
        expected: Vec<usize>,
        /// Stored shape.
        found: Vec<usize>,
    },
    /// A tensor is not F32.
    #[error("checkpoint {path}: tensor {tensor:?} has dtype {found}, expected F32")]
    Dtype {
        /// File.
        path: String,
        /// Tensor name.
        tensor: String,
        /// Stored dtype.
        found: String,
    },
    /// A tensor holds NaN or infinity.
    #[error("checkpoint {path}: tensor {tensor:?} holds a non-finite value at flat index {index}")]
    NonFinite {
        /// File.
        path: String,
        /// Tensor name.
        tensor: String,
        /// Flat index of the first bad value.
        index: usize,
    },
    /// The checkpoint does not fit what it is used with (joint names, counts, experts).
    #[error("checkpoint {path}: {what}")]
    Mismatch {
        /// File.
        path: String,
        /// What differs.
        what: String,
    },
}

/// What the network is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Inverse-dynamics expert (Figure 5.6).
    Expert,
    /// Expert with visual features as extra trunk inputs (baseline to the gating network).
    ExpertWithFeatures,
    /// Vision gating network over frozen experts (Figure 5.7).
    Gating,
}

impl ModelKind {
    /// Name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Expert => "expert",
            Self::ExpertWithFeatures => "expert_with_features",
            Self::Gating => "gating",
        }
    }
}

pub use crate::robot::InputForm;

/// The gate's output layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GateOutput {
    /// Softmax: a convex mixture of the experts.
    #[default]
    Softmax,
    /// Linear weights: can extrapolate past the heaviest expert.
    Linear,
}

/// Sizes of an expert network (Table 5.2 with J = 38, w = 5: 5-10-5 per joint, 190-240-70-38).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertArchitecture {
    /// Joints J (branches and outputs).
    pub joints: usize,
    /// Inputs per joint w (b + f + 1 readings, or 3 for position/velocity/acceleration).
    pub width: usize,
    /// Branch layer widths after the input, e.g. `[10, 5]`; tanh after each.
    pub branch: Vec<usize>,
    /// Trunk hidden widths, e.g. `[240, 70]`; tanh after each, linear output of J.
    pub trunk: Vec<usize>,
    /// Visual features appended to the trunk input (0 for a plain expert).
    #[serde(default)]
    pub features: usize,
}

impl ExpertArchitecture {
    /// The seed's network for `joints` joints and `width` inputs per joint.
    pub fn seed(joints: usize, width: usize) -> Self {
        Self {
            joints,
            width,
            branch: vec![10, 5],
            trunk: vec![240, 70],
            features: 0,
        }
    }

    /// Width of the trunk's input: J × last branch width + features.
    pub fn trunk_input(&self) -> usize {
        self.joints * self.branch.last().copied().unwrap_or(self.width) + self.features
    }

    /// Layer sizes of the trunk from input to output.
    pub fn trunk_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![self.trunk_input()];
        sizes.extend(&self.trunk);
        sizes.push(self.joints);
        sizes
    }

    /// Every tensor (name, shape) of this architecture.
    pub fn tensors(&self) -> Vec<(String, Vec<usize>)> {
        let mut out = Vec::new();
        let mut d_in = self.width;
        for (k, &h) in self.branch.iter().enumerate() {
            out.push((format!("branch.{k}.weight"), vec![self.joints, d_in, h]));
            out.push((format!("branch.{k}.bias"), vec![self.joints, h]));
            d_in = h;
        }
        out.extend(linear_stack("trunk", &self.trunk_sizes()));
        out
    }

    /// Checks the sizes are usable.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if self.joints == 0 || self.width == 0 {
            return Err(InvalidValue::from(format!(
                "joints ({}) and width ({}) must be positive",
                self.joints, self.width
            )));
        }
        if self.branch.contains(&0) || self.trunk.contains(&0) {
            return Err(InvalidValue::from(
                "layer widths must be positive".to_string(),
            ));
        }
        Ok(())
    }
}

/// Sizes of the gating network (Figure 5.7).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GatingArchitecture {
    /// Visual features F (rod length, radius).
    pub features: usize,
    /// Hidden widths; tanh after each.
    pub hidden: Vec<usize>,
    /// Experts E.
    pub experts: usize,
    /// Output layer.
    pub output: GateOutput,
}

impl GatingArchitecture {
    /// Layer sizes from input to output.
    pub fn sizes(&self) -> Vec<usize> {
        let mut sizes = vec![self.features];
        sizes.extend(&self.hidden);
        sizes.push(self.experts);
        sizes
    }

    /// Every tensor (name, shape).
    pub fn tensors(&self) -> Vec<(String, Vec<usize>)> {
        linear_stack("gate", &self.sizes())
    }
}

fn linear_stack(prefix: &str, sizes: &[usize]) -> Vec<(String, Vec<usize>)> {
    let mut out = Vec::new();
    for (k, pair) in sizes.windows(2).enumerate() {
        out.push((format!("{prefix}.{k}.weight"), vec![pair[0], pair[1]]));
        out.push((format!("{prefix}.{k}.bias"), vec![pair[1]]));
    }
    out
}

/// The architecture of a checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Architecture {
    /// An expert (with or without features).
    Expert(ExpertArchitecture),
    /// A gating network.
    Gating(GatingArchitecture),
}

/// Affine normalisation `(x − mean) / std` of inputs, targets and features.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// Per input element (J × w, joint-major).
    pub input_mean: Vec<f64>,
    /// Per input element.
    pub input_std: Vec<f64>,
    /// Per output joint.
    pub target_mean: Vec<f64>,
    /// Per output joint.
    pub target_std: Vec<f64>,
    /// Per visual feature (empty without features).
    #[serde(default)]
    pub feature_mean: Vec<f64>,
    /// Per visual feature.
    #[serde(default)]
    pub feature_std: Vec<f64>,
}

/// A dataset a checkpoint was trained on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetDigest {
    /// Path as given.
    pub path: String,
    /// SHA-256 of the file (hex).
    pub sha256: String,
}

/// An expert a gating checkpoint mixes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertRef {
    /// Run directory, relative to the gating run directory or absolute.
    pub dir: String,
    /// SHA-256 of its `model.safetensors` (hex).
    pub sha256: String,
}

/// The JSON manifest in a checkpoint's metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// What the network is.
    pub kind: ModelKind,
    /// Sizes.
    pub architecture: Architecture,
    /// Per-joint input form.
    pub input_form: InputForm,
    /// Samples before t in a window.
    pub window_before: usize,
    /// Samples after t in a window.
    pub window_after: usize,
    /// Joint names, in input and output order.
    pub joint_names: Vec<String>,
    /// Names of the visual features, in order (empty for a plain expert).
    #[serde(default)]
    pub feature_names: Vec<String>,
    /// Normalisation.
    pub normalisation: Normalisation,
    /// Training data.
    pub datasets: Vec<DatasetDigest>,
    /// Mixed experts (gating only).
    #[serde(default)]
    pub experts: Vec<ExpertRef>,
    /// Source revision of the software that trained it.
    pub git_revision: String,
    /// Crate version of the software that trained it.
    pub software_version: String,
    /// Training seed.
    pub seed: u64,
    /// Epochs trained.
    pub epochs: usize,
    /// Validation metrics (name → value).
    pub metrics: BTreeMap<String, f64>,
}

impl Manifest {
    /// Every tensor (name, shape) the architecture implies.
    pub fn tensors(&self) -> Vec<(String, Vec<usize>)> {
        match &self.architecture {
            Architecture::Expert(a) => a.tensors(),
            Architecture::Gating(a) => a.tensors(),
        }
    }

    /// The expert architecture, or an error for a gating checkpoint.
    pub fn expert(&self) -> Option<&ExpertArchitecture> {
        match &self.architecture {
            Architecture::Expert(a) => Some(a),
            Architecture::Gating(_) => None,
        }
    }

    /// Checks the manifest's own consistency (sizes of the normalisation, names, kind).
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if self.format != FORMAT {
            return Err(InvalidValue::from(format!(
                "format {:?} is not {FORMAT:?} (written by another version?)",
                self.format
            )));
        }
        let j = self.joint_names.len();
        let n = &self.normalisation;
        let check =
            |what: &str, v: &[f64], len: usize, positive: bool| -> Result<(), InvalidValue> {
                if v.len() != len {
                    return Err(InvalidValue::from(format!(
                        "normalisation.{what} has {} values, expected {len}",
                        v.len()
                    )));
                }
                if let Some(i) = v
                    .iter()
                    .position(|x| !x.is_finite() || (positive && *x <= 0.0))
                {
                    return Err(InvalidValue::from(format!(
                        "normalisation.{what}[{i}] = {} is not a finite{} number",
                        v[i],
                        if positive { " positive" } else { "" }
                    )));
                }
                Ok(())
            };
        match (&self.architecture, self.kind) {
            (Architecture::Expert(a), ModelKind::Expert | ModelKind::ExpertWithFeatures) => {
                a.validate()?;
                if a.joints != j {
                    return Err(InvalidValue::from(format!(
                        "architecture has {} joints but joint_names has {j}",
                        a.joints
                    )));
                }
                let expected_width = match self.input_form {
                    InputForm::Potentiometer => self.window_before + self.window_after + 1,
                    InputForm::PositionVelocityAcceleration => 3,
                };
                if a.width != expected_width {
                    return Err(InvalidValue::from(format!(
                        "architecture width {} does not match the {:?} input form with b = {}, f = {} ({expected_width})",
                        a.width, self.input_form, self.window_before, self.window_after
                    )));
                }
                if (self.kind == ModelKind::Expert) != (a.features == 0) {
                    return Err(InvalidValue::from(format!(
                        "kind {} with {} visual features",
                        self.kind.name(),
                        a.features
                    )));
                }
                check("input_mean", &n.input_mean, j * a.width, false)?;
                check("input_std", &n.input_std, j * a.width, true)?;
                check("target_mean", &n.target_mean, j, false)?;
                check("target_std", &n.target_std, j, true)?;
                check("feature_mean", &n.feature_mean, a.features, false)?;
                check("feature_std", &n.feature_std, a.features, true)?;
                if self.feature_names.len() != a.features {
                    return Err(InvalidValue::from(format!(
                        "{} feature names for {} features",
                        self.feature_names.len(),
                        a.features
                    )));
                }
            }
            (Architecture::Gating(g), ModelKind::Gating) => {
                if g.features == 0 || g.experts == 0 || g.hidden.contains(&0) {
                    return Err(InvalidValue::from(
                        "gating sizes must be positive".to_string(),
                    ));
                }
                if g.experts != self.experts.len() {
                    return Err(InvalidValue::from(format!(
                        "architecture mixes {} experts but the manifest lists {}",
                        g.experts,
                        self.experts.len()
                    )));
                }
                check("feature_mean", &n.feature_mean, g.features, false)?;
                check("feature_std", &n.feature_std, g.features, true)?;
                check("target_mean", &n.target_mean, j, false)?;
                check("target_std", &n.target_std, j, true)?;
                if self.feature_names.len() != g.features {
                    return Err(InvalidValue::from(format!(
                        "{} feature names for {} features",
                        self.feature_names.len(),
                        g.features
                    )));
                }
            }
            (_, kind) => {
                return Err(InvalidValue::from(format!(
                    "kind {} does not match its architecture",
                    kind.name()
                )))
            }
        }
        Ok(())
    }
}

/// One checked tensor.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredTensor {
    /// Shape.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub values: Vec<f32>,
}

/// A checkpoint file read and checked against its manifest.
#[derive(Debug, Clone)]
pub struct CheckpointFile {
    /// The manifest.
    pub manifest: Manifest,
    /// Every tensor of the architecture, checked.
    pub tensors: BTreeMap<String, StoredTensor>,
    /// SHA-256 of the file (hex).
    pub sha256: String,
}

/// The run directory of a checkpoint given as `path` (the directory itself, or the one holding
/// its `model.safetensors`): where a gate's experts are named from.
pub fn run_directory(path: &Path) -> std::path::PathBuf {
    if path.is_dir() {
        path.to_path_buf()
    } else {
        path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}

impl CheckpointFile {
    /// Reads `path` (a `model.safetensors`, or a run directory holding one) and checks it.
    pub fn open(path: &Path) -> Result<Self, CheckpointError> {
        let file = if path.is_dir() {
            path.join(WEIGHTS_FILE)
        } else {
            path.to_path_buf()
        };
        let bytes =
            crate::io::read_bounded(&file, crate::io::MAX_LARGE_INPUT_BYTES).map_err(|source| {
                CheckpointError::Io {
                    path: file.display().to_string(),
                    source,
                }
            })?;
        Self::from_bytes(&file, &bytes)
    }

    /// Checks the bytes of a file (`path` names it in errors).
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self, CheckpointError> {
        let p = || path.display().to_string();
        let (_, header) = safetensors::SafeTensors::read_metadata(bytes).map_err(|e| {
            CheckpointError::Format {
                path: p(),
                what: e.to_string(),
            }
        })?;
        let json = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get(MANIFEST_KEY))
            .ok_or_else(|| CheckpointError::Manifest {
                path: p(),
                what: format!("no {MANIFEST_KEY:?} entry in the safetensors metadata"),
            })?;
        let manifest: Manifest =
            serde_json::from_str(json).map_err(|e| CheckpointError::Manifest {
                path: p(),
                what: e.to_string(),
            })?;
        manifest.validate().map_err(|e| CheckpointError::Manifest {
            path: p(),
            what: e.0,
        })?;
        let mut stored = tensors_from_bytes(path, bytes)?;
        let kind = manifest.kind.name().to_string();
        let expected = manifest.tensors();
        if let Some(name) = stored
            .keys()
            .find(|name| !expected.iter().any(|(n, _)| n == *name))
        {
            return Err(CheckpointError::UnexpectedTensor {
                path: p(),
                tensor: name.clone(),
                kind,
            });
        }
        let mut tensors = BTreeMap::new();
        for (name, shape) in expected {
            let t = stored
                .remove(&name)
                .ok_or_else(|| CheckpointError::MissingTensor {
                    path: p(),
                    tensor: name.clone(),
                    kind: kind.clone(),
                })?;
            if t.shape != shape {
                return Err(CheckpointError::Shape {
                    path: p(),
                    tensor: name,
                    expected: shape,
                    found: t.shape,
                });
            }
            if let Some(index) = t.values.iter().position(|v| !v.is_finite()) {
                return Err(CheckpointError::NonFinite {
                    path: p(),
                    tensor: name,
                    index,
                });
            }
            tensors.insert(name, t);
        }
        Ok(Self {
            manifest,
            tensors,
            sha256: sha256_hex(bytes),
        })
    }

    /// Checks the joint names against a robot's or dataset's.
    pub fn check_joints(&self, path: &Path, names: &[String]) -> Result<(), CheckpointError> {
        if self.manifest.joint_names != names {
            return Err(CheckpointError::Mismatch {
                path: path.display().to_string(),
                what: format!(
                    "trained for {} joints {:?}, used with {} joints {:?}",
                    self.manifest.joint_names.len(),
                    self.manifest.joint_names,
                    names.len(),
                    names
                ),
            });
        }
        Ok(())
    }
}

/// Every tensor of safetensors `bytes` (`path` names the file in errors), which must all be F32.
pub fn tensors_from_bytes(
    path: &Path,
    bytes: &[u8],
) -> Result<BTreeMap<String, StoredTensor>, CheckpointError> {
    let st = safetensors::SafeTensors::deserialize(bytes).map_err(|e| CheckpointError::Format {
        path: path.display().to_string(),
        what: e.to_string(),
    })?;
    let mut out = BTreeMap::new();
    for (name, view) in st.tensors() {
        if view.dtype() != safetensors::Dtype::F32 {
            return Err(CheckpointError::Dtype {
                path: path.display().to_string(),
                tensor: name,
                found: format!("{:?}", view.dtype()),
            });
        }
        let values = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        out.insert(
            name,
            StoredTensor {
                shape: view.shape().to_vec(),
                values,
            },
        );
    }
    Ok(out)
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    lower_hex(&sha2::Sha256::digest(bytes))
}

fn lower_hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file, lower-case hex. The file is streamed through the hash, so a recording
/// of hours is hashed in constant memory; something whose length is not known (a device, a
/// pipe) is hashed to at most [`crate::io::MAX_INPUT_BYTES`].
pub fn file_sha256(path: &Path) -> Result<String, CheckpointError> {
    use sha2::Digest;
    use std::io::Read;
    let err = |source| CheckpointError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::open(path).map_err(err)?;
    let regular = file.metadata().map(|m| m.is_file()).unwrap_or(false);
    let limit = if regular {
        u64::MAX
    } else {
        crate::io::MAX_INPUT_BYTES
    };
    let mut hasher = sha2::Sha256::new();
    let hashed = std::io::copy(&mut file.take(limit), &mut hasher).map_err(err)?;
    if !regular && hashed == limit {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "larger than 256 MiB, the most that is read of an input of this kind",
        )));
    }
    Ok(lower_hex(&hasher.finalize()))
}

/// Serialises `tensors` with `manifest` into safetensors bytes (the reference writer; burn's
/// store writes the same layout).
pub fn to_bytes(
    manifest: &Manifest,
    tensors: &BTreeMap<String, StoredTensor>,
) -> Result<Vec<u8>, CheckpointError> {
    let json = serde_json::to_string(manifest).map_err(|e| CheckpointError::Manifest {
        path: "<memory>".into(),
        what: e.to_string(),
    })?;
    let metadata = std::collections::HashMap::from([(MANIFEST_KEY.to_string(), json)]);
    tensors_to_bytes(tensors, Some(metadata))
}

/// Serialises F32 tensors with optional `__metadata__` into safetensors bytes.
pub fn tensors_to_bytes(
    tensors: &BTreeMap<String, StoredTensor>,
    metadata: Option<std::collections::HashMap<String, String>>,
) -> Result<Vec<u8>, CheckpointError> {
    let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = tensors
        .iter()
        .map(|(name, t)| {
            (
                name.clone(),
                t.shape.clone(),
                t.values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            )
        })
        .collect();
    let mut views = Vec::new();
    for (name, shape, data) in &bytes {
        let view =
            safetensors::tensor::TensorView::new(safetensors::Dtype::F32, shape.clone(), data)
                .map_err(|e| CheckpointError::Format {
                    path: format!("<memory> tensor {name:?}"),
                    what: e.to_string(),
                })?;
        views.push((name.clone(), view));
    }
    safetensors::serialize(views, metadata).map_err(|e| CheckpointError::Format {
        path: "<memory>".into(),
        what: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_streamed_file_hash_is_the_hash_of_its_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("recording");
        let bytes: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(
            super::file_sha256(&path).unwrap(),
            super::sha256_hex(&bytes)
        );
        let endless = super::file_sha256(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(
            endless.to_string().contains("larger than 256 MiB"),
            "{endless}"
        );
    }
}
