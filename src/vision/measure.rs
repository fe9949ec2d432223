//! Rod measurement (seed 5.2.4, Table 5.3): per frame, the red mask (OpenCV) intersected with
//! valid depth, back-projected with the intrinsics and fitted with a PCL cylinder; or, for
//! captures of any cylinder, PCL's cylinder-segmentation recipe (drop far points, remove the
//! dominant plane, then the best cylinder among the Euclidean clusters left). Over N frames the
//! mean and standard deviation, as in Table 5.3.

use serde::{Deserialize, Serialize};

use super::camera::Intrinsics;
use super::cylinder::{
    euclidean_clusters, fit_cylinder, fit_plane, voxel_subsample, CylinderFit, CylinderSettings,
    SacSettings,
};
use super::image::{ColorImage, RgbdFrame};
use super::segment::{segment_red, Mask, RedThresholds};
use super::VisionError;

/// Which object to look for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ObjectMode {
    /// The red rod of Chapter 5: colour segmentation first.
    Red,
    /// Any cylinder (a mug, a can): no colour; the table plane is removed first.
    Any,
}

/// Every setting of the measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasureSettings {
    /// Red segmentation.
    pub red: RedThresholds,
    /// The cylinder fit.
    pub cylinder: CylinderSettings,
    /// Colour-free mode: points beyond this depth are dropped (m).
    pub max_depth_m: f64,
    /// Colour-free mode: voxel side of the subsampling of the whole cloud (m); 0 = none.
    pub voxel_m: f64,
    /// Colour-free mode: the plane fit.
    pub plane: SacSettings,
    /// Colour-free mode: the cylinder fit on each cluster.
    pub any_cylinder: CylinderSettings,
    /// Colour-free mode: points closer than this join one cluster (m).
    pub cluster_tolerance_m: f64,
    /// Colour-free mode: the smallest cluster tried.
    pub min_cluster_points: usize,
    /// Colour-free mode: how many of the largest clusters are tried.
    pub clusters_tried: usize,
}

impl Default for MeasureSettings {
    fn default() -> Self {
        Self {
            red: RedThresholds::default(),
            cylinder: CylinderSettings::default(),
            max_depth_m: 1.5,
            voxel_m: 0.004,
            plane: SacSettings {
                distance_threshold_m: 0.02,
                max_iterations: 200,
                ..SacSettings::default()
            },
            any_cylinder: CylinderSettings {
                sac: SacSettings {
                    distance_threshold_m: 0.01,
                    max_iterations: 5000,
                    ..SacSettings::default()
                },
                voxel_m: 0.0,
                ..CylinderSettings::default()
            },
            cluster_tolerance_m: 0.01,
            min_cluster_points: 100,
            clusters_tried: 6,
        }
    }
}

/// The result for one frame or cloud.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "result", rename_all = "snake_case")]
pub enum Measurement {
    /// A rod was found.
    Found {
        /// The fitted cylinder.
        cylinder: CylinderFit,
        /// Pixels of the red mask (red mode), or points of the chosen cluster (any mode).
        support: usize,
        /// Any mode: the supporting plane a·x + b·y + c·z + d = 0 removed first.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        supporting_plane: Option<[f64; 4]>,
    },
    /// No rod: why.
    NoRod {
        /// What was missing.
        reason: String,
    },
}

impl Measurement {
    fn none(reason: impl Into<String>) -> Self {
        Measurement::NoRod {
            reason: reason.into(),
        }
    }

    /// The cylinder, if one was found.
    pub fn cylinder(&self) -> Option<&CylinderFit> {
        match self {
            Measurement::Found { cylinder, .. } => Some(cylinder),
            Measurement::NoRod { .. } => None,
        }
    }
}

/// Points of `mask` (or of every pixel when `None`) that have depth, in the optical frame.
pub fn back_project(
    frame: &RgbdFrame,
    intrinsics: &Intrinsics,
    mask: Option<&Mask>,
) -> Result<Vec<[f32; 3]>, VisionError> {
    let (w, h) = (frame.depth.width, frame.depth.height);
    if (w, h) != (intrinsics.width, intrinsics.height) {
        return Err(VisionError::Mismatch(format!(
            "the frame is {w}×{h} but the intrinsics are for {}×{}",
            intrinsics.width, intrinsics.height
        )));
    }
    let mut points = Vec::new();
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let z = frame.depth.metres[i];
            if z > 0.0 && z.is_finite() && mask.is_none_or(|m| m.data[i] != 0) {
                let p = intrinsics.back_project(u as f64, v as f64, f64::from(z));
                points.push([p[0] as f32, p[1] as f32, p[2] as f32]);
            }
        }
    }
    Ok(points)
}

/// Measures the rod in one RGBD frame.
pub fn measure_frame(
    frame: &RgbdFrame,
    intrinsics: &Intrinsics,
    mode: ObjectMode,
    settings: &MeasureSettings,
) -> Result<Measurement, VisionError> {
    match mode {
        ObjectMode::Red => {
            let Some(mask) = segment_red(&frame.color, &settings.red)? else {
                return Ok(Measurement::none("no red blob in the colour image"));
            };
            let points = back_project(frame, intrinsics, Some(&mask))?;
            measure_red_points(&points, mask.area(), settings)
        }
        ObjectMode::Any => {
            let points = back_project(frame, intrinsics, None)?;
            measure_any(&points, settings)
        }
    }
}

fn measure_red_points(
    points: &[[f32; 3]],
    mask_area: usize,
    settings: &MeasureSettings,
) -> Result<Measurement, VisionError> {
    Ok(match fit_cylinder(points, &settings.cylinder)? {
        Some(cylinder) => Measurement::Found {
            cylinder,
            support: mask_area,
            supporting_plane: None,
        },
        None => Measurement::none(format!(
            "no cylinder among the {} points of the red blob ({mask_area} px)",
            points.len()
        )),
    })
}

