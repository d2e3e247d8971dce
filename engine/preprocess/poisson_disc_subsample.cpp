#include "engine/preprocess/poisson_disc_subsample.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

namespace symscan {

Status PoissonDiscOptions::Validate() const {
  if (!(radius > 0) || !std::isfinite(radius)) return InvalidArgumentError("PoissonDiscOptions.radius must be > 0");
  return Status::Ok();
}

StatusOr<std::vector<std::uint32_t>> PoissonDiscSubsample(const std::vector<Eigen::Vector3f>& points,
                                                          const PoissonDiscOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = points.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 rng(options.seed);
  std::shuffle(order.begin(), order.end(), rng);
  const double inv = 1.0 / options.radius;
  const float r2 = static_cast<float>(options.radius * options.radius);
  auto cell_of = [&](const Eigen::Vector3f& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() * inv)), static_cast<int>(std::floor(p.y() * inv)),
                           static_cast<int>(std::floor(p.z() * inv)));
  };
  auto key = [](int x, int y, int z) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x) & 0x1fffff) << 42) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(y) & 0x1fffff) << 21) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(z) & 0x1fffff));
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  grid.reserve(n / 4 + 16);
  std::vector<std::uint32_t> kept;
  for (std::size_t s = 0; s < n; ++s) {
    if ((s & 0xffff) == 0 && progress.was_interrupted(static_cast<int>(100 * s / std::max<std::size_t>(1, n)))) {
      return CancelledError("PoissonDiscSubsample: cancelled");
    }
    const std::uint32_t i = order[s];
    const Eigen::Vector3f& p = points[i];
    const Eigen::Vector3i c = cell_of(p);
    bool ok = true;
    for (int dx = -1; dx <= 1 && ok; ++dx)
      for (int dy = -1; dy <= 1 && ok; ++dy)
        for (int dz = -1; dz <= 1 && ok; ++dz) {
          auto it = grid.find(key(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it == grid.end()) continue;
          for (std::uint32_t j : it->second)
            if ((points[j] - p).squaredNorm() < r2) {
              ok = false;
              break;
            }
        }
    if (!ok) continue;
    grid[key(c.x(), c.y(), c.z())].push_back(i);
    kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace symscan
