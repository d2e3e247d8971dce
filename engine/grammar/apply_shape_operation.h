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

}  // namespace symscan
