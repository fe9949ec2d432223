//! The compute device a run trains on: `flex` (burn's pure-Rust CPU backend, always built),
//! `wgpu` (Vulkan/Metal/DX12 GPUs, feature `wgpu`) or `cuda[:N]` (feature `cuda`), and the
//! device list of a data-parallel run (`training.devices`, `--devices`).

use burn::tensor::Device;

use crate::config::TrainingConfig;

/// The devices a run trains on: its evaluation device (the first, without autodiff) and every
/// training device with autodiff, in order (`training.devices`, else `training.device`).
pub fn training_devices(config: &TrainingConfig) -> crate::error::Result<(Device, Vec<Device>)> {
    let names = config.device_names();
    let devices = names
        .iter()
        .map(|n| parse_device(n))
        .collect::<crate::error::Result<Vec<_>>>()?;
    let eval = devices.first().cloned().ok_or_else(|| {
        crate::error::TrainError::Invalid("training.devices is empty".to_string())
    })?;
    Ok((eval, devices.into_iter().map(Device::autodiff).collect()))
}

/// The kinds of device a name can give.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceKind {
    /// burn's CPU backend (`flex`, or `cpu`).
    Flex,
    /// A wgpu adapter.
    Wgpu,
    /// A CUDA device.
    Cuda,
}

/// Reads a device name (`flex`, `cpu`, `wgpu[:N]`, `cuda[:N]`) into its kind and index, without
/// creating the device: a configuration's names are checked when it is read, before any data is.
pub fn parse_device_name(name: &str) -> crate::error::Result<(DeviceKind, usize)> {
    let (kind, index) = match name.split_once(':') {
        Some((k, i)) => (
            k,
            i.parse::<usize>().map_err(|_| {
                crate::error::TrainError::Invalid(format!(
                    "device {name:?}: {i:?} is not a device index"
                ))
            })?,
        ),
        None => (name, 0),
    };
    let kind = match kind {
        "flex" | "cpu" => DeviceKind::Flex,
        "wgpu" => DeviceKind::Wgpu,
        "cuda" => DeviceKind::Cuda,
        other => {
            return Err(crate::error::TrainError::Invalid(format!(
                "unknown device {other:?}: use flex, wgpu[:N] or cuda[:N]"
            )))
        }
    };
    if !(kind != DeviceKind::Flex || index == 0) {
        return Err(crate::error::TrainError::Invalid(format!(
            "device {name:?}: the CPU backend has one device, flex (or flex:0)"
        )));
    }
    Ok((kind, index))
}

/// Parses a device name into a burn device (without autodiff).
pub fn parse_device(name: &str) -> crate::error::Result<Device> {
    match parse_device_name(name)? {
        (DeviceKind::Flex, _) => Ok(Device::flex()),
        (DeviceKind::Wgpu, index) => wgpu(index),
        (DeviceKind::Cuda, index) => cuda(index),
    }
}

#[cfg(feature = "wgpu")]
fn wgpu(index: usize) -> crate::error::Result<Device> {
    Ok(Device::wgpu(burn::tensor::DeviceKind::DiscreteGpu(index)))
}

#[cfg(not(feature = "wgpu"))]
fn wgpu(_index: usize) -> crate::error::Result<Device> {
    Err(crate::error::TrainError::Invalid(
        "this perceive-train was built without the wgpu backend: rebuild with `--features wgpu`"
            .to_string(),
    ))
}

#[cfg(feature = "cuda")]
fn cuda(index: usize) -> crate::error::Result<Device> {
    Ok(Device::cuda(index))
}

#[cfg(not(feature = "cuda"))]
fn cuda(_index: usize) -> crate::error::Result<Device> {
    Err(crate::error::TrainError::Invalid(
        "this perceive-train was built without the CUDA backend: rebuild with `--features cuda`"
            .to_string(),
    ))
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
        assert_eq!(parse_device_name("cuda:3").unwrap(), (DeviceKind::Cuda, 3));
        assert_eq!(parse_device_name("wgpu").unwrap(), (DeviceKind::Wgpu, 0));
        let e = parse_device_name("flex:2").err().unwrap().to_string();
        assert!(e.contains("one device"), "{e}");
        let e = parse_device_name("cuda:-1").err().unwrap().to_string();
        assert!(e.contains("\"-1\""), "{e}");
    }
}
