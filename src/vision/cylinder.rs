//! Cylinder, plane and cluster extraction through PCL 1.13 (the C++ bridge in
//! `src/vision/pcl/bridge.cpp`): normals by k nearest neighbours, then
//! `SACSegmentationFromNormals` with `SACMODEL_CYLINDER` (or `SACMODEL_NORMAL_PLANE`) and RANSAC,
//! and `EuclideanClusterExtraction`. The cylinder's length is not a PCL model parameter: it is
//! measured here from the inliers' positions along the axis ([`axial_extent`]).

use std::ffi::{c_char, c_int, CStr};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::VisionError;

#[repr(C)]
struct SacParams {
    normal_neighbours: i32,
    normal_distance_weight: f32,
    distance_threshold: f32,
    radius_min: f32,
    radius_max: f32,
    max_iterations: i32,
}

#[repr(C)]
#[derive(Default)]
struct RawCylinder {
    axis_point: [f32; 3],
    axis_direction: [f32; 3],
    radius: f32,
    inliers: i32,
}

const STATUS_OK: c_int = 0;
const STATUS_NOT_FOUND: c_int = 1;
const STATUS_BAD_ARGS: c_int = 2;
const ERROR_LEN: usize = 512;

extern "C" {
    fn perceive_pcl_fit_cylinder(
        xyz: *const f32,
        n: usize,
        params: *const SacParams,
        out: *mut RawCylinder,
        inlier_mask: *mut u8,
        error: *mut c_char,
        error_len: usize,
    ) -> c_int;
    fn perceive_pcl_fit_plane(
        xyz: *const f32,
        n: usize,
        params: *const SacParams,
        plane: *mut f32,
        inlier_mask: *mut u8,
        error: *mut c_char,
        error_len: usize,
    ) -> c_int;
    fn perceive_pcl_euclidean_clusters(
        xyz: *const f32,
        n: usize,
        tolerance: f32,
        min_size: i32,
        labels: *mut i32,
        error: *mut c_char,
        error_len: usize,
    ) -> c_int;
}

/// Settings of a sample-consensus fit (PCL's names in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacSettings {
    /// Neighbours of the normal estimate [setKSearch].
    pub normal_neighbours: usize,
    /// Weight of the normals' angle in the distance [setNormalDistanceWeight].
    pub normal_distance_weight: f64,
    /// Inlier distance (m) [setDistanceThreshold].
    pub distance_threshold_m: f64,
    /// Radius limits (m) of a cylinder [setRadiusLimits].
    pub radius_range_m: (f64, f64),
    /// RANSAC iterations [setMaxIterations].
    pub max_iterations: usize,
    /// The fewest points worth fitting; fewer is "no model found".
    pub min_points: usize,
}

impl Default for SacSettings {
    fn default() -> Self {
        Self {
            normal_neighbours: 20,
            normal_distance_weight: 0.02,
            distance_threshold_m: 0.005,
            radius_range_m: (0.01, 0.1),
            max_iterations: 1000,
            min_points: 60,
        }
    }
}

/// A fitted cylinder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CylinderFit {
    /// Unit axis direction.
    pub axis: [f64; 3],
    /// Centre of the inliers' extent along the axis (on the axis).
    pub centre: [f64; 3],
    /// Radius (m).
    pub radius_m: f64,
    /// Length along the axis (m), from the inliers' extent.
    pub length_m: f64,
    /// Points within the inlier distance of the surface.
    pub inliers: usize,
    /// Points fitted.
    pub points: usize,
}

fn error_text(buffer: &[c_char]) -> String {
    // SAFETY: the bridge writes a NUL-terminated string into the buffer (or leaves it zeroed).
    let text = unsafe { CStr::from_ptr(buffer.as_ptr()) };
    text.to_string_lossy().into_owned()
}

/// Runs one sample-consensus call of the bridge with an n-byte inlier mask and an error
/// buffer: the mask when a model was found, `None` when none was, the C++ message otherwise.
fn run_sac(
    n: usize,
    call: impl FnOnce(*mut u8, *mut c_char) -> c_int,
) -> Result<Option<Vec<u8>>, VisionError> {
    let mut mask = vec![0u8; n];
    let mut error = [0 as c_char; ERROR_LEN];
    match call(mask.as_mut_ptr(), error.as_mut_ptr()) {
        STATUS_OK => Ok(Some(mask)),
        STATUS_NOT_FOUND | STATUS_BAD_ARGS => Ok(None),
        _ => Err(VisionError::Pcl(error_text(&error))),
    }
}

