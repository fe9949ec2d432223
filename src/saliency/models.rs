//! The saliency models by name, for the commands and the evaluation: EMI, Itti-Koch-Niebur,
//! SUN, spectral residual (Hou & Zhang 2007, OpenCV's contrib saliency module, which Debian's
//! OpenCV build has) and a centre-bias baseline (an anisotropic Gaussian at the image centre).

use std::fmt;

use super::emi::StaticEmi;
use super::image::{Plane, RgbImage};
use super::itti::Itti;
use super::sun::SunModel;
use super::SaliencyError;

/// A saliency model by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Expected motion information (2.21).
    Emi,
    /// Itti, Koch & Niebur (1998).
    Itti,
    /// SUN (Zhang et al. 2008).
    Sun,
    /// Spectral residual (Hou & Zhang 2007), OpenCV.
    Spectral,
    /// Centre bias.
    Center,
}

impl ModelKind {
    /// Every model.
    pub const ALL: [ModelKind; 5] = [
        ModelKind::Emi,
        ModelKind::Itti,
        ModelKind::Sun,
        ModelKind::Spectral,
        ModelKind::Center,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Emi => "emi",
            ModelKind::Itti => "itti",
            ModelKind::Sun => "sun",
            ModelKind::Spectral => "spectral",
            ModelKind::Center => "center",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ModelKind {
    type Err = crate::io::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ModelKind::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| crate::io::UnknownName {
                what: "model",
                given: s.to_string(),
                choices: "emi, itti, sun, spectral, center",
            })
    }
}

/// The prepared models.
#[derive(Debug, Clone)]
pub struct Models {
    /// EMI.
    pub emi: StaticEmi,
    /// Itti.
    pub itti: Itti,
    /// SUN, when fitted or read.
    pub sun: Option<SunModel>,
    /// Centre bias: σ as a share of each side.
    pub center_sigma: f64,
}

impl Models {
    /// The saliency map of `image` by `kind`, at the image's size.
    pub fn map(&self, kind: ModelKind, image: &RgbImage) -> Result<Plane, SaliencyError> {
        Ok(match kind {
            ModelKind::Emi => self.emi.map(image),
            ModelKind::Itti => self.itti.map(image),
            ModelKind::Sun => self
                .sun
                .as_ref()
                .ok_or_else(|| {
                    SaliencyError::Settings(
                        "SUN needs natural-image statistics (--sun FILE, written by `perceive saliency fit-sun`)"
                            .into(),
                    )
                })?
                .map(image),
            ModelKind::Spectral => spectral_residual(image)?,
            ModelKind::Center => center_bias(image.width, image.height, self.center_sigma),
        })
    }
}

/// An anisotropic Gaussian at the centre, σ = `sigma` × each side.
pub fn center_bias(width: usize, height: usize, sigma: f64) -> Plane {
    let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let (sx, sy) = (sigma * width as f64, sigma * height as f64);
    let mut out = Plane::zeros(width, height);
    for y in 0..height {
        for x in 0..width {
            let (dx, dy) = ((x as f64 - cx) / sx, (y as f64 - cy) / sy);
            out.data[y * width + x] = (-(dx * dx + dy * dy) / 2.0).exp() as f32;
        }
    }
    out
}

/// OpenCV's `StaticSaliencySpectralResidual` (works on a 64×64 grey resize; the map comes
/// back at the image's size).
#[cfg(feature = "vision")]
pub fn spectral_residual(image: &RgbImage) -> Result<Plane, SaliencyError> {
    use opencv::core::{Mat, Vec3b};
    use opencv::imgproc;
    use opencv::prelude::*;
    use opencv::saliency::{StaticSaliencySpectralResidual, StaticSaliencySpectralResidualTrait};
    let cv = |e: opencv::Error| SaliencyError::OpenCv(e.to_string());
    let rows = i32::try_from(image.height)
        .map_err(|_| SaliencyError::Mismatch("image too tall".into()))?;
    let cols =
        i32::try_from(image.width).map_err(|_| SaliencyError::Mismatch("image too wide".into()))?;
    let rgb = Mat::new_rows_cols_with_bytes::<Vec3b>(rows, cols, &image.data).map_err(cv)?;
    let mut bgr = Mat::default();
    imgproc::cvt_color_def(&rgb, &mut bgr, imgproc::COLOR_RGB2BGR).map_err(cv)?;
    let mut model = StaticSaliencySpectralResidual::create().map_err(cv)?;
    let mut map = Mat::default();
    let ok = StaticSaliencySpectralResidualTrait::compute_saliency(&mut model, &bgr, &mut map)
        .map_err(cv)?;
    if !ok {
        return Err(SaliencyError::OpenCv(
            "spectral residual computed no map".into(),
        ));
    }
    let data = map.data_typed::<f32>().map_err(cv)?.to_vec();
    Plane::new(image.width, image.height, data)
}

/// Without the `vision` feature there is no OpenCV.
#[cfg(not(feature = "vision"))]
pub fn spectral_residual(_image: &RgbImage) -> Result<Plane, SaliencyError> {
    Err(SaliencyError::Settings(
        "the spectral residual model needs OpenCV (build with the `vision` feature)".into(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn center_bias_peaks_at_the_centre() {
        let m = center_bias(11, 7, 0.25);
        assert!((m.at(5, 3) - 1.0).abs() < 1e-6);
        assert!(m.at(0, 0) < m.at(3, 3));
    }

    #[cfg(feature = "vision")]
    #[test]
    fn spectral_residual_finds_an_odd_patch() {
        let (w, h) = (128, 96);
        let mut data: Vec<u8> = (0..3 * w * h)
            .map(|i| {
                if (i / 3 % w / 4 + i / 3 / w / 4) % 2 == 0 {
                    90
                } else {
                    160
                }
            })
            .collect();
        for y in 40..56 {
            for x in 20..36 {
                data[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[250, 250, 250]);
            }
        }
        let map = spectral_residual(&RgbImage::new(w, h, data).unwrap()).unwrap();
        assert_eq!((map.width, map.height), (w, h));
        assert!(
            map.at(28, 48) > map.at(100, 20),
            "{} {}",
            map.at(28, 48),
            map.at(100, 20)
        );
    }
}
