#include "engine/core/point_cloud.h"

namespace symscan {

Bounds ComputeBounds(const std::vector<Eigen::Vector3f>& positions) {
  Bounds b;
  for (const auto& p : positions) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

}  // namespace symscan
