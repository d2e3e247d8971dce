#include "engine/symmetry/concave_split.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/core/union_find.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

Status ConcaveSplitOptions::Validate() const {
  if (!(min_bend_deg > 0 && min_bend_deg < 180)) return InvalidArgumentError("ConcaveSplitOptions.min_bend_deg must be in (0, 180)");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("ConcaveSplitOptions.neighbours", neighbours, 2, 64));
  if (!(crease_curvature_res > 0) || !std::isfinite(crease_curvature_res))
    return InvalidArgumentError("ConcaveSplitOptions.crease_curvature_res must be > 0");
  if (!(weak_crease_fraction > 0 && weak_crease_fraction <= 1))
    return InvalidArgumentError("ConcaveSplitOptions.weak_crease_fraction must be in (0, 1]");
  return Status::Ok();
}

std::vector<std::vector<std::uint32_t>> SplitAtConcaveCreases(const PointCloud& cloud, const std::vector<std::uint32_t>& points,
                                                              double radius, double epsilon_res, const ConcaveSplitOptions& options) {
  std::vector<std::uint32_t> sorted = points;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  const std::size_t n = sorted.size();
  if (n == 0) return {};
  std::vector<Eigen::Vector3f> positions(n);
  for (std::size_t i = 0; i < n; ++i) positions[i] = cloud.positions[sorted[i]];
  const KdTree tree(positions);
  const double max_bend = 2 * std::sin(0.5 * options.min_bend_deg * M_PI / 180.0);
  const std::size_t k = static_cast<std::size_t>(options.neighbours) + 1;
  // A point's links: its neighbours within `radius`, with the inward bend toward each.
  auto links = [&](std::size_t i, std::vector<Neighbor>& nb, auto&& visit) {
    tree.Knn(positions[i], k, nb, static_cast<float>(radius));
    const Eigen::Vector3d np = cloud.normals[sorted[i]].cast<double>();
    for (const Neighbor& q : nb) {
      if (q.first == i) continue;
      const Eigen::Vector3d d = (positions[q.first] - positions[i]).cast<double>();
      const double dist = d.norm();
      if (dist > 0) visit(q.first, (np - cloud.normals[sorted[q.first]].cast<double>()).dot(d) / dist, dist);
    }
  };
  // Crease points: the mean inward bend per unit length over the links (a signed curvature)
  // above crease_curvature_res; with hysteresis (weak_crease_fraction < 1) also a point above
  // that share of it which links to a crease point, followed along the crease.
  std::vector<float> kappa(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<Neighbor> nb;
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      double sum = 0;
      int used = 0;
      links(i, nb, [&](std::uint32_t, double bend, double dist) { sum += bend / dist, ++used; });
      kappa[i] = used > 0 ? static_cast<float>(sum / used * epsilon_res) : 0.0f;
    }
  });
  std::vector<char> crease(n, 0);
  std::vector<std::uint32_t> front;
  for (std::size_t i = 0; i < n; ++i)
    if (kappa[i] > options.crease_curvature_res) crease[i] = 1, front.push_back(static_cast<std::uint32_t>(i));
  const float weak = static_cast<float>(options.weak_crease_fraction * options.crease_curvature_res);
  std::vector<Neighbor> nb;
  if (options.weak_crease_fraction >= 1) front.clear();  // no hysteresis: nothing to follow
  while (!front.empty()) {
    const std::uint32_t i = front.back();
    front.pop_back();
    links(i, nb, [&](std::uint32_t j, double, double) {
      if (!crease[j] && kappa[j] > weak) crease[j] = 1, front.push_back(j);
    });
  }
  // Joins over the links that do not bend inward, between points off the creases; the links of
  // a block of points are found in parallel, then joined (memory bounded by the block).
  UnionFind uf(n);
  constexpr std::size_t kBlock = 1 << 16;
  std::vector<std::uint32_t> kept(kBlock * (k - 1));
  std::vector<std::uint8_t> count(kBlock);
  for (std::size_t first = 0; first < n; first += kBlock) {
    const std::size_t last = std::min(n, first + kBlock);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
      std::vector<Neighbor> nb;
      for (std::size_t i = range.begin(); i < range.end(); ++i) {
        std::uint8_t c = 0;
        if (!crease[i])
          links(i, nb, [&](std::uint32_t j, double bend, double) {
            if (bend <= max_bend && !crease[j] && c < k - 1) kept[(i - first) * (k - 1) + c++] = j;
          });
        count[i - first] = c;
      }
    });
    for (std::size_t i = first; i < last; ++i)
      for (std::uint8_t c = 0; c < count[i - first]; ++c) uf.Join(static_cast<std::uint32_t>(i), kept[(i - first) * (k - 1) + c]);
  }
  std::vector<std::int32_t> slot(n, -1);
  std::vector<std::vector<std::uint32_t>> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (crease[i]) continue;
    const std::uint32_t root = uf.Find(static_cast<std::uint32_t>(i));
    if (slot[root] < 0) slot[root] = static_cast<std::int32_t>(out.size()), out.emplace_back();
    out[static_cast<std::size_t>(slot[root])].push_back(sorted[i]);
  }
  return out;
}

}  // namespace symscan
