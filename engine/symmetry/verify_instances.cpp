#include "engine/symmetry/verify_instances.h"

#include <algorithm>
#include <cmath>

namespace symscan {

Status InstanceVerificationOptions::Validate() const {
  if (!(tolerance_res > 0) || !std::isfinite(tolerance_res))
    return InvalidArgumentError("InstanceVerificationOptions.tolerance_res must be > 0");
  if (!(min_landing >= 0 && min_landing <= 1))
    return InvalidArgumentError("InstanceVerificationOptions.min_landing must be in [0, 1]");
  if (samples < 8) return InvalidArgumentError("InstanceVerificationOptions.samples must be >= 8");
  if (!(max_support_share > 0 && max_support_share <= 1))
    return InvalidArgumentError("InstanceVerificationOptions.max_support_share must be in (0, 1]");
  return Status::Ok();
}

double LandingShare(const PointCloud& cloud, const KdTree& tree, const std::vector<std::uint32_t>& points,
                    const RigidTransform& t, double tolerance, std::size_t samples) {
  if (points.empty() || samples == 0) return 0;
  const std::size_t step = std::max<std::size_t>(1, points.size() / samples);
  std::vector<Neighbor> nb;
  std::size_t tested = 0, landed = 0;
  for (std::size_t k = 0; k < points.size() && tested < samples; k += step, ++tested) {
    tree.Knn(t.Apply(cloud.positions[points[k]].cast<double>()).cast<float>(), 1, nb, static_cast<float>(tolerance));
    landed += !nb.empty();
  }
  return tested > 0 ? static_cast<double>(landed) / static_cast<double>(tested) : 0;
}

}  // namespace symscan