fn finite_points(points: &[[f32; 3]]) -> (Vec<f32>, Vec<usize>) {
    let mut xyz = Vec::with_capacity(points.len() * 3);
    let mut index = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if p.iter().all(|c| c.is_finite()) {
            xyz.extend_from_slice(p);
            index.push(i);
        }
    }
    (xyz, index)
}

impl SacSettings {
    fn raw(&self) -> Result<SacParams, VisionError> {
        let bad = |what: String| Err(VisionError::Settings(what));
        if self.normal_neighbours < 3 {
            return bad(format!(
                "normal_neighbours = {} must be at least 3",
                self.normal_neighbours
            ));
        }
        if !(self.distance_threshold_m.is_finite() && self.distance_threshold_m > 0.0) {
            return bad(format!(
                "distance_threshold_m = {} must be positive",
                self.distance_threshold_m
            ));
        }
        let (lo, hi) = self.radius_range_m;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi) {
            return bad(format!(
                "radius_range_m = ({lo}, {hi}) must be 0 ≤ low < high"
            ));
        }
        if self.max_iterations == 0 {
            return bad("max_iterations must be positive".into());
        }
        if !(self.normal_distance_weight.is_finite()
            && (0.0..=1.0).contains(&self.normal_distance_weight))
        {
            return bad(format!(
                "normal_distance_weight = {} must be in [0, 1]",
                self.normal_distance_weight
            ));
        }
        Ok(SacParams {
            normal_neighbours: self.normal_neighbours.min(i32::MAX as usize) as i32,
            normal_distance_weight: self.normal_distance_weight as f32,
            distance_threshold: self.distance_threshold_m as f32,
            radius_min: lo as f32,
            radius_max: hi as f32,
            max_iterations: self.max_iterations.min(i32::MAX as usize) as i32,
        })
    }

    fn enough(&self, n: usize) -> bool {
        n >= self.min_points.max(self.normal_neighbours + 1)
    }
}

/// Where the ends of a cylinder lie along its axis, from the sorted axial coordinates `s` of
/// points sampled on its surface. The extremes are fragile (one stray point moves them), so
/// each end is extrapolated from a quantile: with the local density ρ of points near that
/// end, the end lies (k + ½)/ρ beyond the k-th point (a grid of pixels with a random phase
/// starts on average half a spacing inside the true end). `end_quantile` is k/N.
pub fn axial_extent(sorted: &[f64], end_quantile: f64) -> Option<(f64, f64)> {
    let n = sorted.len();
    if n < 20 {
        return None;
    }
    let k = ((end_quantile.clamp(0.0, 0.2) * n as f64).floor() as usize).min(n / 4);
    let m = (n / 10).max(5);
    let lo_span = sorted[k + m] - sorted[k];
    let hi_span = sorted[n - 1 - k] - sorted[n - 1 - k - m];
    if !(lo_span > 0.0 && hi_span > 0.0) {
        return None;
    }
    let lo = sorted[k] - (k as f64 + 0.5) * lo_span / m as f64;
    let hi = sorted[n - 1 - k] + (k as f64 + 0.5) * hi_span / m as f64;
    Some((lo, hi))
}

/// Settings of a cylinder measurement: PCL's sample consensus for the model, then the
/// geometric refinement and the extent measured here.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderSettings {
    /// PCL's normals and RANSAC.
    pub sac: SacSettings,
    /// Voxel side (m) of the subsampling before PCL sees the points; 0 = none. Averaging the
    /// points of each voxel smooths the depth noise (and its disparity terraces) that spoil
    /// normals, and makes RANSAC converge sooner. Refinement and extent use every point.
    pub voxel_m: f64,
    /// Gauss-Newton iterations of the geometric refinement; 0 keeps PCL's model.
    pub refine_iterations: usize,
    /// Quantile of the inliers' axial positions each end is extrapolated from.
    pub end_quantile: f64,
}

impl Default for CylinderSettings {
    fn default() -> Self {
        Self {
            sac: SacSettings::default(),
            voxel_m: 0.004,
            refine_iterations: 10,
            end_quantile: 0.02,
        }
    }
}

/// A cylinder's axis (a point on it and the unit direction) and radius.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Model {
    origin: Vector3<f64>,
    axis: Vector3<f64>,
    radius: f64,
}

impl Model {
    /// Signed distance of `p` from the surface, and its coordinate along the axis.
    fn residual(&self, p: &Vector3<f64>) -> (f64, f64) {
        let d = p - self.origin;
        let along = d.dot(&self.axis);
        ((d - self.axis * along).norm() - self.radius, along)
    }

