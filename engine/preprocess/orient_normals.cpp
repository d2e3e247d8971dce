#include "engine/preprocess/orient_normals.h"

#include <atomic>
#include <algorithm>
#include <cmath>
#include <queue>

#include <tbb/parallel_for.h>

namespace symscan {

namespace {

// The Prim-style walk (Hoppe et al.): from each unvisited seed in `order`, visit the frontier by
// the strongest edge first; a node takes its sign from its visited neighbour with the strongest
// edge (or, if its own edges reach none, from the node that reached it). `edges(i, visit)` calls
// visit(j, strength, agreement) for i's edges, agreement +1 or -1 between the unflipped nodes;
// `seed_sign(s)` starts a component; `on_visit(i)` sees every node as it is signed.
template <class Edges, class SeedSign, class OnVisit>
void WalkOrientation(const std::vector<std::uint32_t>& order, std::vector<signed char>& sign, Edges&& edges,
                     SeedSign&& seed_sign, OnVisit&& on_visit) {
  using Item = std::pair<double, std::uint32_t>;  // (-strength, node): min-heap
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  std::vector<std::uint32_t> parent(sign.size(), UINT32_MAX);
  std::vector<signed char> parent_agreement(sign.size(), 1);
  auto expand = [&](std::uint32_t i) {
    edges(i, [&](std::uint32_t j, double strength, int agreement) {
      if (sign[j] != 0) return;
      parent[j] = i;
      parent_agreement[j] = static_cast<signed char>(agreement);
      heap.push({-strength, j});
    });
  };
  for (std::uint32_t seed : order) {
    if (sign[seed] != 0) continue;
    sign[seed] = static_cast<signed char>(seed_sign(seed));
    on_visit(seed);
    expand(seed);
    while (!heap.empty()) {
      const std::uint32_t j = heap.top().second;
      heap.pop();
      if (sign[j] != 0) continue;
      double best = -1;
      int s = 0;
      edges(j, [&](std::uint32_t m, double strength, int agreement) {
        if (sign[m] != 0 && strength > best) best = strength, s = sign[m] * agreement;
      });
      if (s == 0) s = sign[parent[j]] * parent_agreement[j];
      sign[j] = static_cast<signed char>(s);
      on_visit(j);
      expand(j);
    }
  }
}

}  // namespace

Status NormalOrientationOptions::Validate() const {
  if (k_neighbors < 2 || k_neighbors > 64) return InvalidArgumentError("NormalOrientationOptions.k_neighbors must be in [2, 64]");
  if (block_points < 16) return InvalidArgumentError("NormalOrientationOptions.block_points must be >= 16");
  if (scanner_position && !scanner_position->allFinite()) return InvalidArgumentError("NormalOrientationOptions.scanner_position is not finite");
  return Status::Ok();
}

namespace {

// `neighbours(i, k, out)`: the k nearest of point i (itself included), nearest first.
template <class Neighbours>
StatusOr<std::vector<Eigen::Vector3f>> Orient(const PointCloud& cloud, Neighbours&& neighbours,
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
      neighbours(i, static_cast<std::size_t>(k + 1), nb);
      int c = 0;
      for (const auto& [j, d] : nb)
        if (j != i && c < k) graph[i * k + c++] = j;
    }
    if (progress.was_interrupted()) stopped = true;
  });
  if (stopped) return CancelledError("OrientNormals: cancelled");

  // 1. Each block's pieces, oriented by the walk over the block's own edges.
  const std::size_t block = options.block_points;
  const std::size_t blocks = (n + block - 1) / block;
  std::vector<std::uint32_t> piece(n);                  // block-local piece index, then global
  std::vector<std::vector<std::uint32_t>> seeds(blocks);  // per block: each piece's seed point
  std::atomic<std::size_t> blocks_done{0};
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t bi) {
    if (stopped) return;
    const std::uint32_t begin = static_cast<std::uint32_t>(bi * block);
    const std::uint32_t count = static_cast<std::uint32_t>(std::min(n, (bi + 1) * block) - begin);
    // Pieces in order of their highest point, so the seed rule is deterministic.
    std::vector<std::uint32_t> order(count);
    for (std::uint32_t i = 0; i < count; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](auto a, auto b) {
      const float za = cloud.positions[begin + a].z(), zb = cloud.positions[begin + b].z();
      return za != zb ? za > zb : a < b;
    });
    std::vector<signed char> sign(count, 0);
    std::vector<std::uint32_t> local_piece(count);
    std::uint32_t pieces = 0;
    auto edges = [&](std::uint32_t i, auto&& visit) {
      const Eigen::Vector3f& ni = normals[begin + i];
      for (int c = 0; c < k; ++c) {
        const std::uint32_t j = graph[(begin + i) * static_cast<std::size_t>(k) + c];
        if (j < begin || j >= begin + count) continue;
        const float d = ni.dot(normals[j]);
        visit(j - begin, std::fabs(d), d < 0 ? -1 : 1);
      }
    };
    WalkOrientation(order, sign, edges, [&](std::uint32_t seed) {
      seeds[bi].push_back(begin + seed);
      ++pieces;
      return normals[begin + seed].z() < 0 ? -1 : 1;
    }, [&](std::uint32_t node) { local_piece[node] = pieces - 1; });
    for (std::uint32_t i = 0; i < count; ++i) {
      if (sign[i] < 0) normals[begin + i] = -normals[begin + i];
      piece[begin + i] = local_piece[i];
    }
    if (progress.was_interrupted(static_cast<int>(50 * (blocks_done.fetch_add(1) + 1) / blocks))) stopped = true;
  });
  if (stopped) return CancelledError("OrientNormals: cancelled");
  if (blocks <= 1) return normals;
  std::vector<std::uint32_t> first_piece(blocks + 1, 0);
  for (std::size_t bi = 0; bi < blocks; ++bi) first_piece[bi + 1] = first_piece[bi] + static_cast<std::uint32_t>(seeds[bi].size());
  const std::uint32_t pieces = first_piece[blocks];
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) { piece[i] += first_piece[i / block]; });

  // 2. The piece graph: per pair of pieces, the summed agreement of the edges between them.
  struct Link {
    std::uint32_t a, b;
    double agreement;
  };
  std::vector<std::vector<Link>> per_block(blocks);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t bi) {
    std::vector<Link>& out = per_block[bi];
    for (std::size_t i = bi * block; i < std::min(n, (bi + 1) * block); ++i)
      for (int c = 0; c < k; ++c) {
        const std::uint32_t j = graph[i * k + c];
        if (j == UINT32_MAX || piece[j] == piece[i]) continue;
        out.push_back({std::min(piece[i], piece[j]), std::max(piece[i], piece[j]), normals[i].dot(normals[j])});
      }
    std::sort(out.begin(), out.end(), [](const Link& x, const Link& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  });
  std::vector<Link> links;
  for (auto& v : per_block) {
    links.insert(links.end(), v.begin(), v.end());
    std::vector<Link>().swap(v);
  }
  // Stable: equal pairs keep their block order, so the sums add in a fixed order.
  std::stable_sort(links.begin(), links.end(), [](const Link& x, const Link& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  std::vector<std::vector<std::pair<std::uint32_t, double>>> adjacent(pieces);
  for (std::size_t s = 0; s < links.size();) {
    std::size_t e = s;
    double sum = 0;
    while (e < links.size() && links[e].a == links[s].a && links[e].b == links[s].b) sum += links[e++].agreement;
    adjacent[links[s].a].emplace_back(links[s].b, sum);
    adjacent[links[s].b].emplace_back(links[s].a, sum);
    s = e;
  }
  std::vector<Link>().swap(links);

  // 3. The walk over pieces, seeded at the highest piece of each component (already pointing up).
  std::vector<std::uint32_t> piece_order(pieces);
  std::vector<std::uint32_t> piece_seed(pieces);
  for (std::size_t bi = 0; bi < blocks; ++bi)
    for (std::size_t p = 0; p < seeds[bi].size(); ++p) piece_seed[first_piece[bi] + p] = seeds[bi][p];
  for (std::uint32_t p = 0; p < pieces; ++p) piece_order[p] = p;
  std::sort(piece_order.begin(), piece_order.end(), [&](auto a, auto b) {
    const float za = cloud.positions[piece_seed[a]].z(), zb = cloud.positions[piece_seed[b]].z();
    return za != zb ? za > zb : a < b;
  });
  std::vector<signed char> piece_sign(pieces, 0);
  WalkOrientation(piece_order, piece_sign, [&](std::uint32_t p, auto&& visit) {
    for (const auto& [q, sum] : adjacent[p]) visit(q, std::fabs(sum), sum < 0 ? -1 : 1);
  }, [](std::uint32_t) { return 1; }, [](std::uint32_t) {});
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    if (piece_sign[piece[i]] < 0) normals[i] = -normals[i];
  });
  return normals;
}

}  // namespace

StatusOr<std::vector<Eigen::Vector3f>> OrientNormals(const PointCloud& cloud, const KdTree& tree,
                                                     std::vector<Eigen::Vector3f> normals,
                                                     const NormalOrientationOptions& options, Progress& progress) {
  return Orient(cloud, [&](std::size_t i, std::size_t k, std::vector<Neighbor>& nb) { tree.Knn(cloud.positions[i], k, nb); },
                std::move(normals), options, progress);
}

StatusOr<std::vector<Eigen::Vector3f>> OrientNormals(const PointCloud& cloud, const NeighborTable& table,
                                                     std::vector<Eigen::Vector3f> normals,
                                                     const NormalOrientationOptions& options, Progress& progress) {
  if (table.size() != cloud.size()) return InvalidArgumentError("OrientNormals: the neighbour table is not the cloud's");
  if (!options.scanner_position && table.k() < static_cast<std::size_t>(options.k_neighbors) + 1)
    return InvalidArgumentError("OrientNormals: the neighbour table has fewer than k_neighbors + 1");
  return Orient(cloud, [&](std::size_t i, std::size_t k, std::vector<Neighbor>& nb) { table.Get(i, k, nb); },
                std::move(normals), options, progress);
}

}  // namespace symscan
