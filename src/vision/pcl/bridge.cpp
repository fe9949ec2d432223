// The PCL side of perceive's rod measurement (seed 5.2.4: "Using the Point Cloud Library, we
// extract the length and radius of the red cylindrical object"). Plain C entry points, called
// from src/vision/cylinder.rs; every PCL call is wrapped so that no C++ exception crosses into
// Rust. Mirrored structs are in cylinder.rs: keep the two in step.
//
// Sample consensus in PCL is seeded with a fixed value unless asked otherwise, so the same
// points give the same model.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <pcl/ModelCoefficients.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

extern "C" {

// What the cylinder fit is asked to do (seed Table 5.3 measurement; PCL's
// SACSegmentationFromNormals with SACMODEL_CYLINDER and RANSAC).
struct PerceiveSacParams {
  int32_t normal_neighbours;       // k of the k-nearest-neighbour normal estimate
  float normal_distance_weight;    // weight of the normal's angular distance
  float distance_threshold;        // inlier distance (m)
  float radius_min;                // radius limits (m); plane fits ignore them
  float radius_max;
  int32_t max_iterations;
};

// A fitted cylinder: a point on its axis, the unit axis, the radius, and how many points agree.
struct PerceiveCylinder {
  float axis_point[3];
  float axis_direction[3];
  float radius;
  int32_t inliers;
};

// Status codes: 0 = a model was found, 1 = none was found, 2 = bad arguments,
// 3 = PCL threw (the message is written to `error`).
enum { PERCEIVE_OK = 0, PERCEIVE_NOT_FOUND = 1, PERCEIVE_BAD_ARGS = 2, PERCEIVE_FAILED = 3 };

}  // extern "C"

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_cloud(const float* xyz, size_t n) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->points.resize(n);
  for (size_t i = 0; i < n; ++i) {
    cloud->points[i].x = xyz[3 * i];
    cloud->points[i].y = xyz[3 * i + 1];
    cloud->points[i].z = xyz[3 * i + 2];
  }
  cloud->width = static_cast<uint32_t>(n);
  cloud->height = 1;
  cloud->is_dense = true;
  return cloud;
}

pcl::PointCloud<pcl::Normal>::Ptr normals_of(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud,
                                             int k) {
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimate;
  estimate.setSearchMethod(tree);
  estimate.setInputCloud(cloud);
  estimate.setKSearch(k);
  // Normals point towards the camera at the origin (the optical frame).
  estimate.setViewPoint(0.0f, 0.0f, 0.0f);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  estimate.compute(*normals);
  return normals;
}

void write_error(const char* what, char* error, size_t error_len) {
  if (error == nullptr || error_len == 0) return;
  std::strncpy(error, what, error_len - 1);
  error[error_len - 1] = '\0';
}

// Runs SACSegmentationFromNormals with `model`; fills `coefficients` and `inlier_mask`.
int segment(const float* xyz, size_t n, const PerceiveSacParams* params, int model,
            pcl::ModelCoefficients& coefficients, uint8_t* inlier_mask) {
  auto cloud = to_cloud(xyz, n);
  auto normals = normals_of(cloud, params->normal_neighbours);
  pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(model);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setNormalDistanceWeight(params->normal_distance_weight);
  seg.setMaxIterations(params->max_iterations);
  seg.setDistanceThreshold(params->distance_threshold);
  if (model == pcl::SACMODEL_CYLINDER) {
    seg.setRadiusLimits(params->radius_min, params->radius_max);
  }
  seg.setInputCloud(cloud);
  seg.setInputNormals(normals);
  pcl::PointIndices inliers;
  seg.segment(inliers, coefficients);
  if (inliers.indices.empty()) return PERCEIVE_NOT_FOUND;
  std::memset(inlier_mask, 0, n);
  for (int i : inliers.indices) {
    if (i >= 0 && static_cast<size_t>(i) < n) inlier_mask[i] = 1;
  }
  return PERCEIVE_OK;
}

// Runs `body`, turning any C++ exception into `failed` with its message in `error`.
template <typename Body>
int guarded(char* error, size_t error_len, int failed, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    write_error(e.what(), error, error_len);
    return failed;
  } catch (...) {
    write_error("unknown C++ exception", error, error_len);
    return failed;
  }
}

