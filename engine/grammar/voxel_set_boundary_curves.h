// VoxelSetBoundaryCurves: where a triangle mesh's surface crosses the faces between two sets of
// voxels of its MeshVoxelGeometry, as line segments: the docking-site curves of thesis 5.2
// ("we use the boundaries of the voxels to cut out the docking site curves ... out of the
// original triangle mesh").
//
// A face counts when it is shared by a voxel of `inside` and a face-adjacent voxel of
// `outside`. On the face's plane a triangle is split as CutMeshByVoxels splits it (a point
// belongs to the voxel MeshVoxelGeometry::IndexOf gives it, so points on the plane belong to
// the voxel above it): a triangle's curve is the border between its part below the plane and
// its part at or above it, clipped to the face's square (half-open, as the voxels, so
// neighbouring faces do not report a piece twice). So a triangle edge lying on the plane is
// reported once, by the triangle below it (also when it is a border edge of the mesh), and a
// triangle lying in the plane gives no curve of its own. Where CutMeshByVoxels gives a piece
// in a cell that is no voxel to a neighbouring voxel (CutOptions::assign_unoccupied_cells),
// the border between the two cuts inside that cell is not reported.
//
// Only the triangles MeshVoxelGeometry keeps take part (no zero-area or sliver faces).
// Segments are in the mesh's frame (relative to mesh.origin), unoriented, each of non-zero
// length, ordered by inside voxel, face and triangle; they are not chained into polylines.
// The work is proportional to the faces between the sets. Pure function; thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "engine/grammar/mesh_voxel_geometry.h"

namespace symscan {

// `mesh` is the mesh `geometry` was built from; `inside` and `outside` are disjoint lists of
// voxel ids of `geometry`, each strictly ascending. INVALID_ARGUMENT for ids out of order, out
// of range or in both lists, or a mesh whose face count does not match the geometry.
StatusOr<std::vector<std::array<Eigen::Vector3d, 2>>> VoxelSetBoundaryCurves(
    const TriangleMesh& mesh, const MeshVoxelGeometry& geometry, const std::vector<std::uint32_t>& inside,
    const std::vector<std::uint32_t>& outside);

}  // namespace symscan