    /// The model moved by `delta` = (two shifts of the axis across itself, two tilts of the
    /// axis, a change of radius) in the frame (`e1`, `e2`) perpendicular to the axis.
    fn moved(&self, delta: &[f64; 5], e1: &Vector3<f64>, e2: &Vector3<f64>) -> Model {
        Model {
            origin: self.origin + e1 * delta[0] + e2 * delta[1],
            axis: (self.axis + e1 * delta[2] + e2 * delta[3]).normalize(),
            radius: self.radius + delta[4],
        }
    }
}

fn to_vector(p: &[f32; 3]) -> Vector3<f64> {
    Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
}

/// Gauss-Newton (with a small Levenberg damping) on the points' geometric distances from the
/// surface, over the points within `threshold` of it. PCL refines its RANSAC model with
/// squared distances minus r² (an algebraic fit), which on a half-visible cylinder with
/// Kinect noise pulls the radius in by about 3 % (0.6-0.8 mm on the seed's 2.5 cm rods); the
/// geometric fit does not.
fn refine(model: Model, points: &[Vector3<f64>], threshold: f64, iterations: usize) -> Model {
    let mut model = model;
    for _ in 0..iterations {
        let helper = if model.axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = model.axis.cross(&helper).normalize();
        let e2 = model.axis.cross(&e1);
        let support: Vec<&Vector3<f64>> = points
            .iter()
            .filter(|p| model.residual(p).0.abs() <= threshold)
            .collect();
        if support.len() < 10 {
            break;
        }
        let mut jtj = nalgebra::Matrix5::<f64>::zeros();
        let mut jtr = nalgebra::Vector5::<f64>::zeros();
        let step = 1e-6;
        for p in &support {
            let (r0, _) = model.residual(p);
            let mut row = nalgebra::Vector5::<f64>::zeros();
            for k in 0..5 {
                let mut delta = [0.0; 5];
                delta[k] = step;
                row[k] = (model.moved(&delta, &e1, &e2).residual(p).0 - r0) / step;
            }
            jtj += row * row.transpose();
            jtr += row * r0;
        }
        for k in 0..5 {
            jtj[(k, k)] *= 1.0 + 1e-6;
        }
        let Some(solution) = jtj.cholesky().map(|c| c.solve(&(-jtr))) else {
            break;
        };
        let delta = [
            solution[0],
            solution[1],
            solution[2],
            solution[3],
            solution[4],
        ];
        if delta.iter().any(|d| !d.is_finite()) {
            break;
        }
        model = model.moved(&delta, &e1, &e2);
        if delta.iter().map(|d| d.abs()).fold(0.0, f64::max) < 1e-7 {
            break;
        }
    }
    model
}

/// The centroid of the points in each occupied voxel of side `side_m` (0 = the points as
/// they are), in first-seen order so the result does not depend on hashing.
pub fn voxel_subsample(points: &[[f32; 3]], side_m: f64) -> Vec<[f32; 3]> {
    if side_m.is_nan() || side_m <= 0.0 {
        return points.to_vec();
    }
    let mut slots: std::collections::HashMap<(i64, i64, i64), usize> =
        std::collections::HashMap::new();
    let mut sums: Vec<([f64; 3], usize)> = Vec::new();
    for p in points {
        let key = (
            (f64::from(p[0]) / side_m).floor() as i64,
            (f64::from(p[1]) / side_m).floor() as i64,
            (f64::from(p[2]) / side_m).floor() as i64,
        );
        let slot = *slots.entry(key).or_insert_with(|| {
            sums.push(([0.0; 3], 0));
            sums.len() - 1
        });
        let (sum, count) = &mut sums[slot];
        for k in 0..3 {
            sum[k] += f64::from(p[k]);
        }
        *count += 1;
    }
    sums.into_iter()
        .map(|(s, n)| {
            let n = n as f64;
            [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32]
        })
        .collect()
}

