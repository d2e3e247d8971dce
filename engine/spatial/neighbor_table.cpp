#include "engine/spatial/neighbor_table.h"

#include <atomic>
#include <string>

#include <tbb/parallel_for.h>

namespace symscan {

StatusOr<NeighborTable> NeighborTable::Build(const KdTree& tree, std::size_t k, Progress& progress) {
  if (k < 1 || k > 256) return InvalidArgumentError("NeighborTable: k must be in [1, 256], got " + std::to_string(k));
  NeighborTable t(tree.points(), k);
  const std::size_t n = tree.size();
  t.index_.assign(n * k, UINT32_MAX);
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped.load(std::memory_order_relaxed)) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      tree.Knn(tree.points()[i], k, nb);
      for (std::size_t c = 0; c < nb.size(); ++c) t.index_[i * k + c] = nb[c].first;
    }
    const std::size_t d = done.fetch_add(r.size()) + r.size();
    if (progress.was_interrupted(static_cast<int>(100 * d / n))) stopped = true;
  });
  if (stopped) return CancelledError("NeighborTable: cancelled");
  return t;
}

void NeighborTable::Get(std::size_t i, std::size_t k, std::vector<Neighbor>& out) const {
  out.clear();
  const std::size_t m = std::min(k, k_);
  const Eigen::Vector3f& p = (*points_)[i];
  for (std::size_t c = 0; c < m; ++c) {
    const std::uint32_t j = index_[i * k_ + c];
    if (j == UINT32_MAX) break;
    // As nanoflann sums it (query minus point, x then y then z), so the distances are the
    // tree's to the bit.
    const Eigen::Vector3f& q = (*points_)[j];
    float d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const float diff = p[a] - q[a];
      d2 += diff * diff;
    }
    out.emplace_back(j, d2);
  }
}

}  // namespace symscan
