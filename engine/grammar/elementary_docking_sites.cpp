#include "engine/grammar/elementary_docking_sites.h"

#include <algorithm>
#include <iterator>
#include <numeric>
#include <string>

#include "engine/core/union_find.h"

namespace symscan {

Status DockingSiteOptions::Validate() const {
  if (!(containment_tolerance >= 0 && containment_tolerance < 0.5))
    return InvalidArgumentError("DockingSiteOptions.containment_tolerance must be in [0, 0.5), got " +
                                std::to_string(containment_tolerance));
  if (min_docker_voxels < 1) return InvalidArgumentError("DockingSiteOptions.min_docker_voxels must be >= 1");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("DockingSiteOptions.clearance_voxels", clearance_voxels, 0, 10));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("DockingSiteOptions.link_voxels", link_voxels, 1, 10));
  return Status::Ok();
}

const char* ShapeOperationTypeName(ShapeOperationType type) {
  switch (type) {
    case ShapeOperationType::kInsert: return "insert";
    case ShapeOperationType::kDelete: return "delete";
    case ShapeOperationType::kReplace: return "replace";
  }
  return "replace";
}

namespace {

// Components of the voxels with in[i] == 0; -1 elsewhere.
std::vector<std::int32_t> Components(const MeshVoxelGeometry& g, const std::vector<std::uint8_t>& in,
                                     std::size_t& count) {
  std::vector<std::int32_t> label(g.size(), -1);
  std::vector<std::uint32_t> stack;
  count = 0;
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (in[s] || label[s] >= 0) continue;
    const auto id = static_cast<std::int32_t>(count++);
    label[s] = id;
    stack.assign(1, static_cast<std::uint32_t>(s));
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      for (const std::uint32_t* it = g.NeighboursBegin(i); it != g.NeighboursEnd(i); ++it)
        if (!in[*it] && label[*it] < 0) label[*it] = id, stack.push_back(*it);
    }
  }
  return label;
}

// The voxels in `in` adjacent to a voxel of `region` (sorted).
std::vector<std::uint32_t> Border(const MeshVoxelGeometry& g, const std::vector<std::uint32_t>& region,
                                  const std::vector<std::uint8_t>& in) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t i : region)
    for (const std::uint32_t* it = g.NeighboursBegin(i); it != g.NeighboursEnd(i); ++it)
      if (in[*it]) out.push_back(*it);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The occupied voxel holding `p`, else the nearest occupied one of its 26 neighbours, else -1.
std::int64_t NearestOccupied(const MeshVoxelGeometry& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3i ijk = g.IndexOf(p);
  std::int64_t best = g.Find(ijk);
  if (best >= 0) return best;
  double best_d = 1e300;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const std::int64_t id = g.Find(ijk + Eigen::Vector3i(dx, dy, dz));
        if (id < 0) continue;
        const double d = (g.Center(static_cast<std::size_t>(id)) - p).squaredNorm();
        if (d < best_d) best_d = d, best = id;
      }
  return best;
}

// `start` and the voxels within `steps` graph steps of it; `seen` (one entry per voxel, -1)
// is restored before returning.
std::vector<std::uint32_t> Ring(const MeshVoxelGeometry& g, std::uint32_t start, int steps,
                                std::vector<std::int32_t>& seen) {
  std::vector<std::uint32_t> out = {start};
  seen[start] = 0;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const std::uint32_t i = out[k];
    if (seen[i] >= steps) continue;
    for (const std::uint32_t* it = g.NeighboursBegin(i); it != g.NeighboursEnd(i); ++it)
      if (seen[*it] < 0) seen[*it] = seen[i] + 1, out.push_back(*it);
  }
  for (std::uint32_t i : out) seen[i] = -1;
  return out;
}

std::size_t CountOutside(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
  std::vector<std::uint32_t> diff;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(diff));
  return diff.size();
}


ShapeOperationType Classify(const std::vector<std::uint32_t>& primary, const std::vector<std::uint32_t>& secondary,
                            double tolerance) {
  const double p = static_cast<double>(primary.size()), s = static_cast<double>(secondary.size());
  if (CountOutside(secondary, primary) <= tolerance * s && s < (1 - tolerance) * p) return ShapeOperationType::kInsert;
  if (CountOutside(primary, secondary) <= tolerance * p && p < (1 - tolerance) * s) return ShapeOperationType::kDelete;
  return ShapeOperationType::kReplace;
}

// Voxels of T(primary) on geometry that is neither the secondary docker nor within
// `clearance` graph steps of the secondary site.
std::size_t CountCollisions(const MeshVoxelGeometry& g, const RigidTransform& T, const ElementaryOperation& op,
                            double clearance) {
  std::vector<std::uint8_t> allowed(g.size(), 0);
  for (std::uint32_t i : op.secondary_docker) allowed[i] = 1;
  std::vector<std::uint32_t> frontier = op.secondary_site;
  for (std::uint32_t i : frontier) allowed[i] = 1;
  for (int step = 0; step < static_cast<int>(clearance); ++step) {
    std::vector<std::uint32_t> next;
    for (std::uint32_t i : frontier)
      for (const std::uint32_t* it = g.NeighboursBegin(i); it != g.NeighboursEnd(i); ++it)
        if (!allowed[*it]) allowed[*it] = 1, next.push_back(*it);
    frontier.swap(next);
  }
  std::size_t collisions = 0;
  for (std::uint32_t i : op.primary_docker) {
    const std::int64_t u = g.Find(g.IndexOf(T.Apply(g.Center(i))));
    if (u >= 0 && !allowed[static_cast<std::size_t>(u)]) ++collisions;
  }
  return collisions;
}

}  // namespace

