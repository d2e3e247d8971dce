#include "tests/support/reference_poisson_disc.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

namespace symscan::testing {

std::vector<std::uint32_t> ReferencePoissonDisc(const std::vector<Eigen::Vector3f>& points, double radius,
                                                std::uint64_t seed) {
  std::vector<std::uint32_t> order(points.size());
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  const double inv = 1.0 / radius;
  const float r2 = static_cast<float>(radius * radius);
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x) & 0x1fffff) << 42 | (static_cast<std::uint64_t>(y) & 0x1fffff) << 21 |
           (static_cast<std::uint64_t>(z) & 0x1fffff);
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  grid.reserve(points.size() / 4 + 16);
  std::vector<std::uint32_t> kept;
  for (std::uint32_t i : order) {
    const Eigen::Vector3f& p = points[i];
    const auto cx = static_cast<std::int64_t>(std::floor(p.x() * inv));
    const auto cy = static_cast<std::int64_t>(std::floor(p.y() * inv));
    const auto cz = static_cast<std::int64_t>(std::floor(p.z() * inv));
    bool free = true;
    for (int d = 0; d < 27 && free; ++d) {
      auto it = grid.find(key(cx + d % 3 - 1, cy + d / 3 % 3 - 1, cz + d / 9 - 1));
      if (it == grid.end()) continue;
      for (std::uint32_t j : it->second) {
        if ((points[j] - p).squaredNorm() < r2) {
          free = false;
          break;
        }
      }
    }
    if (!free) continue;
    grid[key(cx, cy, cz)].push_back(i);
    kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace symscan::testing