/// Measures the largest cylinder in an unorganised cloud, without colour.
pub fn measure_any(
    points: &[[f32; 3]],
    settings: &MeasureSettings,
) -> Result<Measurement, VisionError> {
    let near: Vec<[f32; 3]> = points
        .iter()
        .filter(|p| {
            p.iter().all(|c| c.is_finite()) && p[2] > 0.0 && f64::from(p[2]) <= settings.max_depth_m
        })
        .copied()
        .collect();
    let cloud = voxel_subsample(&near, settings.voxel_m);
    let Some((plane, on_plane)) = fit_plane(&cloud, &settings.plane)? else {
        return Ok(Measurement::none(format!(
            "no supporting plane among {} points",
            cloud.len()
        )));
    };
    let rest: Vec<[f32; 3]> = cloud
        .iter()
        .zip(&on_plane)
        .filter(|(_, &on)| !on)
        .map(|(p, _)| *p)
        .collect();
    let clusters = euclidean_clusters(
        &rest,
        settings.cluster_tolerance_m,
        settings.min_cluster_points,
    )?;
    let mut best: Option<(CylinderFit, usize)> = None;
    for cluster in clusters.iter().take(settings.clusters_tried) {
        let points: Vec<[f32; 3]> = cluster.iter().map(|&i| rest[i]).collect();
        if let Some(fit) = fit_cylinder(&points, &settings.any_cylinder)? {
            // The cylinder explaining the most points wins.
            if best.as_ref().is_none_or(|(b, _)| fit.inliers > b.inliers) {
                best = Some((fit, cluster.len()));
            }
        }
    }
    Ok(match best {
        Some((cylinder, support)) => Measurement::Found {
            cylinder,
            support,
            supporting_plane: Some(plane),
        },
        None => Measurement::none(format!(
            "no cylinder among {} clusters off the plane ({} points)",
            clusters.len(),
            rest.len()
        )),
    })
}

/// Measures an organised or unorganised cloud, as read from a PCD file. `red` mode needs an
/// organised cloud with colour.
pub fn measure_cloud(
    cloud: &super::pcd::PointCloud,
    mode: ObjectMode,
    settings: &MeasureSettings,
) -> Result<Measurement, VisionError> {
    match mode {
        ObjectMode::Any => measure_any(&cloud.points, settings),
        ObjectMode::Red => {
            let colours = cloud.colours.as_ref().ok_or_else(|| {
                VisionError::Mismatch("red mode needs colour (an rgb or rgba field)".into())
            })?;
            if cloud.height <= 1 || cloud.width * cloud.height != cloud.points.len() {
                return Err(VisionError::Mismatch(
                    "red mode needs an organised cloud (HEIGHT > 1) to segment as an image".into(),
                ));
            }
            // Invalid points carry no colour (PCL stores a NaN bit pattern there, which
            // unpacks to a bright red): they read black.
            let image = ColorImage {
                width: cloud.width,
                height: cloud.height,
                rgb: cloud
                    .points
                    .iter()
                    .zip(colours)
                    .flat_map(|(p, c)| {
                        if p.iter().all(|v| v.is_finite()) {
                            *c
                        } else {
                            [0, 0, 0]
                        }
                    })
                    .collect(),
            };
            let Some(mask) = segment_red(&image, &settings.red)? else {
                return Ok(Measurement::none("no red blob in the cloud's colours"));
            };
            let points: Vec<[f32; 3]> = cloud
                .points
                .iter()
                .zip(&mask.data)
                .filter(|(p, &m)| m != 0 && p.iter().all(|c| c.is_finite()))
                .map(|(p, _)| *p)
                .collect();
            measure_red_points(&points, mask.area(), settings)
        }
    }
}

/// Mean and standard deviation of a quantity over frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one frame).
    pub sd: f64,
}

impl MeanSd {
    /// Of `values` (not empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        crate::metrics::mean_sd(values).map(|(mean, sd)| Self { mean, sd })
    }
}

/// Table 5.3's row for one object: radius and length over the frames where a rod was found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RodSummary {
    /// Frames measured.
    pub frames: usize,
    /// Frames where a rod was found.
    pub found: usize,
    /// Radius (m).
    pub radius_m: Option<MeanSd>,
    /// Length (m).
    pub length_m: Option<MeanSd>,
}

impl RodSummary {
    /// Summarises per-frame measurements.
    pub fn of(measurements: &[Measurement]) -> Self {
        let fits: Vec<&CylinderFit> = measurements.iter().filter_map(|m| m.cylinder()).collect();
        let radii: Vec<f64> = fits.iter().map(|f| f.radius_m).collect();
        let lengths: Vec<f64> = fits.iter().map(|f| f.length_m).collect();
        Self {
            frames: measurements.len(),
            found: fits.len(),
            radius_m: MeanSd::of(&radii),
            length_m: MeanSd::of(&lengths),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_uses_found_frames_only() {
        let found = |r: f64| Measurement::Found {
            cylinder: CylinderFit {
                axis: [1.0, 0.0, 0.0],
                centre: [0.0; 3],
                radius_m: r,
                length_m: 0.2,
                inliers: 100,
                points: 120,
            },
            support: 130,
            supporting_plane: None,
        };
        let summary = RodSummary::of(&[found(0.02), Measurement::none("x"), found(0.03)]);
        assert_eq!((summary.frames, summary.found), (3, 2));
        let r = summary.radius_m.expect("two");
        assert!((r.mean - 0.025).abs() < 1e-12 && (r.sd - 0.0070710678).abs() < 1e-8);
        assert!(RodSummary::of(&[]).radius_m.is_none());
    }
}
