//! Reads a finished criterion benchmark's median, for printing it beside a peer's figure.

use std::path::{Path, PathBuf};

/// The build directory criterion writes under (`CARGO_TARGET_DIR` or `./target`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
}

/// The median of benchmark `group/name` in nanoseconds, if it has run.
pub fn median_ns(group: &str, name: &str) -> Option<f64> {
    let path = target_dir()
        .join("criterion")
        .join(group)
        .join(name)
        .join("new/estimates.json");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    v["median"]["point_estimate"].as_f64()
}
