#include "engine/preprocess/mean_curvature.h"

#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>

#include "engine/preprocess/local_quadric.h"

namespace symscan {

Status MeanCurvatureOptions::Validate() const {
  if (k_neighbors < 6 || k_neighbors > 1000) return InvalidArgumentError("MeanCurvatureOptions.k_neighbors must be in [6, 1000]");
  if (!(sigma > 0) || !std::isfinite(sigma)) return InvalidArgumentError("MeanCurvatureOptions.sigma must be > 0");
  return Status::Ok();
}

namespace {

template <class Neighbours>
StatusOr<std::vector<float>> Estimate(const PointCloud& cloud, Neighbours&& neighbours, const MeanCurvatureOptions& options,
                                      Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("EstimateMeanCurvature: the cloud has no normals");
  const std::size_t n = cloud.size();
  std::vector<float> h(n, 0.0f);
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      neighbours(i, static_cast<std::size_t>(options.k_neighbors), nb);
      const LocalQuadric q = FitLocalQuadric(cloud.positions, nb, cloud.positions[i].cast<double>(),
                                             cloud.normals[i].cast<double>(), options.sigma);
      if (q.ok) h[i] = static_cast<float>(q.mean_curvature);
    }
    const std::size_t d = done.fetch_add(r.size()) + r.size();
    if (progress.was_interrupted(static_cast<int>(100 * d / n))) stopped = true;
  });
  if (stopped) return CancelledError("EstimateMeanCurvature: cancelled");
  return h;
}

}  // namespace

StatusOr<std::vector<float>> EstimateMeanCurvature(const PointCloud& cloud, const KdTree& tree,
                                                   const MeanCurvatureOptions& options, Progress& progress) {
  return Estimate(cloud, [&](std::size_t i, std::size_t k, std::vector<Neighbor>& nb) { tree.Knn(cloud.positions[i], k, nb); },
                  options, progress);
}

StatusOr<std::vector<float>> EstimateMeanCurvature(const PointCloud& cloud, const NeighborTable& table,
                                                   const MeanCurvatureOptions& options, Progress& progress) {
  if (table.size() != cloud.size()) return InvalidArgumentError("EstimateMeanCurvature: the neighbour table is not the cloud's");
  if (table.k() < static_cast<std::size_t>(options.k_neighbors)) return InvalidArgumentError("EstimateMeanCurvature: the neighbour table has fewer than k_neighbors");
  return Estimate(cloud, [&](std::size_t i, std::size_t k, std::vector<Neighbor>& nb) { table.Get(i, k, nb); }, options, progress);
}

}  // namespace symscan
