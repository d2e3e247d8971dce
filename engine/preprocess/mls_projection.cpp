#include "engine/preprocess/mls_projection.h"

#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>

#include "engine/preprocess/local_quadric.h"

namespace symscan {

Status MlsProjectionOptions::Validate() const {
  if (!(sigma > 0) || !std::isfinite(sigma)) return InvalidArgumentError("MlsProjectionOptions.sigma must be > 0");
  if (!(radius_sigmas >= 1 && radius_sigmas <= 5)) return InvalidArgumentError("MlsProjectionOptions.radius_sigmas must be in [1, 5]");
  return Status::Ok();
}

StatusOr<PointCloud> MlsProject(const PointCloud& cloud, const KdTree& tree, const MlsProjectionOptions& options,
                                Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  if (!cloud.has_normals()) return FailedPreconditionError("MlsProject: the cloud has no normals");
  PointCloud out = cloud;
  const std::size_t n = cloud.size();
  std::atomic<bool> stopped{false};
  std::atomic<std::size_t> done{0};
  const float radius = static_cast<float>(options.sigma * options.radius_sigmas);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      tree.Radius(cloud.positions[i], radius, nb);
      const Eigen::Vector3d p = cloud.positions[i].cast<double>();
      const Eigen::Vector3d nrm = cloud.normals[i].cast<double>();
      const LocalQuadric q = FitLocalQuadric(cloud.positions, nb, p, nrm, options.sigma);
      if (!q.ok || std::fabs(q.height) > radius) continue;
      out.positions[i] = (p + q.height * nrm).cast<float>();
      Eigen::Vector3d sn = q.surface_normal;
      if (sn.dot(nrm) < 0) sn = -sn;
      out.normals[i] = sn.cast<float>();
    }
    const std::size_t d = done.fetch_add(r.size()) + r.size();
    if (progress.was_interrupted(static_cast<int>(100 * d / n))) stopped = true;
  });
  if (stopped) return CancelledError("MlsProject: cancelled");
  return out;
}

}  // namespace symscan
