//! Checkpoints on the burn side: write a run's `model.safetensors` with its manifest
//! (atomically), and rebuild burn networks from checked files.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::Context;
use burn::tensor::Device;
use perceive::checkpoint::{
    to_bytes, Architecture, CheckpointFile, Manifest, StoredTensor, WEIGHTS_FILE,
};

use crate::network::{ExpertNet, GatingNet};

/// Writes `dir/model.safetensors` (temporary file, then rename).
pub fn save(
    dir: &Path,
    manifest: &Manifest,
    tensors: &BTreeMap<String, StoredTensor>,
) -> crate::error::Result<()> {
    manifest.validate().map_err(|e| {
        crate::error::TrainError::Invalid(format!(
            "refusing to write an inconsistent manifest: {e}"
        ))
    })?;
    for (name, t) in tensors {
        if let Some(i) = t.values.iter().position(|v| !v.is_finite()) {
            return Err(crate::error::TrainError::Invalid(format!(
                "refusing to write tensor {name:?}: non-finite value at flat index {i}"
            )));
        }
    }
    let bytes = to_bytes(manifest, tensors)?;
    let path = dir.join(WEIGHTS_FILE);
    perceive::io::write_atomic(&path, &bytes)?;
    Ok(())
}

/// Writes the checkpoint of a new best epoch: `manifest` with the epoch count and its
/// validation loss.
pub fn save_best(
    dir: &Path,
    manifest: &Manifest,
    record: &crate::fit::EpochRecord,
    tensors: &BTreeMap<String, StoredTensor>,
) -> crate::error::Result<()> {
    let mut best = manifest.clone();
    best.epochs = record.epoch + 1;
    best.metrics = BTreeMap::from([("validation_loss".into(), record.validation_loss)]);
    save(dir, &best, tensors)
}

/// An expert network from a checkpoint, on `device`.
pub fn load_expert(
    path: &Path,
    device: &Device,
) -> crate::error::Result<(ExpertNet, CheckpointFile)> {
    let file = CheckpointFile::open(path)?;
    let arch = file
        .manifest
        .expert()
        .with_context(|| format!("{} is a gating checkpoint, not an expert", path.display()))?
        .clone();
    Ok((ExpertNet::from_values(&arch, &file.tensors, device), file))
}

/// A gating network from a checkpoint, on `device`.
pub fn load_gating(
    path: &Path,
    device: &Device,
) -> crate::error::Result<(GatingNet, CheckpointFile)> {
    let file = CheckpointFile::open(path)?;
    let Architecture::Gating(arch) = &file.manifest.architecture else {
        return Err(crate::error::TrainError::Invalid(format!(
            "{} is an expert checkpoint, not a gating network",
            path.display()
        )));
    };
    let net = GatingNet::from_values(arch, &file.tensors, device);
    Ok((net, file))
}

/// The source revision (`git rev-parse HEAD`), or "unknown" outside a checkout.
pub fn git_revision() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}