StatusOr<DockingSiteResult> FindElementaryDockingSites(const MeshVoxelGeometry& geometry, const RigidTransform& T,
                                                       const RSymmetry& forward, const RSymmetry& backward,
                                                       const DockingSiteOptions& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = geometry.size();
  if (forward.r_symmetric.size() != n || backward.r_symmetric.size() != n)
    return InvalidArgumentError("FindElementaryDockingSites: the symmetries hold " +
                                std::to_string(forward.r_symmetric.size()) + " and " +
                                std::to_string(backward.r_symmetric.size()) + " voxels, the geometry " +
                                std::to_string(n));
  DockingSiteResult out;
  const std::vector<std::int32_t> primary = Components(geometry, forward.r_symmetric, out.primary_regions);
  const std::vector<std::int32_t> secondary = Components(geometry, backward.r_symmetric, out.secondary_regions);
  std::vector<std::vector<std::uint32_t>> primary_voxels(out.primary_regions), secondary_voxels(out.secondary_regions);
  for (std::size_t i = 0; i < n; ++i) {
    if (primary[i] >= 0) primary_voxels[primary[i]].push_back(static_cast<std::uint32_t>(i));
    if (secondary[i] >= 0) secondary_voxels[secondary[i]].push_back(static_cast<std::uint32_t>(i));
  }
  // Dependency graph: primary region c (node c) and secondary region e (node P + e) depend on
  // each other when T carries c's site next to e.
  const std::size_t np = out.primary_regions;
  UnionFind components(np + out.secondary_regions);
  std::vector<std::vector<std::uint32_t>> primary_sites(np);
  std::vector<std::uint8_t> has_secondary(np, 0);
  std::vector<std::int32_t> ring_scratch(n, -1);
  for (std::size_t c = 0; c < np; ++c) {
    primary_sites[c] = Border(geometry, primary_voxels[c], forward.r_symmetric);
    for (std::uint32_t a : primary_sites[c]) {
      const std::int64_t u = NearestOccupied(geometry, T.Apply(geometry.Center(a)));
      if (u < 0) continue;
      // T(site) lies next to the secondary region up to the voxel quantisation of both sides:
      // the voxels within link_voxels graph steps of the image count.
      for (std::uint32_t v : Ring(geometry, static_cast<std::uint32_t>(u), options.link_voxels, ring_scratch))
        if (secondary[v] >= 0) components.Join(c, np + static_cast<std::size_t>(secondary[v])), has_secondary[c] = 1;
    }
  }
  // One operation per component that holds a primary region with a secondary partner.
  std::vector<std::int64_t> op_of_root(np + out.secondary_regions, -1);
  std::vector<ElementaryOperation> ops;
  for (std::size_t c = 0; c < np; ++c) {
    if (!has_secondary[c]) {
      ++out.not_cutting;
      continue;
    }
    const std::size_t root = components.Find(c);
    if (op_of_root[root] < 0) op_of_root[root] = static_cast<std::int64_t>(ops.size()), ops.emplace_back();
    ElementaryOperation& op = ops[op_of_root[root]];
    op.primary_docker.insert(op.primary_docker.end(), primary_voxels[c].begin(), primary_voxels[c].end());
    op.primary_site.insert(op.primary_site.end(), primary_sites[c].begin(), primary_sites[c].end());
  }
  for (std::size_t e = 0; e < out.secondary_regions; ++e) {
    const std::int64_t k = op_of_root[components.Find(np + e)];
    if (k < 0) continue;
    ops[k].secondary_docker.insert(ops[k].secondary_docker.end(), secondary_voxels[e].begin(), secondary_voxels[e].end());
  }
  for (ElementaryOperation& op : ops) {
    std::sort(op.primary_docker.begin(), op.primary_docker.end());
    std::sort(op.primary_site.begin(), op.primary_site.end());
    op.primary_site.erase(std::unique(op.primary_site.begin(), op.primary_site.end()), op.primary_site.end());
    std::sort(op.secondary_docker.begin(), op.secondary_docker.end());
    op.secondary_site = Border(geometry, op.secondary_docker, backward.r_symmetric);
    // Both sites must cut the model in two: geometry must remain outside docker and site.
    const std::size_t primary_rest = n - op.primary_docker.size() - op.primary_site.size();
    const std::size_t secondary_rest = n - op.secondary_docker.size() - op.secondary_site.size();
    if (op.primary_docker.size() < options.min_docker_voxels || primary_rest == 0 || secondary_rest == 0) {
      ++out.not_cutting;
      continue;
    }
    op.type = Classify(op.primary_docker, op.secondary_docker, options.containment_tolerance);
    op.collisions = CountCollisions(geometry, T, op, options.clearance_voxels);
    out.operations.push_back(std::move(op));
  }
  std::sort(out.operations.begin(), out.operations.end(),
            [](const ElementaryOperation& a, const ElementaryOperation& b) { return a.primary_docker[0] < b.primary_docker[0]; });
  return out;
}

}  // namespace symscan
