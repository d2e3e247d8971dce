// PCL baselines for benchmarks; the only place the bench includes PCL headers.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace symscan::bench {

// pcl::NormalEstimationOMP with a KdTreeFLANN and setKSearch(k), `threads` OpenMP threads.
// Returns the normals (tree build included in the call, as for ours).
std::vector<Eigen::Vector3f> PclNormals(const std::vector<Eigen::Vector3f>& points, int k, int threads);

}  // namespace symscan::bench
