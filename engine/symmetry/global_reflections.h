// FindGlobalReflections: the mirror planes of a whole object (beyond the thesis, whose partial
// symmetries come from feature lines and miss smooth objects with few sharp lines: a mug, a
// vase, a bottle).
//
// 1. Sample. One point per cell of a grid of diagonal / `grid_cells` (surfaces count by area,
//    not by how densely the scanner sampled them), at most `sample_points` of them.
// 2. Vote. Every pair of samples (p, q) whose normals are mirror images of each other across
//    their bisector plane votes for that plane, in bins of `bin_deg` degrees of normal
//    direction and `bin_offset` x diagonal of offset. The planes through the centroid normal to
//    the principal axes are candidates too.
// 3. Refine. Each of the best `candidates` bins is fitted by a reflective ICP: every sample is
//    mirrored, matched to its nearest scan point with a compatible normal, and the plane's
//    normal and offset are solved (Gauss-Newton, point-to-plane) until they settle.
// 4. Judge. Support is the share of the samples whose mirror image lands on the scan, within
//    `land_tolerance_res` x eps_res + 3 x noise and with a normal within `normal_tolerance_deg`.
//    The fit's normal matrix says how firmly the supported matches pin the plane (slippage
//    analysis, thesis 2.2, on the plane's 3 parameters): a flat table top maps onto itself
//    under any plane normal to it, so such a plane is unpinned in 2 directions and rejected.
//    One unpinned direction that turns the plane about an axis lying in it is a surface of
//    revolution: every plane through the axis is a mirror, reported once as an axial family.
//    Last, a slide along the plane is fitted with the plane (a glide reflection); a plane
//    whose slide exceeds `max_slide_res` x eps_res + 3 x noise is not a pure reflection and is
//    rejected, and so is a plane that misses the samples' centroid (max_centre_distance).
// 5. Keep. Greedily by support: a plane parallel to a better one (within `merge_deg`) is dropped
//    (a bounded object has no two parallel mirror planes), and so are a member of a better
//    axial family and a family whose axis lies in a better plane (a mug's handle pins the plane
//    the body alone would leave free).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct GlobalReflectionOptions {
  bool enabled = true;                 // run as part of detection; result.json "global_reflections"
  std::size_t sample_points = 1500;    // >= 50
  double grid_cells = 60;              // sampling grid: diagonal / grid_cells; >= 4
  double bin_deg = 3;                  // vote bins (normal direction); (0, 45]
  double bin_offset = 0.01;            // vote bins (offset, x diagonal); > 0
  int candidates = 16;                 // best vote bins refined; >= 1
  int iterations = 20;                 // ICP iterations per candidate; >= 1
  double normal_tolerance_deg = 25;    // pair votes and matches; (0, 90]
  double land_tolerance_res = 2.5;     // landing distance in eps_res (plus 3 x noise); > 0
  double min_support = 0.55;           // share of samples that must land; (0, 1]
  // An eigenvalue of the fit's normal matrix below this fraction of the largest is unpinned.
  double min_pin = 0.01;               // (0, 1)
  double max_slide_res = 0.5;          // glide component allowed, in eps_res (plus 3 x noise); >= 0
  // Every symmetry of a bounded object fixes its centroid, so a mirror plane passes through it;
  // the samples' centroid is off the true one by what the scan missed (an underside, the far
  // side). A plane further from it than this x diagonal is rejected; the threshold lies between
  // the distances of true planes and of false ones (docs/stages/global-reflections.md).
  double max_centre_distance = 0.015;  // (0, 1]
  // Planes within merge_deg of parallel, and axes within merge_deg, are one; a plane within
  // merge_deg of containing an axial family's axis and within merge_offset x diagonal of it is
  // one of the family's members.
  double merge_deg = 2;                // > 0
  double merge_offset = 0.01;          // > 0
  std::uint64_t seed = 1;
  Status Validate() const;
};

struct GlobalReflection {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // unit; the plane is {x : normal . x = offset}
  double offset = 0;                                 // relative frame of the cloud
  double support = 0;           // share of the samples whose mirror image lands on the scan
  double rms = 0;               // point-to-plane rms of the supported matches (input units)
  double slide = 0;             // fitted glide along the plane (input units); below the noise when accepted
  double pin = 0;               // smallest / largest eigenvalue of the fit's normal matrix
  double centre_distance = 0;   // of the samples' centroid from the plane, x diagonal
  // A surface of revolution: every plane through the axis is a mirror; `normal`/`offset` give one.
  bool axial = false;
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_direction = Eigen::Vector3d::UnitZ();
};

struct GlobalReflectionStats {
  std::size_t samples = 0, votes = 0, refined = 0;
  std::size_t rejected_support = 0, rejected_unpinned = 0, rejected_slide = 0, rejected_centre = 0, merged = 0;
};

struct GlobalReflectionResult {
  std::vector<GlobalReflection> planes;  // best supported first
  GlobalReflectionStats stats;
};

// `cloud` must have unit normals (oriented or not); `tree` is over its positions. INVALID_ARGUMENT
// for bad options, no normals or eps_res <= 0. Fewer than 50 points give no planes.
StatusOr<GlobalReflectionResult> FindGlobalReflections(const PointCloud& cloud, const KdTree& tree, double epsilon_res,
                                                       double noise, const GlobalReflectionOptions& options,
                                                       Progress& progress = NullProgress());

}  // namespace symscan