/// Fits one cylinder to `points` (metres; non-finite points are skipped). `Ok(None)` when there
/// are too few points or RANSAC finds no cylinder within the radius limits.
pub fn fit_cylinder(
    points: &[[f32; 3]],
    settings: &CylinderSettings,
) -> Result<Option<CylinderFit>, VisionError> {
    let params = settings.sac.raw()?;
    let all: Vec<[f32; 3]> = points
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    // Voxel centroids of finite points are finite: PCL gets them as they are.
    let xyz: Vec<f32> = voxel_subsample(&all, settings.voxel_m)
        .into_iter()
        .flatten()
        .collect();
    let n = xyz.len() / 3;
    if !settings.sac.enough(n) {
        return Ok(None);
    }
    let mut raw = RawCylinder::default();
    // SAFETY: `xyz` holds 3n floats, the mask n bytes and the error buffer ERROR_LEN bytes;
    // the bridge reads and writes only within them and catches every C++ exception.
    let found = run_sac(n, |mask, error| unsafe {
        perceive_pcl_fit_cylinder(xyz.as_ptr(), n, &params, &mut raw, mask, error, ERROR_LEN)
    })?;
    if found.is_none() {
        return Ok(None);
    }
    let Some(axis) = to_vector(&raw.axis_direction).try_normalize(1e-9) else {
        return Ok(None);
    };
    let pcl_model = Model {
        origin: to_vector(&raw.axis_point),
        axis,
        radius: f64::from(raw.radius),
    };
    if !(pcl_model.radius.is_finite() && pcl_model.origin.iter().all(|c| c.is_finite())) {
        return Ok(None);
    }
    let threshold = settings.sac.distance_threshold_m;
    let points: Vec<Vector3<f64>> = all.iter().map(to_vector).collect();
    let model = refine(pcl_model, &points, threshold, settings.refine_iterations);
    let (lo_r, hi_r) = settings.sac.radius_range_m;
    if !(model.radius.is_finite() && model.radius >= lo_r && model.radius <= hi_r) {
        return Ok(None);
    }
    // The support is every point within the inlier distance of the surface (PCL's own
    // inliers also weigh each point's normal, which noisy depth spoils).
    let mut s: Vec<f64> = points
        .iter()
        .filter_map(|p| {
            let (distance, along) = model.residual(p);
            (distance.abs() <= threshold).then_some(along)
        })
        .collect();
    s.sort_by(f64::total_cmp);
    let Some((lo, hi)) = axial_extent(&s, settings.end_quantile) else {
        return Ok(None);
    };
    let centre = model.origin + model.axis * (0.5 * (lo + hi));
    Ok(Some(CylinderFit {
        axis: model.axis.into(),
        centre: centre.into(),
        radius_m: model.radius,
        length_m: hi - lo,
        inliers: s.len(),
        points: points.len(),
    }))
}

/// A plane's coefficients (a, b, c, d of a·x + b·y + c·z + d = 0) and, per point, whether it
/// lies on it.
pub type PlaneFit = ([f64; 4], Vec<bool>);

/// The dominant plane a·x + b·y + c·z + d = 0 of `points` and which points lie on it (indices
/// into `points`); `Ok(None)` when none is found.
pub fn fit_plane(
    points: &[[f32; 3]],
    settings: &SacSettings,
) -> Result<Option<PlaneFit>, VisionError> {
    let params = settings.raw()?;
    let (xyz, index) = finite_points(points);
    let n = index.len();
    if !settings.enough(n) {
        return Ok(None);
    }
    let mut plane = [0f32; 4];
    // SAFETY: as in `fit_cylinder`; `plane` holds the 4 floats the bridge writes.
    let found = run_sac(n, |mask, error| unsafe {
        perceive_pcl_fit_plane(
            xyz.as_ptr(),
            n,
            &params,
            plane.as_mut_ptr(),
            mask,
            error,
            ERROR_LEN,
        )
    })?;
    let Some(mask) = found else {
        return Ok(None);
    };
    let mut on_plane = vec![false; points.len()];
    for (&i, &m) in index.iter().zip(&mask) {
        on_plane[i] = m != 0;
    }
    Ok(Some((plane.map(f64::from), on_plane)))
}

