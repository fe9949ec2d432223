//! Pinhole intrinsics of an RGBD camera (registered colour and depth share them) and the
//! Kinect v1 depth-noise model used by the simulated camera.
//!
//! The optical frame is x right, y down, z forward; pixel (u, v) is column, row, 0-based, and
//! u = fx·x/z + cx, v = fy·y/z + cy.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::VisionError;

/// Pinhole intrinsics and the depth image's scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Image width (px).
    pub width: usize,
    /// Image height (px).
    pub height: usize,
    /// Focal length along x (px).
    pub fx: f64,
    /// Focal length along y (px).
    pub fy: f64,
    /// Principal point, column (px).
    pub cx: f64,
    /// Principal point, row (px).
    pub cy: f64,
    /// Depth-image units per metre: 1000 for ROS `16UC1` millimetres (the default), 10000 for
    /// the tenth-millimetre PNGs of the PCL data.
    #[serde(default = "default_depth_units")]
    pub depth_units_per_metre: f64,
}

fn default_depth_units() -> f64 {
    1000.0
}

impl Intrinsics {
    /// The Kinect v1's registered-depth intrinsics: 640×480, fx = fy = 525, cx = 319.5,
    /// cy = 239.5 (PARAMETERS.md §5; the mOSD scenes fit them exactly).
    pub fn kinect() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
            depth_units_per_metre: 1000.0,
        }
    }

    /// Reads intrinsics from a TOML file (the fields of [`Intrinsics`]).
    pub fn load(path: &Path) -> Result<Self, VisionError> {
        let text = crate::io::read_text(path).map_err(|e| VisionError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let intrinsics: Intrinsics = toml::from_str(&text).map_err(|e| VisionError::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        intrinsics
            .validate()
            .map_err(|reason| VisionError::Format {
                path: path.to_path_buf(),
                reason: reason.0,
            })?;
        Ok(intrinsics)
    }

    /// Checks that every value is finite and positive where it must be.
    pub fn validate(&self) -> Result<(), crate::io::InvalidValue> {
        if self.width == 0 || self.height == 0 {
            return Err(crate::io::InvalidValue::from(format!(
                "image size {}×{} must be non-zero",
                self.width, self.height
            )));
        }
        for (name, value) in [
            ("fx", self.fx),
            ("fy", self.fy),
            ("depth_units_per_metre", self.depth_units_per_metre),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(crate::io::InvalidValue::from(format!(
                    "{name} = {value} must be finite and positive"
                )));
            }
        }
        for (name, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return Err(crate::io::InvalidValue::from(format!(
                    "{name} = {value} must be finite"
                )));
            }
        }
        Ok(())
    }

    /// The ray through pixel (u, v) in the optical frame, with z = 1.
    pub fn ray(&self, u: f64, v: f64) -> [f64; 3] {
        [(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0]
    }

    /// The 3-D point of pixel (u, v) at depth z (m).
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> [f64; 3] {
        let r = self.ray(u, v);
        [r[0] * z, r[1] * z, z]
    }

    /// The pixel (u, v) of a point in the optical frame, if it is in front of the camera.
    pub fn project(&self, p: [f64; 3]) -> Option<(f64, f64)> {
        (p[2] > 0.0).then(|| {
            (
                self.fx * p[0] / p[2] + self.cx,
                self.fy * p[1] / p[2] + self.cy,
            )
        })
    }
}

/// The Kinect v1 depth sensor's errors (PARAMETERS.md §5), as the simulated camera applies them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DepthNoise {
    /// Focal length of the IR camera (px), for disparity.
    pub ir_focal_px: f64,
    /// Projector-camera baseline (m); the projector sits this far along +x.
    pub baseline_m: f64,
    /// σ_Z = k·Z² (Khoshelham & Oude Elberink 2012): k in 1/m.
    pub sigma_z_per_m2: f64,
    /// Disparity quantisation step (px): the Kinect reports 1/8 px.
    pub disparity_step_px: f64,
    /// Lateral jitter of where a depth pixel samples the scene (px, Gaussian σ).
    pub lateral_sigma_px: f64,
    /// Probability that a pixel beside a depth edge reads no depth.
    pub edge_dropout: f64,
    /// A jump in depth larger than this (m) between neighbours is an edge.
    pub edge_jump_m: f64,
    /// Nearest and farthest depth the sensor reports (m).
    pub range_m: (f64, f64),
    /// Whether surfaces the projector cannot see (its shadow) read no depth.
    pub projector_shadow: bool,
}

impl Default for DepthNoise {
    fn default() -> Self {
        Self {
            ir_focal_px: 580.0,
            baseline_m: 0.075,
            sigma_z_per_m2: 1.425e-3,
            disparity_step_px: 0.125,
            lateral_sigma_px: 0.5,
            edge_dropout: 0.6,
            edge_jump_m: 0.04,
            range_m: (0.4, 4.0),
            projector_shadow: true,
        }
    }
}

impl DepthNoise {
    /// No noise at all: exact depth, every pixel kept (for tests of the geometry).
    pub fn exact() -> Self {
        Self {
            sigma_z_per_m2: 0.0,
            disparity_step_px: 0.0,
            lateral_sigma_px: 0.0,
            edge_dropout: 0.0,
            projector_shadow: false,
            ..Self::default()
        }
    }

    /// The σ of disparity (px) that gives σ_Z = k·Z²: dZ/dd = Z²/(f·b).
    pub fn disparity_sigma_px(&self) -> f64 {
        self.sigma_z_per_m2 * self.ir_focal_px * self.baseline_m
    }

    /// The depth the sensor reports for true depth `z` and a standard-normal draw `n`:
    /// disparity f·b/z plus noise, quantised to the disparity step, back to depth.
    pub fn measure(&self, z: f64, n: f64) -> Option<f64> {
        if !(z >= self.range_m.0 && z <= self.range_m.1) {
            return None;
        }
        let fb = self.ir_focal_px * self.baseline_m;
        let mut disparity = fb / z + self.disparity_sigma_px() * n;
        if self.disparity_step_px > 0.0 {
            disparity = (disparity / self.disparity_step_px).round() * self.disparity_step_px;
        }
        (disparity > 0.0)
            .then(|| fb / disparity)
            .filter(|z| z.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_inverts_back_projection() {
        let k = Intrinsics::kinect();
        let p = k.back_project(100.25, 400.5, 1.3);
        let (u, v) = k.project(p).expect("in front");
        assert!((u - 100.25).abs() < 1e-9 && (v - 400.5).abs() < 1e-9);
    }

    #[test]
    fn depth_noise_grows_with_the_square_of_depth() {
        let noise = DepthNoise {
            disparity_step_px: 0.0,
            ..DepthNoise::default()
        };
        for z in [1.0, 2.0] {
            let hi = noise.measure(z, 1.0).expect("in range");
            let lo = noise.measure(z, -1.0).expect("in range");
            let sigma = 0.5 * (lo - hi);
            let expected = noise.sigma_z_per_m2 * z * z;
            assert!(
                (sigma - expected).abs() < 0.02 * expected,
                "{sigma} vs {expected}"
            );
        }
        assert!(noise.measure(0.2, 0.0).is_none());
    }

    #[test]
    fn quantisation_steps_follow_the_disparity_grid() {
        let noise = DepthNoise::default();
        let a = noise.measure(1.0, 0.0).expect("in range");
        let b = noise.measure(1.0 + 0.0005, 0.0).expect("in range");
        // Δz ≈ z²/(8 f b) ≈ 2.9 mm at 1 m: a 0.5 mm change stays on the same level.
        assert_eq!(a, b);
    }
}
