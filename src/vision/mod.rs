//! Vision for the pneumatic arm (seed 5.2.4, Table 5.3): a simulated RGBD camera that ray-casts
//! the arm and the presented rod with Kinect v1 depth errors, colour segmentation of the red
//! rod with OpenCV, a cylinder fit with PCL (normals + `SACSegmentationFromNormals`,
//! `SACMODEL_CYLINDER`, RANSAC) and the rod's radius and length over N frames. Readers for
//! real captures: PCD files (ascii, binary, binary_compressed) and RGBD PNG pairs with a TOML
//! of intrinsics.
//!
//! ```text
//! RgbdFrame ──segment_red (OpenCV HSV)──▶ Mask ──back_project──▶ points ──fit_cylinder (PCL)──▶ radius, length
//! ```

pub mod camera;
pub mod capture;
pub mod cylinder;
pub mod image;
pub mod measure;
pub mod pcd;
pub mod recorded;
pub mod render;
pub mod scene;
pub mod segment;

use std::path::PathBuf;

pub use camera::{DepthNoise, Intrinsics};
pub use cylinder::{fit_cylinder, CylinderFit, CylinderSettings, SacSettings};
pub use image::{ColorImage, DepthImage, RgbdFrame};
pub use measure::{
    measure_cloud, measure_frame, MeasureSettings, Measurement, ObjectMode, RodSummary,
};
pub use pcd::{PcdData, PointCloud};
pub use render::{RgbdCamera, Scene};
pub use scene::{ArmScene, CameraRig};
pub use segment::{segment_red, Mask, RedThresholds};

/// Errors of the vision pipeline, naming the file or setting at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VisionError {
    /// A file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file's contents are not what its format says.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Inputs that do not fit together (sizes, buffers).
    #[error("{0}")]
    Mismatch(String),
    /// A measurement setting out of range.
    #[error("measurement settings: {0}")]
    Settings(String),
    /// The simulated scene could not be built.
    #[error("scene: {0}")]
    Scene(String),
    /// OpenCV reported an error.
    #[error("OpenCV: {0}")]
    OpenCv(String),
    /// PCL reported an error.
    #[error("PCL: {0}")]
    Pcl(String),
    /// A recording could not be read.
    #[error(transparent)]
    Dataset(#[from] crate::dataset::DatasetError),
    /// Writing an output failed.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
}
