#include "engine/grammar/apply_shape_operation.h"

#include <algorithm>
#include <iterator>
#include <numeric>
#include <set>
#include <string>
#include <tuple>
#include <utility>

#include "engine/grammar/cut_mesh_by_voxels.h"

namespace symscan {
namespace {

using Ijk = std::tuple<int, int, int>;

Ijk Key(const Eigen::Vector3i& v) { return {v.x(), v.y(), v.z()}; }

Status CheckIds(const MeshVoxelGeometry& geometry, const GrammarDockingSite& site) {
  for (const auto* list : {&site.site, &site.primary_docker, &site.secondary_docker, &site.secondary_site})
    for (std::uint32_t v : *list)
      if (v >= geometry.size())
        return InvalidArgumentError("docking site " + std::to_string(site.id) + ": voxel " + std::to_string(v) +
                                    " out of range (the geometry has " + std::to_string(geometry.size()) + ")");
  return Status::Ok();
}

// The primary docker and its site: what the operation copies.
std::vector<std::uint32_t> Piece(const GrammarDockingSite& site) {
  std::vector<std::uint32_t> piece;
  std::set_union(site.primary_docker.begin(), site.primary_docker.end(), site.site.begin(), site.site.end(),
                 std::back_inserter(piece));
  return piece;
}

}  // namespace

std::vector<Eigen::Vector3i> OperationFootprint(const MeshVoxelGeometry& geometry, const SiteOperation& op) {
  std::set<Ijk> out;
  for (const auto* list : {&op.site->site, &op.site->primary_docker, &op.site->secondary_docker, &op.site->secondary_site})
    for (std::uint32_t v : *list)
      if (v < geometry.size()) out.insert(Key(geometry.voxel(v)));
  for (std::uint32_t v : Piece(*op.site)) {
    if (v >= geometry.size()) continue;
    const Eigen::Vector3i c = geometry.IndexOf(op.T.Apply(geometry.Center(v)));
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) out.insert({c.x() + dx, c.y() + dy, c.z() + dz});
  }
  std::vector<Eigen::Vector3i> list;
  list.reserve(out.size());
  for (const auto& [x, y, z] : out) list.emplace_back(x, y, z);
  return list;
}

StatusOr<TriangleMesh> ApplyShapeOperations(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                            const std::vector<SiteOperation>& operations, Progress& progress) {
  for (const SiteOperation& op : operations) {
    if (op.site == nullptr) return InvalidArgumentError("ApplyShapeOperations: an operation without a docking site");
    SYMSCAN_RETURN_IF_ERROR(CheckIds(geometry, *op.site));
  }
  if (operations.size() > 1) {
    std::vector<std::set<Ijk>> footprints;
    for (const SiteOperation& op : operations) {
      std::set<Ijk> f;
      for (const Eigen::Vector3i& v : OperationFootprint(geometry, op)) f.insert(Key(v));
      for (std::size_t k = 0; k < footprints.size(); ++k)
        for (const Ijk& v : f)
          if (footprints[k].count(v))
            return InvalidArgumentError("docking sites " + std::to_string(operations[k].site->id) + " and " +
                                        std::to_string(op.site->id) + " overlap: their operations are not independent");
      footprints.push_back(std::move(f));
    }
  }
  std::vector<std::uint32_t> removed;
  for (const SiteOperation& op : operations) removed.insert(removed.end(), op.site->secondary_docker.begin(), op.site->secondary_docker.end());
  std::sort(removed.begin(), removed.end());
  removed.erase(std::unique(removed.begin(), removed.end()), removed.end());
  std::vector<std::uint32_t> all(geometry.size());
  std::iota(all.begin(), all.end(), 0u);
  std::vector<std::uint32_t> rest;
  std::set_difference(all.begin(), all.end(), removed.begin(), removed.end(), std::back_inserter(rest));
  SYMSCAN_ASSIGN_OR_RETURN(TriangleMesh out, CutMeshByVoxels(mesh, geometry, rest, {}, progress));
  for (const SiteOperation& op : operations) {
    SYMSCAN_ASSIGN_OR_RETURN(const TriangleMesh moved, CutMeshByVoxels(mesh, geometry, Piece(*op.site), {}, progress));
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (const Eigen::Vector3f& v : moved.vertices) out.vertices.push_back(op.T.Apply(v.cast<double>()).cast<float>());
    for (auto f : moved.faces) {
      for (std::uint32_t& v : f) v += base;
      if (op.T.is_reflection()) std::swap(f[1], f[2]);  // keep the faces' outward winding
      out.faces.push_back(f);
    }
  }
  return out;
}

StatusOr<TriangleMesh> ApplyShapeOperation(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                           const GrammarDockingSite& site, const RigidTransform& T,
                                           Progress& progress) {
  return ApplyShapeOperations(mesh, geometry, {SiteOperation{&site, T}}, progress);
}

}  // namespace symscan
