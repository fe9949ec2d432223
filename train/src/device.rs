//! The compute device a run trains on: `flex` (burn's pure-Rust CPU backend, always built),
//! `wgpu` (Vulkan/Metal/DX12 GPUs, feature `wgpu`) or `cuda[:N]` (feature `cuda`), and the
//! device list of a data-parallel run (`training.devices`, `--devices`).

use burn::tensor::Device;

use crate::config::TrainingConfig;

/// The devices a run trains on: its evaluation device (the first, without autodiff) and every
/// training device with autodiff, in order (`training.devices`, else `training.device`).
pub fn training_devices(config: &TrainingConfig) -> anyhow::Result<(Device, Vec<Device>)> {
    let names = config.device_names();
    let devices = names
        .iter()
        .map(|n| parse_device(n))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let eval = devices
        .first()
        .cloned()
        .ok_or_else(|| anyhow::anyhow!("training.devices is empty"))?;
    Ok((eval, devices.into_iter().map(Device::autodiff).collect()))
}

/// Parses a device name into a burn device (without autodiff).
pub fn parse_device(name: &str) -> anyhow::Result<Device> {
    let (kind, index) = match name.split_once(':') {
        Some((k, i)) => (
            k,
            i.parse::<usize>()
                .map_err(|_| anyhow::anyhow!("device {name:?}: {i:?} is not a device index"))?,
        ),
        None => (name, 0),
    };
    match kind {
        "flex" | "cpu" => Ok(Device::flex()),
        "wgpu" => wgpu(index),
        "cuda" => cuda(index),
        other => anyhow::bail!("unknown device {other:?}: use flex, wgpu[:N] or cuda[:N]"),
    }
}

#[cfg(feature = "wgpu")]
fn wgpu(index: usize) -> anyhow::Result<Device> {
    Ok(Device::wgpu(burn::tensor::DeviceKind::DiscreteGpu(index)))
}

#[cfg(not(feature = "wgpu"))]
fn wgpu(_index: usize) -> anyhow::Result<Device> {
    anyhow::bail!(
        "this perceive-train was built without the wgpu backend: rebuild with `--features wgpu`"
    )
}

#[cfg(feature = "cuda")]
fn cuda(index: usize) -> anyhow::Result<Device> {
    Ok(Device::cuda(index))
}

#[cfg(not(feature = "cuda"))]
fn cuda(_index: usize) -> anyhow::Result<Device> {
    anyhow::bail!(
        "this perceive-train was built without the CUDA backend: rebuild with `--features cuda`"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_or_fail_clearly() {
        assert!(parse_device("flex").is_ok());
        assert!(parse_device("cpu").is_ok());
        let e = parse_device("tpu").err().unwrap().to_string();
        assert!(e.contains("tpu"), "{e}");
        let e = parse_device("cuda:x").err().unwrap().to_string();
        assert!(e.contains("index"), "{e}");
    }
}