bool valid_args(const float* xyz, size_t n, const PerceiveSacParams* params, const void* out,
                const uint8_t* mask) {
  return xyz != nullptr && params != nullptr && out != nullptr && mask != nullptr &&
         params->normal_neighbours >= 3 && static_cast<size_t>(params->normal_neighbours) < n &&
         params->max_iterations > 0 && params->distance_threshold > 0.0f;
}

}  // namespace

extern "C" {

// Fits one cylinder to `n` points (xyz interleaved, metres). `inlier_mask` (n bytes) gets 1 for
// each inlier.
int perceive_pcl_fit_cylinder(const float* xyz, size_t n, const PerceiveSacParams* params,
                              PerceiveCylinder* out, uint8_t* inlier_mask, char* error,
                              size_t error_len) {
  if (!valid_args(xyz, n, params, out, inlier_mask)) return PERCEIVE_BAD_ARGS;
  return guarded(error, error_len, PERCEIVE_FAILED, [&]() -> int {
    pcl::ModelCoefficients coefficients;
    int status = segment(xyz, n, params, pcl::SACMODEL_CYLINDER, coefficients, inlier_mask);
    if (status != PERCEIVE_OK) return status;
    if (coefficients.values.size() != 7) return PERCEIVE_NOT_FOUND;
    const auto& c = coefficients.values;
    for (int i = 0; i < 3; ++i) {
      out->axis_point[i] = c[i];
      out->axis_direction[i] = c[3 + i];
    }
    out->radius = c[6];
    int32_t count = 0;
    for (size_t i = 0; i < n; ++i) count += inlier_mask[i];
    out->inliers = count;
    return PERCEIVE_OK;
  });
}

// Fits the dominant plane (a x + b y + c z + d = 0, `plane` gets a, b, c, d) with normals, as
// PCL's cylinder-segmentation tutorial does for the table.
int perceive_pcl_fit_plane(const float* xyz, size_t n, const PerceiveSacParams* params,
                           float* plane, uint8_t* inlier_mask, char* error, size_t error_len) {
  if (!valid_args(xyz, n, params, plane, inlier_mask)) return PERCEIVE_BAD_ARGS;
  return guarded(error, error_len, PERCEIVE_FAILED, [&]() -> int {
    pcl::ModelCoefficients coefficients;
    int status =
        segment(xyz, n, params, pcl::SACMODEL_NORMAL_PLANE, coefficients, inlier_mask);
    if (status != PERCEIVE_OK) return status;
    if (coefficients.values.size() != 4) return PERCEIVE_NOT_FOUND;
    for (int i = 0; i < 4; ++i) plane[i] = coefficients.values[i];
    return PERCEIVE_OK;
  });
}

// Euclidean clusters (pcl::EuclideanClusterExtraction): `labels` (n) gets the cluster index,
// largest first, or -1 for points in no cluster of at least `min_size`. Returns the number of
// clusters, or a negative status.
int perceive_pcl_euclidean_clusters(const float* xyz, size_t n, float tolerance, int32_t min_size,
                                    int32_t* labels, char* error, size_t error_len) {
  if (xyz == nullptr || labels == nullptr || !(tolerance > 0.0f) || min_size < 1) {
    return -PERCEIVE_BAD_ARGS;
  }
  return guarded(error, error_len, -PERCEIVE_FAILED, [&]() -> int {
    for (size_t i = 0; i < n; ++i) labels[i] = -1;
    if (n == 0) return 0;
    auto cloud = to_cloud(xyz, n);
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extract;
    extract.setClusterTolerance(tolerance);
    extract.setMinClusterSize(min_size);
    extract.setMaxClusterSize(static_cast<int>(n));
    extract.setSearchMethod(tree);
    extract.setInputCloud(cloud);
    std::vector<pcl::PointIndices> clusters;
    extract.extract(clusters);
    for (size_t c = 0; c < clusters.size(); ++c) {
      for (int i : clusters[c].indices) {
        if (i >= 0 && static_cast<size_t>(i) < n) labels[i] = static_cast<int32_t>(c);
      }
    }
    return static_cast<int>(clusters.size());
  });
}

}  // extern "C"
