#include "engine/preprocess/smooth_normals.h"

#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>

namespace symscan {

Status NormalSmoothingOptions::Validate() const {
  if (!(sigma > 0) || !std::isfinite(sigma)) return InvalidArgumentError("NormalSmoothingOptions.sigma must be > 0");
  if (max_neighbors < 4 || max_neighbors > 1000) return InvalidArgumentError("NormalSmoothingOptions.max_neighbors must be in [4, 1000]");
  if (!(max_angle_deg > 0 && max_angle_deg <= 90)) return InvalidArgumentError("NormalSmoothingOptions.max_angle_deg must be in (0, 90]");
  return Status::Ok();
}

StatusOr<std::vector<Eigen::Vector3f>> SmoothNormals(const PointCloud& cloud, const KdTree& tree,
                                                     const NormalSmoothingOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("SmoothNormals: the cloud has no normals");
  const std::size_t n = cloud.size();
  std::vector<Eigen::Vector3f> out(n);
  const float inv2s2 = static_cast<float>(1.0 / (2.0 * options.sigma * options.sigma));
  const float r2max = static_cast<float>(4.0 * options.sigma * options.sigma);
  // |cos| below this leaves a neighbour out; at 90 deg every neighbour counts.
  const float min_abs_cos = options.max_angle_deg >= 90 ? -1.0f : static_cast<float>(std::cos(options.max_angle_deg * 3.14159265358979 / 180.0));
  std::atomic<bool> stopped{false};
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      tree.Knn(cloud.positions[i], static_cast<std::size_t>(options.max_neighbors), nb);
      const Eigen::Vector3f& ni = cloud.normals[i];
      Eigen::Vector3f acc = Eigen::Vector3f::Zero();
      for (const auto& [j, d2] : nb) {
        if (d2 > r2max) continue;
        const Eigen::Vector3f& nj = cloud.normals[j];
        const float c = nj.dot(ni);
        if (std::abs(c) < min_abs_cos) continue;
        const float w = std::exp(-d2 * inv2s2);
        acc += (c < 0 ? -w : w) * nj;  // robust to local orientation flips
      }
      const float len = acc.norm();
      out[i] = len > 0 ? Eigen::Vector3f(acc / len) : ni;
    }
    const std::size_t d = done.fetch_add(r.size()) + r.size();
    if (progress.was_interrupted(static_cast<int>(100 * d / n))) stopped = true;
  });
  if (stopped) return CancelledError("SmoothNormals: cancelled");
  return out;
}

}  // namespace symscan
