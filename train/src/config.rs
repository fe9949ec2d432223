//! Run configurations (TOML, `train/configs/`): data windows and split, network sizes, the
//! optimiser and its schedule, early stopping, and the physics baseline's arm.

use std::path::{Path, PathBuf};

use perceive::checkpoint::{GateOutput, InputForm};
use serde::{Deserialize, Serialize};

/// A whole run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Windows and split.
    #[serde(default)]
    pub data: DataConfig,
    /// Expert sizes.
    #[serde(default)]
    pub network: NetworkConfig,
    /// Gating sizes (gating runs).
    #[serde(default)]
    pub gate: GateConfig,
    /// Optimiser.
    #[serde(default)]
    pub training: TrainingConfig,
    /// Physics baseline (expert runs; optional).
    #[serde(default)]
    pub physics: Option<PhysicsConfig>,
}

/// Windows and the train/validation split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DataConfig {
    /// Per-joint input form.
    pub input_form: InputForm,
    /// Samples before t (b).
    pub window_before: usize,
    /// Samples after t (f).
    pub window_after: usize,
    /// Fraction of time blocks held out for validation.
    pub validation_fraction: f64,
    /// Length of a time block (s).
    pub block_seconds: f64,
    /// Skip and count unusable `/joint_states` samples instead of refusing the recording
    /// (`perceive::dataset::ReadOptions::skip_bad_samples`): for robot logs with glitches.
    pub skip_bad_samples: bool,
    /// Stream the windows from the recordings each epoch instead of loading them
    /// (`crate::stream`): for datasets larger than memory. Expert runs only.
    pub stream: bool,
    /// Windows in the shuffle buffer of a streamed run; at least the training set's size
    /// gives a uniform shuffle.
    pub shuffle_buffer: usize,
}

impl Default for DataConfig {
    fn default() -> Self {
        Self {
            input_form: InputForm::Potentiometer,
            window_before: 2,
            window_after: 2,
            validation_fraction: 0.2,
            block_seconds: 5.0,
            skip_bad_samples: false,
            stream: false,
            shuffle_buffer: 1 << 16,
        }
    }
}

/// Expert sizes (Table 5.2).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkConfig {
    /// Branch widths.
    pub branch: Vec<usize>,
    /// Trunk hidden widths.
    pub trunk: Vec<usize>,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            branch: vec![10, 5],
            trunk: vec![240, 70],
        }
    }
}

/// Gating sizes (Figure 5.7).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GateConfig {
    /// Hidden widths.
    pub hidden: Vec<usize>,
    /// Output layer.
    pub output: GateOutput,
}

impl Default for GateConfig {
    fn default() -> Self {
        Self {
            hidden: vec![16],
            output: GateOutput::Softmax,
        }
    }
}

/// Learning-rate schedule over epochs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Schedule {
    /// Constant.
    Constant,
    /// Cosine from `learning_rate` to `final_learning_rate`.
    #[default]
    Cosine,
}

/// The optimiser and stopping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// Seed of initialisation and shuffling.
    pub seed: u64,
    /// Maximum epochs.
    pub epochs: usize,
    /// Minibatch size.
    pub batch: usize,
    /// Adam's initial learning rate.
    pub learning_rate: f64,
    /// Learning rate at the last epoch (cosine).
    pub final_learning_rate: f64,
    /// Schedule.
    pub schedule: Schedule,
    /// Gradient clipping by norm, per parameter tensor (0 for none).
    pub clip_norm: f64,
    /// Epochs without validation improvement before stopping (0: never stop early).
    pub patience: usize,
    /// CPU threads (1 is fastest for these small networks and bitwise reproducible).
    pub threads: usize,
    /// Compute device: `flex` (CPU), `wgpu[:N]` or `cuda[:N]` (built with those features).
    pub device: String,
    /// Devices of data-parallel training (e.g. `["cuda:0", "cuda:1"]`; `["flex", "flex"]` runs
    /// two CPU workers); the first holds the model. Empty: `device` alone.
    pub devices: Vec<String>,
}

impl Default for TrainingConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            epochs: 60,
            batch: 256,
            learning_rate: 1e-3,
            final_learning_rate: 1e-5,
            schedule: Schedule::Cosine,
            clip_norm: 1.0,
            patience: 12,
            threads: 1,
            device: "flex".into(),
            devices: Vec::new(),
        }
    }
}

