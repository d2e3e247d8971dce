#include "engine/symmetry/transform_constraint.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "engine/analysis/slippage.h"

namespace symscan {

double TransformConstraint(const PointCloud& cloud, const std::vector<std::uint32_t>& points, double cell,
                           std::size_t max_samples) {
  if (points.size() < 6 || !cloud.has_normals() || !(cell > 0)) return 0.0;
  // One point per cell, the first in `points` order.
  std::unordered_set<std::uint64_t> seen;
  std::vector<std::uint32_t> kept;
  const double inv = 1.0 / cell;
  for (std::uint32_t p : points) {
    const Eigen::Vector3f& x = cloud.positions[p];
    const auto c = [&](int a) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x[a] * inv)) & 0x1fffff); };
    if (seen.insert(c(0) | c(1) << 21 | c(2) << 42).second) kept.push_back(p);
  }
  if (kept.size() < 6) return 0.0;
  const std::size_t step = std::max<std::size_t>(1, kept.size() / std::max<std::size_t>(1, max_samples));
  std::vector<Eigen::Vector3d> pos, nor;
  for (std::size_t k = 0; k < kept.size(); k += step) {
    pos.push_back(cloud.positions[kept[k]].cast<double>());
    nor.push_back(cloud.normals[kept[k]].cast<double>());
  }
  return AnalyzeSlippage(pos, nor).RelativeEigenvalue(0);
}

}  // namespace symscan
