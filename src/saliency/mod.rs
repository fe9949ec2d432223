//! Saliency for active cameras (seed chapter 2): expected motion information (EMI) in its
//! static form (2.1)-(2.21) and its dynamic form with a blurring camera (2.22)-(2.26), camera
//! policies over movies (Figures 2.3, 2.4), the baselines the seed compares against (Itti-Koch-
//! Niebur, SUN, spectral residual, centre bias), the fixation metrics of the MIT saliency
//! benchmark and the seed's 2AFC, and loaders for fixation datasets.
//!
//! ```text
//! RgbImage ──StaticEmi──▶ Plane (I(x), 2.21) ──metrics vs fixations──▶ per-image scores ──▶ paired t
//! movie (path, speed α, τ) ──DynamicEmi (per-pixel Kalman, 2.22-2.26)──▶ M_t per frame
//! ```

pub mod dataset;
pub mod dynamic;
pub mod emi;
pub mod evaluate;
pub mod image;
pub mod itti;
pub mod metrics;
pub mod models;
pub mod movie;
pub mod sun;

use std::path::PathBuf;

pub use emi::{Derivative, EmiSettings, Pooling, StaticEmi, StructureTensor};
pub use image::{ColorSpace, Plane, RgbImage};

/// Errors of the saliency models and datasets, naming the file or setting at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SaliencyError {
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
    /// Inputs that do not fit together (sizes, empty sets).
    #[error("{0}")]
    Mismatch(String),
    /// A setting out of range.
    #[error("settings: {0}")]
    Settings(String),
    /// OpenCV reported an error.
    #[error("OpenCV: {0}")]
    OpenCv(String),
    /// Writing an output failed.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
}

impl SaliencyError {
    /// Reads the whole of an input file (an image, a model) of at most
    /// [`crate::io::MAX_INPUT_BYTES`], or says which could not be read.
    pub(crate) fn read_file(path: &std::path::Path) -> Result<Vec<u8>, Self> {
        crate::io::read_bounded(path, crate::io::MAX_INPUT_BYTES).map_err(|source| Self::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}
