#include "engine/grammar/apply_shape_operation.h"

#include <algorithm>
#include <iterator>
#include <numeric>
#include <utility>

#include "engine/grammar/cut_mesh_by_voxels.h"

namespace symscan {

StatusOr<TriangleMesh> ApplyShapeOperation(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                           const GrammarDockingSite& site, const RigidTransform& T,
                                           Progress& progress) {
  std::vector<std::uint32_t> all(geometry.size());
  std::iota(all.begin(), all.end(), 0u);
  std::vector<std::uint32_t> rest, piece;
  std::set_difference(all.begin(), all.end(), site.secondary_docker.begin(), site.secondary_docker.end(),
                      std::back_inserter(rest));
  std::set_union(site.primary_docker.begin(), site.primary_docker.end(), site.site.begin(), site.site.end(),
                 std::back_inserter(piece));
  SYMSCAN_ASSIGN_OR_RETURN(TriangleMesh out, CutMeshByVoxels(mesh, geometry, rest, {}, progress));
  SYMSCAN_ASSIGN_OR_RETURN(const TriangleMesh moved, CutMeshByVoxels(mesh, geometry, piece, {}, progress));
  const auto base = static_cast<std::uint32_t>(out.vertices.size());
  for (const Eigen::Vector3f& v : moved.vertices) out.vertices.push_back(T.Apply(v.cast<double>()).cast<float>());
  for (auto f : moved.faces) {
    for (std::uint32_t& v : f) v += base;
    if (T.is_reflection()) std::swap(f[1], f[2]);  // keep the faces' outward winding
    out.faces.push_back(f);
  }
  return out;
}

}  // namespace symscan
