// The peer of `cargo bench --bench vision`: the rod measurement a PCL user would write in C++,
// after PCL's "Cylinder model segmentation" tutorial, with OpenCV for the red mask. One frame
// (colour PNG + 16-bit depth PNG in millimetres, Kinect intrinsics) is measured REPEATS times on
// one thread; prints one JSON line with the median time and the measured radius and length.
//
// usage: rod_measure COLOR.png DEPTH.png REPEATS
// build: g++ -O3 -std=c++17 rod_measure.cpp $(pkg-config --cflags --libs opencv4 pcl_segmentation pcl_features eigen3)

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/ModelCoefficients.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>

struct Result {
  double radius = 0, length = 0;
  size_t points = 0, inliers = 0;
};

static Result measure(const cv::Mat& bgr, const cv::Mat& depth_mm) {
  const double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  cv::Mat hsv, low, high, red;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(0, 120, 70), cv::Scalar(10, 255, 255), low);
  cv::inRange(hsv, cv::Scalar(170, 120, 70), cv::Scalar(180, 255, 255), high);
  cv::bitwise_or(low, high, red);
  cv::morphologyEx(red, red, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  cv::morphologyEx(red, red, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  cv::Mat labels, stats, centroids;
  int n = cv::connectedComponentsWithStats(red, labels, stats, centroids, 8, CV_32S);
  int best = -1, best_area = 0;
  for (int i = 1; i < n; ++i) {
    int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area > best_area) best = i, best_area = area;
  }
  Result r;
  if (best < 0) return r;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (int v = 0; v < depth_mm.rows; ++v) {
    for (int u = 0; u < depth_mm.cols; ++u) {
      uint16_t d = depth_mm.at<uint16_t>(v, u);
      if (d == 0 || labels.at<int>(v, u) != best) continue;
      float z = d / 1000.0f;
      cloud->push_back(pcl::PointXYZ((u - cx) * z / fx, (v - cy) * z / fy, z));
    }
  }
  r.points = cloud->size();
  // The tutorial's recipe: normals from 50 neighbours, then SACSegmentationFromNormals with
  // a cylinder model, normal weight 0.1 and 10,000 RANSAC iterations (threshold and radius
  // limits set for a 2.5 cm rod instead of the tutorial's mug).
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  ne.setSearchMethod(tree);
  ne.setInputCloud(cloud);
  ne.setKSearch(50);
  ne.compute(*normals);
  pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_CYLINDER);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setNormalDistanceWeight(0.1);
  seg.setMaxIterations(10000);
  seg.setDistanceThreshold(0.005);
  seg.setRadiusLimits(0.01, 0.1);
  seg.setInputCloud(cloud);
  seg.setInputNormals(normals);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients c;
  seg.segment(inliers, c);
  if (inliers.indices.empty() || c.values.size() != 7) return r;
  Eigen::Vector3f o(c.values[0], c.values[1], c.values[2]);
  Eigen::Vector3f a = Eigen::Vector3f(c.values[3], c.values[4], c.values[5]).normalized();
  float lo = std::numeric_limits<float>::max(), hi = -lo;
  for (int i : inliers.indices) {
    float s = ((*cloud)[i].getVector3fMap() - o).dot(a);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  r.radius = c.values[6];
  r.length = hi - lo;
  r.inliers = inliers.indices.size();
  return r;
}

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s COLOR.png DEPTH.png REPEATS\n", argv[0]);
    return 2;
  }
  cv::setNumThreads(1);
  cv::Mat bgr = cv::imread(argv[1], cv::IMREAD_COLOR);
  cv::Mat depth = cv::imread(argv[2], cv::IMREAD_ANYDEPTH);
  if (bgr.empty() || depth.empty() || depth.type() != CV_16UC1 || bgr.size() != depth.size()) {
    std::fprintf(stderr, "cannot read a colour PNG and a 16-bit depth PNG of one size\n");
    return 1;
  }
  int repeats = std::max(1, std::atoi(argv[3]));
  std::vector<double> ms;
  Result r;
  for (int i = 0; i < repeats; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    r = measure(bgr, depth);
    auto t1 = std::chrono::steady_clock::now();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf(
      "{\"peer\": \"OpenCV 4.6 + PCL 1.13 C++ (PCL cylinder tutorial recipe)\", \"threads\": 1, "
      "\"repeats\": %d, \"median_ms\": %.3f, \"min_ms\": %.3f, \"radius_m\": %.5f, "
      "\"length_m\": %.5f, \"points\": %zu, \"inliers\": %zu}\n",
      repeats, ms[ms.size() / 2], ms[0], r.radius, r.length, r.points, r.inliers);
  return 0;
}
