#include "engine/spatial/morton_order.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <tbb/parallel_sort.h>

namespace symscan {
namespace {

std::uint64_t Spread(std::uint64_t v) {  // 21 bits -> every third bit
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

}  // namespace

std::vector<std::uint32_t> MortonOrder(const std::vector<Eigen::Vector3f>& points, double cell) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f);
  for (const auto& p : points) lo = lo.cwiseMin(p);
  const double inv = 1.0 / cell;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f d = points[i] - lo;
    const auto q = [&](float x) { return static_cast<std::uint64_t>(std::clamp(std::floor(x * inv), 0.0, 2097151.0)); };
    keys[i] = {Spread(q(d.x())) | (Spread(q(d.y())) << 1) | (Spread(q(d.z())) << 2), static_cast<std::uint32_t>(i)};
  }
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<std::uint32_t> order(points.size());
  for (std::size_t i = 0; i < keys.size(); ++i) order[i] = keys[i].second;
  return order;
}

}  // namespace symscan
