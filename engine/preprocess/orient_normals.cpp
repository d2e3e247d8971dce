#include "engine/preprocess/orient_normals.h"

#include <atomic>
#include <cmath>
#include <queue>

#include <tbb/parallel_for.h>

namespace symscan {

Status NormalOrientationOptions::Validate() const {
  if (k_neighbors < 2 || k_neighbors > 64) return InvalidArgumentError("NormalOrientationOptions.k_neighbors must be in [2, 64]");
  if (scanner_position && !scanner_position->allFinite()) return InvalidArgumentError("NormalOrientationOptions.scanner_position is not finite");
  return Status::Ok();
}

StatusOr<std::vector<Eigen::Vector3f>> OrientNormals(const PointCloud& cloud, const KdTree& tree,
                                                     std::vector<Eigen::Vector3f> normals,
                                                     const NormalOrientationOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = cloud.size();
  if (normals.size() != n) return InvalidArgumentError("OrientNormals: normals and cloud differ in size");
  if (options.scanner_position) {
    const Eigen::Vector3f s = options.scanner_position->cast<float>();
    for (std::size_t i = 0; i < n; ++i)
      if (normals[i].dot(s - cloud.positions[i]) < 0) normals[i] = -normals[i];
    return normals;
  }
  const int k = options.k_neighbors;
  std::vector<std::uint32_t> graph(n * static_cast<std::size_t>(k), UINT32_MAX);
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    if (stopped) return;
    std::vector<Neighbor> nb;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      tree.Knn(cloud.positions[i], static_cast<std::size_t>(k + 1), nb);
      int c = 0;
      for (const auto& [j, d] : nb)
        if (j != i && c < k) graph[i * k + c++] = j;
    }
    if (progress.was_interrupted()) stopped = true;
  });
  if (stopped) return CancelledError("OrientNormals: cancelled");
  // Components in order of their highest point, so the seed rule is deterministic.
  std::vector<std::uint32_t> by_height(n);
  for (std::size_t i = 0; i < n; ++i) by_height[i] = static_cast<std::uint32_t>(i);
  std::sort(by_height.begin(), by_height.end(), [&](auto a, auto b) {
    return cloud.positions[a].z() != cloud.positions[b].z() ? cloud.positions[a].z() > cloud.positions[b].z() : a < b;
  });
  std::vector<char> visited(n, 0);
  using Item = std::pair<float, std::uint32_t>;  // (cost, node), min-heap on cost
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  std::vector<std::uint32_t> parent(n, UINT32_MAX);
  std::size_t done = 0;
  for (std::uint32_t seed : by_height) {
    if (visited[seed]) continue;
    if (normals[seed].z() < 0) normals[seed] = -normals[seed];
    visited[seed] = 1;
    heap.push({0.0f, seed});
    auto expand = [&](std::uint32_t i) {
      for (int c = 0; c < k; ++c) {
        const std::uint32_t j = graph[i * k + c];
        if (j == UINT32_MAX || visited[j]) continue;
        const float cost = 1.0f - std::fabs(normals[i].dot(normals[j]));
        parent[j] = i;
        heap.push({cost, j});
        (void)cost;
      }
    };
    // Prim-style: pop the cheapest frontier edge; a node takes its sign from the visited
    // neighbour most parallel to it.
    heap.pop();
    expand(seed);
    while (!heap.empty()) {
      const auto [cost, j] = heap.top();
      heap.pop();
      if (visited[j]) continue;
      std::uint32_t best = UINT32_MAX;
      float best_dot = -1;
      for (int c = 0; c < k; ++c) {
        const std::uint32_t m = graph[j * k + c];
        if (m == UINT32_MAX || !visited[m]) continue;
        const float d = std::fabs(normals[m].dot(normals[j]));
        if (d > best_dot) best_dot = d, best = m;
      }
      if (best == UINT32_MAX) best = parent[j];
      if (best != UINT32_MAX && normals[best].dot(normals[j]) < 0) normals[j] = -normals[j];
      visited[j] = 1;
      expand(j);
      if ((++done & 0xffff) == 0 && progress.was_interrupted(static_cast<int>(100 * done / n))) {
        return CancelledError("OrientNormals: cancelled");
      }
    }
  }
  return normals;
}

}  // namespace symscan
