#include "engine/preprocess/estimate_normals.h"

#include <atomic>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

namespace symscan {

Status NormalEstimationOptions::Validate() const {
  if (k_neighbors < 3 || k_neighbors > 1000) return InvalidArgumentError("NormalEstimationOptions.k_neighbors must be in [3, 1000]");
  if (!(sigma > 0) || !std::isfinite(sigma)) return InvalidArgumentError("NormalEstimationOptions.sigma must be > 0");
  return Status::Ok();
}

namespace {

// `neighbours(i, k, out)`: the k nearest of point i, nearest first.
template <class Neighbours>
StatusOr<std::vector<Eigen::Vector3f>> Estimate(const PointCloud& cloud, Neighbours&& neighbours,
                                                const NormalEstimationOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = cloud.size();
  std::vector<Eigen::Vector3f> normals(n, Eigen::Vector3f::Zero());
  const float inv2s2 = static_cast<float>(1.0 / (2.0 * options.sigma * options.sigma));
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    if (stopped.load(std::memory_order_relaxed)) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3f& p = cloud.positions[i];
      neighbours(i, static_cast<std::size_t>(options.k_neighbors), nb);
      // Weighted covariance around the weighted mean, in coordinates relative to p
      // (float is accurate enough relative to p and much faster).
      float wsum = 0;
      Eigen::Vector3f mean = Eigen::Vector3f::Zero();
      Eigen::Matrix3f second = Eigen::Matrix3f::Zero();
      for (const auto& [j, d2] : nb) {
        const float w = std::exp(-d2 * inv2s2);
        const Eigen::Vector3f q = cloud.positions[j] - p;
        wsum += w;
        mean += w * q;
        second.noalias() += w * q * q.transpose();
      }
      if (nb.size() < 3 || !(wsum > 0)) continue;
      mean /= wsum;
      const Eigen::Matrix3f cov = second / wsum - mean * mean.transpose();
      // The closed-form 3x3 solver loses accuracy in float for flat neighbourhoods.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov.cast<double>());
      Eigen::Vector3f nrm = es.eigenvectors().col(0).cast<float>();
      const float len = nrm.norm();
      if (len > 0 && std::isfinite(len)) normals[i] = nrm / len;
    }
    const std::size_t d = done.fetch_add(range.size()) + range.size();
    if (progress.was_interrupted(static_cast<int>(100 * d / n))) stopped = true;
  });
  if (stopped) return CancelledError("EstimateNormals: cancelled");
  return normals;
}

}  // namespace

StatusOr<std::vector<Eigen::Vector3f>> EstimateNormals(const PointCloud& cloud, const KdTree& tree,
                                                       const NormalEstimationOptions& options, Progress& progress) {
  return Estimate(cloud, [&](std::size_t i, std::size_t k, std::vector<Neighbor>& nb) { tree.Knn(cloud.positions[i], k, nb); },
                  options, progress);
}

StatusOr<std::vector<Eigen::Vector3f>> EstimateNormals(const PointCloud& cloud, const NeighborTable& table,
                                                       const NormalEstimationOptions& options, Progress& progress) {
  if (table.size() != cloud.size()) return InvalidArgumentError("EstimateNormals: the neighbour table is not the cloud's");
  if (table.k() < static_cast<std::size_t>(options.k_neighbors)) return InvalidArgumentError("EstimateNormals: the neighbour table has fewer than k_neighbors");
  return Estimate(cloud, [&](std::size_t i, std::size_t k, std::vector<Neighbor>& nb) { table.Get(i, k, nb); }, options, progress);
}

}  // namespace symscan
