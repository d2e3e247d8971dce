// PCL baselines for benchmarks; the only place the bench includes PCL headers.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace symscan::bench {

// pcl::NormalEstimationOMP with a KdTreeFLANN and setKSearch(k), `threads` OpenMP threads.
// Returns the normals (tree build included in the call, as for ours).
std::vector<Eigen::Vector3f> PclNormals(const std::vector<Eigen::Vector3f>& points, int k, int threads);

// One keypoint of a PCL detector: position and its strength (0 when the detector has none).
struct PclKeypoint {
  Eigen::Vector3f position;
  float response = 0;
};

// pcl::HarrisKeypoint3D (HARRIS response on the normals, radius `radius`, non-maximum
// suppression), strongest first.
std::vector<PclKeypoint> PclHarris3D(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                                     double radius, int threads);
// pcl::ISSKeypoint3D (salient radius `radius`, non-maximum radius radius / 2, PCL's default
// eigenvalue ratio thresholds 0.975), in PCL's order; ISS reports no strength.
std::vector<PclKeypoint> PclIss3D(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                                  double radius, int threads);

// pcl::SIFTKeypoint on the curvature of pcl::NormalEstimation (k = 16), as PCL's examples run it
// on point clouds without intensity: minimum scale `min_scale`, 6 octaves of 4 scales, contrast
// 0.0001. Each keypoint's scale is PCL's.
struct PclScaledKeypoint {
  Eigen::Vector3f position;
  float scale = 0;
};
std::vector<PclScaledKeypoint> PclSiftCurvature(const std::vector<Eigen::Vector3f>& points, double min_scale, int threads);

}  // namespace symscan::bench