/// Euclidean clusters of `points` (neighbours closer than `tolerance_m` join), largest first,
/// each at least `min_size` points, as indices into `points`.
pub fn euclidean_clusters(
    points: &[[f32; 3]],
    tolerance_m: f64,
    min_size: usize,
) -> Result<Vec<Vec<usize>>, VisionError> {
    if !(tolerance_m.is_finite() && tolerance_m > 0.0) || min_size == 0 {
        return Err(VisionError::Settings(format!(
            "cluster tolerance {tolerance_m} m and minimum size {min_size} must be positive"
        )));
    }
    let (xyz, index) = finite_points(points);
    let n = index.len();
    let mut labels = vec![-1i32; n];
    let mut error = [0 as c_char; ERROR_LEN];
    // SAFETY: `labels` holds n ints; see `fit_cylinder`.
    let count = unsafe {
        perceive_pcl_euclidean_clusters(
            xyz.as_ptr(),
            n,
            tolerance_m as f32,
            min_size.min(i32::MAX as usize) as i32,
            labels.as_mut_ptr(),
            error.as_mut_ptr(),
            ERROR_LEN,
        )
    };
    if count < 0 {
        return Err(VisionError::Pcl(error_text(&error)));
    }
    let mut clusters = vec![Vec::new(); count as usize];
    for (&i, &label) in index.iter().zip(&labels) {
        if label >= 0 {
            clusters[label as usize].push(i);
        }
    }
    clusters.sort_by_key(|c| std::cmp::Reverse(c.len()));
    Ok(clusters)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The half of a cylinder facing the camera at the origin, with ±1 mm noise.
    fn half_cylinder(radius: f64, length: f64, n: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let s = rng.random_range(-0.5 * length..0.5 * length);
                let a = rng.random_range(-1.4..1.4f64);
                let r = radius + rng.random_range(-0.001..0.001);
                // Axis along x at z = 1 m; the visible side faces −z.
                [s as f32, (r * a.sin()) as f32, (1.0 - r * a.cos()) as f32]
            })
            .collect()
    }

    #[test]
    fn pcl_recovers_a_cylinder_radius_and_length() {
        let mut points = half_cylinder(0.025, 0.23, 3000, 1);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..150 {
            points.push([
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(0.8..1.3),
            ]);
        }
        let fit = fit_cylinder(&points, &CylinderSettings::default())
            .expect("pcl")
            .expect("found");
        assert!((fit.radius_m - 0.025).abs() < 0.0015, "{fit:?}");
        assert!((fit.length_m - 0.23).abs() < 0.005, "{fit:?}");
        assert!(fit.axis[0].abs() > 0.999, "{fit:?}");
        assert!(fit.inliers > 2500 && fit.inliers <= 3150, "{fit:?}");
    }

    #[test]
    fn too_few_or_degenerate_points_find_no_cylinder() {
        let few = half_cylinder(0.025, 0.2, 10, 3);
        assert!(fit_cylinder(&few, &CylinderSettings::default())
            .expect("no error")
            .is_none());
        let nan = vec![[f32::NAN; 3]; 500];
        assert!(fit_cylinder(&nan, &CylinderSettings::default())
            .expect("no error")
            .is_none());
        let line: Vec<[f32; 3]> = (0..300).map(|i| [i as f32 * 1e-3, 0.0, 1.0]).collect();
        assert!(fit_cylinder(&line, &CylinderSettings::default())
            .expect("no error")
            .is_none());
    }

    #[test]
    fn bad_settings_are_named() {
        let mut settings = CylinderSettings::default();
        settings.sac.radius_range_m = (0.1, 0.01);
        let err = fit_cylinder(&half_cylinder(0.02, 0.2, 200, 4), &settings)
            .expect_err("bad radius range");
        assert!(err.to_string().contains("radius_range_m"), "{err}");
    }

    #[test]
    fn planes_and_clusters() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut points: Vec<[f32; 3]> = (0..2000)
            .map(|_| [rng.random_range(-0.5..0.5), 0.3, rng.random_range(0.8..1.6)])
            .collect();
        points.extend(half_cylinder(0.03, 0.1, 800, 6));
        let (plane, on) = fit_plane(&points, &SacSettings::default())
            .expect("pcl")
            .expect("plane");
        assert!(plane[1].abs() > 0.99, "{plane:?}");
        assert!(on[..2000].iter().filter(|&&b| b).count() > 1900);
        let rest: Vec<[f32; 3]> = points
            .iter()
            .zip(&on)
            .filter(|(_, &b)| !b)
            .map(|(p, _)| *p)
            .collect();
        let clusters = euclidean_clusters(&rest, 0.02, 50).expect("pcl");
        assert_eq!(clusters.len(), 1);
        assert!(clusters[0].len() > 700);
    }

    #[test]
    fn voxels_average_their_points_in_a_fixed_order() {
        let points = [[0.001, 0.001, 1.0], [0.003, 0.003, 1.0], [0.5, 0.0, 1.0]];
        let out = voxel_subsample(&points, 0.01);
        assert_eq!(out.len(), 2);
        assert!((out[0][0] - 0.002).abs() < 1e-7);
        assert_eq!(out[1], [0.5, 0.0, 1.0]);
    }

    #[test]
    fn extent_of_a_uniform_grid_is_its_span() {
        // Points every 2 mm from 0.001 to 0.229 on a 0.23 m rod: the ends are recovered.
        let s: Vec<f64> = (0..115).map(|i| 0.001 + 0.002 * i as f64).collect();
        let (lo, hi) = axial_extent(&s, 0.02).expect("enough");
        assert!(lo.abs() < 1e-9 && (hi - 0.23).abs() < 1e-9, "{lo} {hi}");
    }
}