impl TrainingConfig {
    /// The devices to train on: `devices`, or `device` when that list is empty.
    pub fn device_names(&self) -> Vec<String> {
        if self.devices.is_empty() {
            vec![self.device.clone()]
        } else {
            self.devices.clone()
        }
    }

    /// The learning rate of `epoch` (0-based).
    pub fn learning_rate_at(&self, epoch: usize) -> f64 {
        match self.schedule {
            Schedule::Constant => self.learning_rate,
            Schedule::Cosine => {
                let span = self.epochs.saturating_sub(1).max(1) as f64;
                let x = (epoch as f64 / span).min(1.0);
                self.final_learning_rate
                    + 0.5
                        * (self.learning_rate - self.final_learning_rate)
                        * (1.0 + (std::f64::consts::PI * x).cos())
            }
        }
    }
}

/// The physics baseline's arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Arm configuration (TOML) whose URDF and cylinders define the model; relative to the
    /// working directory.
    pub robot: PathBuf,
}

impl RunConfig {
    /// Reads and checks a config file.
    pub fn load(path: &Path) -> crate::error::Result<Self> {
        use crate::error::Context;
        let text = perceive::io::read_text(path)
            .with_context(|| format!("reading config {}", path.display()))?;
        let config: RunConfig =
            toml::from_str(&text).with_context(|| format!("parsing config {}", path.display()))?;
        config
            .validate()
            .with_context(|| format!("config {}", path.display()))?;
        Ok(config)
    }

    /// Checks values.
    pub fn validate(&self) -> crate::error::Result<()> {
        use crate::error::Context;
        let t = &self.training;
        let d = &self.data;
        if t.epochs == 0 {
            return Err(crate::error::TrainError::Invalid(
                "training.epochs must be positive".to_string(),
            ));
        }
        if t.batch == 0 {
            return Err(crate::error::TrainError::Invalid(
                "training.batch must be positive".to_string(),
            ));
        }
        if t.threads == 0 {
            return Err(crate::error::TrainError::Invalid(
                "training.threads must be positive".to_string(),
            ));
        }
        if t.devices.len() > t.batch {
            return Err(crate::error::TrainError::Invalid(format!(
                "training.devices lists {} devices, more than a minibatch of {} rows can use",
                t.devices.len(),
                t.batch
            )));
        }
        for name in t.device_names() {
            crate::device::parse_device_name(&name).context(if t.devices.is_empty() {
                "training.device"
            } else {
                "training.devices"
            })?;
        }
        if !(t.learning_rate.is_finite() && t.learning_rate > 0.0) {
            return Err(crate::error::TrainError::Invalid(format!(
                "training.learning_rate must be positive, got {}",
                t.learning_rate
            )));
        }
        if !(t.final_learning_rate.is_finite() && t.final_learning_rate >= 0.0) {
            return Err(crate::error::TrainError::Invalid(
                "training.final_learning_rate must be non-negative".to_string(),
            ));
        }
        if !(t.clip_norm.is_finite() && t.clip_norm >= 0.0) {
            return Err(crate::error::TrainError::Invalid(
                "training.clip_norm must be non-negative".to_string(),
            ));
        }
        if !(d.validation_fraction > 0.0 && d.validation_fraction < 1.0) {
            return Err(crate::error::TrainError::Invalid(format!(
                "data.validation_fraction must be in (0, 1), got {}",
                d.validation_fraction
            )));
        }
        if d.shuffle_buffer == 0 {
            return Err(crate::error::TrainError::Invalid(
                "data.shuffle_buffer must be positive".to_string(),
            ));
        }
        if !(d.block_seconds.is_finite() && d.block_seconds > 0.0) {
            return Err(crate::error::TrainError::Invalid(
                "data.block_seconds must be positive".to_string(),
            ));
        }
        if !(!self.network.branch.is_empty() && !self.network.branch.contains(&0)) {
            return Err(crate::error::TrainError::Invalid(
                "network.branch needs at least one positive width".to_string(),
            ));
        }
        if !(!self.network.trunk.contains(&0) && !self.gate.hidden.contains(&0)) {
            return Err(crate::error::TrainError::Invalid(
                "layer widths must be positive".to_string(),
            ));
        }
        Ok(())
    }
}
