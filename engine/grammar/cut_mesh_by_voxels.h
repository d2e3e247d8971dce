// CutMeshByVoxels: the part of a triangle mesh's surface inside a set of voxels of its
// MeshVoxelGeometry, cut exactly along the voxel boundaries (thesis 5.2: "we use the boundaries
// of the voxels to cut out the docking site curves and dockers out of the original triangle
// mesh").
//
// Voxel ijk is the half-open box [ijk, ijk + 1) x eps_s in the mesh's frame, and a point lies
// in the voxel MeshVoxelGeometry::IndexOf gives it, so a face lying on a grid plane belongs to
// the voxels above the plane (pieces in cells that are no voxel: CutOptions). Each triangle of the geometry near the set is clipped against
// the grid planes of the selected voxels it crosses, one axis after the other; the convex
// pieces inside a selected voxel are split into fans, and fan triangles of zero area (in the
// output's single precision) are dropped. A cut point is computed from its segment's two ends
// taken in a fixed order, so pieces that share a segment (across a grid plane or a mesh edge)
// share its cut points bit for bit; vertices are welded by exact position, so the result is
// connected wherever the surface is (also across split vertices of the input).
//
// Only the triangles MeshVoxelGeometry keeps take part: zero-area and sliver faces
// (MeshVoxelOptions::sliver_ratio) are not in the result. The work is proportional to the
// selected voxels and the triangles listed near them, not to the mesh or a triangle's size.
// Output vertices are single precision relative to the mesh's origin (kept), so positions are
// exact to about 1e-7 x their magnitude. Pure function of its inputs; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "engine/grammar/mesh_voxel_geometry.h"

namespace symscan {

struct CutOptions {
  std::size_t max_triangles = 50'000'000;  // a larger cut is refused (RESOURCE_EXHAUSTED); >= 1
  // The geometry's voxels are the cells its samples reached, so the surface may graze a cell
  // that is no voxel (a piece less than 0.3 eps_s across). true: such a piece of a triangle
  // goes with the occupied 26-neighbour of lowest id that lists the triangle, so the cuts of a
  // set and of its complement make up the whole surface; false: only the voxels' own boxes.
  bool assign_unoccupied_cells = true;
  Status Validate() const;
};

// `mesh` is the mesh `geometry` was built from; `voxels` are ids of `geometry`, strictly
// ascending (an empty list gives an empty mesh). Returns a mesh with `mesh.origin`, faces
// wound as their source triangles. INVALID_ARGUMENT for bad options, ids out of order or out
// of range, or a mesh whose face count does not match the geometry; RESOURCE_EXHAUSTED
// beyond options.max_triangles; CANCELLED when stopped.
StatusOr<TriangleMesh> CutMeshByVoxels(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                       const std::vector<std::uint32_t>& voxels, const CutOptions& options = {},
                                       Progress& progress = NullProgress());

}  // namespace symscan
