#include "engine/symmetry/concave_split.h"

#include <algorithm>
#include <cmath>

#include "engine/core/union_find.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

Status ConcaveSplitOptions::Validate() const {
  if (!(min_bend_deg > 0 && min_bend_deg < 180)) return InvalidArgumentError("ConcaveSplitOptions.min_bend_deg must be in (0, 180)");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("ConcaveSplitOptions.neighbours", neighbours, 2, 64));
  if (!(crease_curvature_res > 0) || !std::isfinite(crease_curvature_res))
    return InvalidArgumentError("ConcaveSplitOptions.crease_curvature_res must be > 0");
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
  // Links and the mean inward bend per unit length over them (a signed curvature).
  std::vector<std::vector<std::uint32_t>> links(n);
  std::vector<char> crease(n, 0);
  std::vector<Neighbor> nb;
  for (std::size_t i = 0; i < n; ++i) {
    tree.Knn(positions[i], static_cast<std::size_t>(options.neighbours) + 1, nb, static_cast<float>(radius));
    const Eigen::Vector3d np = cloud.normals[sorted[i]].cast<double>();
    double kappa = 0;
    int used = 0;
    for (const Neighbor& q : nb) {
      const std::size_t j = q.first;
      if (j == i) continue;
      const Eigen::Vector3d d = (positions[j] - positions[i]).cast<double>();
      const double dist = d.norm();
      if (!(dist > 0)) continue;
      const double bend = (np - cloud.normals[sorted[j]].cast<double>()).dot(d) / dist;
      kappa += bend / dist;
      ++used;
      if (bend <= max_bend) links[i].push_back(static_cast<std::uint32_t>(j));
    }
    crease[i] = used > 0 && kappa / used * epsilon_res > options.crease_curvature_res;
  }
  UnionFind uf(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (crease[i]) continue;
    for (std::uint32_t j : links[i])
      if (!crease[j]) uf.Join(static_cast<std::uint32_t>(i), j);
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
