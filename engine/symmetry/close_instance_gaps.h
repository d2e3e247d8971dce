// CloseInstanceGaps (beyond the thesis): after the decomposition, unclaimed points in the thin
// gaps at the borders of instances join the instance beside them when they continue its
// urshape's surface.
//
// Validation assigns a point to an instance only inside an accepted urshape voxel. Where an
// element meets its own mirror image (a window's two halves about its axis) the voxels that
// straddle the plane collide with their image and are never accepted, and where two tile-like
// symmetries meet inside one element (the pieces a city block's windows decompose into) growth
// stops a voxel short of the neighbour. Both leave a band about a voxel wide unlabelled through
// the element.
//
// A point p still unclaimed with points of instance i of symmetry s nearby (in the grid cells
// of side reach = `reach_voxels` validation voxels around it) joins (s, i) when its pre-image
// T_i^-1(p) lies within reach of the urshape's points, on the surface of the nearest of them
// (offset along that point's normal within max_offset_res eps_res, normals within
// max_normal_angle_deg). Of several such instances, the one whose urshape point is nearest to
// the pre-image wins (ties: the lower symmetry, then instance). Decisions are made on the
// labels before the pass, so a band is closed from its sides in one step without creeping
// further, and the result does not depend on the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/core/rigid_transform.h"

namespace symscan {

struct GapClosingOptions {
  double reach_voxels = 3.0;         // in validation voxels; 0 = off; [0, 4]
  double max_offset_res = 2.0;       // > 0
  double max_normal_angle_deg = 25;  // (0, 90]
  Status Validate() const;
};

struct GapClosingStats {
  std::size_t candidates = 0;  // unclaimed points with an instance within reach
  std::size_t added = 0;       // of which joined one
};

// One symmetry as the pass sees it (DetectedSymmetry's fields): its instances (urshape ->
// scan, [0] = identity) and its urshape's points.
struct GapClosingSymmetry {
  const std::vector<RigidTransform>* instances = nullptr;
  const std::vector<std::uint32_t>* urshape_points = nullptr;  // scan indices
};

// An unclaimed point that joins instance `instance` of symmetry `symmetry` (an index into the
// symmetries given).
struct GapJoin {
  std::uint32_t point = 0;
  std::int32_t symmetry = -1;
  std::int32_t instance = -1;
};

struct GapClosingResult {
  GapClosingStats stats;
  std::vector<GapJoin> joins;  // ascending by point, one per point
};

// The unclaimed points (point_symmetry < 0) that join an instance: the caller applies the joins
// to its labels, counts and urshape points. Needs the cloud's normals for the surface test;
// without them only the distances are judged. Parallel inside; the result does not depend on
// the thread count.
StatusOr<GapClosingResult> CloseInstanceGaps(const PointCloud& cloud, double voxel, double epsilon_res,
                                             const GapClosingOptions& options, const std::vector<GapClosingSymmetry>& symmetries,
                                             const std::vector<std::int32_t>& point_symmetry,
                                             const std::vector<std::int32_t>& point_instance, Progress& progress = NullProgress());

}  // namespace symscan
