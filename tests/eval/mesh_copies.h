// FindMeshCopies: ground truth for a third-party mesh whose parts repeat exactly (the bolts of
// an engine, the windows of a building model). Vertices are welded by position, the mesh is
// split into connected components, and components that are rigid copies of each other
// (rotations, translations and reflections) are grouped. Each component in a group of at least
// two copies becomes an Element of its group's type; every other face is background.
//
// Two components are copies when their triangle and welded vertex counts are equal, their
// areas and the eigenvalues of their area-weighted covariance (PCA) agree, and a rigid map
// carries every vertex of each onto the other's surface within the match tolerance. The map is
// sought between the PCA frames (the 8 sign choices: 4 rotations and 4 reflections); for
// components whose PCA frame is not unique (a cylinder, a cube) between anchor frames: the
// vertex farthest from the centroid and the vertex farthest from that axis, matched to every
// vertex pair of the other component at the same distances.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"
#include "tests/eval/labelled_mesh.h"

namespace symscan::eval {

struct MeshCopiesOptions {
  // Vertices closer than this are one vertex (fraction of the mesh's bounding-box diagonal);
  // (0, 0.01].
  double weld_tolerance = 1e-6;
  // A mapped vertex may lie this far from the other copy's surface (fraction of the
  // component's bounding radius about its centroid); (0, 0.1].
  double match_tolerance = 1e-3;
  // Lower bound of that distance (fraction of the mesh's diagonal): the float precision of
  // the exported coordinates; [0, 0.01].
  double min_match_tolerance = 1e-5;
  // Areas and PCA eigenvalues of copies agree to this relative difference; (0, 0.5].
  double invariant_tolerance = 1e-3;
  // Anchor frame pairs tried per component pair when the PCA frames do not align; >= 1.
  std::size_t max_anchor_trials = 4096;
  Status Validate() const;
};

struct MeshCopies {
  // The input mesh (same vertices and faces, in order) with one element per copy; the type
  // frame is the first copy's frame translated to its centroid, so placement_j *
  // placement_i^-1 maps copy i onto copy j.
  LabelledMesh labelled;
  std::vector<int> face_component;     // per face: its connected component
  std::size_t components = 0;
  std::vector<std::size_t> type_faces;  // per type: triangles of one copy
};

// INVALID_ARGUMENT for bad options or a face that indexes a missing vertex.
StatusOr<MeshCopies> FindMeshCopies(const TriangleMesh& mesh, const MeshCopiesOptions& options = {});

}  // namespace symscan::eval
