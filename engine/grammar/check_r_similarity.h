// CheckRSimilarity: whether a shape is r-similar to an exemplar (thesis 5.1.1): every
// r-neighbourhood of the shape appears, under a rigid motion (reflections included), in the
// exemplar.
//
// Both meshes are on voxel grids of the same side (MeshVoxelGeometry). The shape is sampled at
// its voxel centres (evenly strided, at most `max_samples`). A sample y passes when some rigid T
// and exemplar point x = T^-1(y) have the same geometry within r: every triangle plane and
// feature line of the exemplar within r of x, mapped by T, has a partner within r (plus
// `hysteresis_voxels`) of y, and the other way round. Candidate motions come from anchors: the
// feature line nearest y, a plane through it, and, where a second line meets it, that corner
// (else the foot of y on the line). They are matched against the same anchors at the exemplar's
// voxels (corners against corners of the same angle, lines against lines with as many planes
// through them at the same dihedral angle, in 2 degree steps), in both orientations
// of the line and the plane, proper and mirrored, at most `max_candidates` exemplar anchors per
// sample. A sample whose r-neighbourhood holds no feature line passes when its planes are
// parallel and the exemplar has an r-neighbourhood without lines whose planes lie the same
// distances apart (to a quarter voxel): a plane disc, or a thin sheet such as a frame standing
// proud of a wall.
//
// Approximations: neighbourhoods are Euclidean balls, not intrinsic ones; planes and lines are
// compared as sets (the extent of a plane within the ball is seen through the lines bounding
// it); a neighbourhood of planes without any feature line (a crease below
// MeshVoxelOptions::crease_angle_deg) fails. Deterministic; parallel over the samples.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/grammar/mesh_voxel_geometry.h"

namespace symscan {

struct RSimilarityOptions {
  double r = 0;                     // similarity radius (mesh units); > 0
  std::size_t max_samples = 4000;   // shape voxels checked at most (evenly strided); >= 1
  std::size_t max_candidates = 200; // exemplar anchors tried per sample; >= 1
  double hysteresis_voxels = 0.25;  // the partner side looks this much further; [0, 2]
  Status Validate() const;
};

struct RSimilarityReport {
  std::size_t samples = 0;
  std::size_t passed = 0;
  double share = 0;                            // passed / samples (1 for a shape with no voxel)
  std::vector<Eigen::Vector3d> failed_points;  // the failing samples, in the shape's frame
};

// The two geometries must share the voxel size; each keeps its own frame (T is found, not
// assumed). INVALID_ARGUMENT for bad options or different voxel sizes, CANCELLED when stopped.
StatusOr<RSimilarityReport> CheckRSimilarity(const MeshVoxelGeometry& exemplar, const MeshVoxelGeometry& shape,
                                             const RSimilarityOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
