// ApplyShapeOperation: one shape operation op_{alpha,T} of a docking site (thesis 5.1.2):
// S -> R_T(alpha) u T(D_alpha) u T(alpha). The secondary docker is cut out of the mesh and the
// primary docker with its site, cut out along the voxel boundaries, is moved into its place by T.
//
// The remainder keeps the secondary site, so the two pieces overlap in the site's band, where the
// geometry is r-symmetric under T: the copies coincide there, and the seam has no gap (voxel
// boundaries moved by T rarely fall on the grid). MeshVoxelGeometry reads such overlaps as one
// surface (a border that another face of its plane continues is no border).
//
// Frames: the mesh's own (relative to its origin, kept). Pure function; thread-safe.
#pragma once

#include "engine/core/progress.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "engine/grammar/extract_grammar.h"
#include "engine/grammar/mesh_voxel_geometry.h"

namespace symscan {

// `site` is a docking site of a grammar extracted on `geometry` (built from `mesh`) and `T` its
// transformation. INVALID_ARGUMENT for voxel ids out of range; CANCELLED when stopped.
StatusOr<TriangleMesh> ApplyShapeOperation(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                           const GrammarDockingSite& site, const RigidTransform& T,
                                           Progress& progress = NullProgress());

struct SiteOperation {
  const GrammarDockingSite* site = nullptr;
  RigidTransform T;
};

// The voxels an operation reads or writes, as grid indices: its site and docker on both sides,
// and where T carries the primary docker and site (one voxel around each). Two operations whose
// footprints are disjoint are independent: neither removes or covers what the other copies.
std::vector<Eigen::Vector3i> OperationFootprint(const MeshVoxelGeometry& geometry, const SiteOperation& op);

// Several independent operations at once: every secondary docker is cut out, and every primary
// docker with its site is moved in by its T. INVALID_ARGUMENT when two footprints meet (naming
// the two sites) or for voxel ids out of range; CANCELLED when stopped. One operation gives
// ApplyShapeOperation's product.
StatusOr<TriangleMesh> ApplyShapeOperations(const TriangleMesh& mesh, const MeshVoxelGeometry& geometry,
                                            const std::vector<SiteOperation>& operations,
                                            Progress& progress = NullProgress());

}  // namespace symscan
