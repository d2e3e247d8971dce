// Reflection snapping (beyond the thesis): an instance whose map is a reflection near one of the
// scan's global mirror planes (FindGlobalReflections) takes that plane's pure reflection when it
// carries the instance's points onto the scan at least as well.
//
// The outer loop and the mirror search fit a mirrored instance's map on the lines and voxels of
// what they grew, so a whole-object mirror comes out as an improper rotation a degree or so off
// the object's plane, often with a slide along it (a jeep's left half onto its right: 1.2 deg
// and 13 cm). The global stage fits the plane on the whole scan by reflective ICP, pinned and
// without slide. A map T_i (urshape -> instance i) that is a reflection has the plane of its
// symmetric part: the normal n is the eigenvector of (R + R^T) / 2 with the smallest
// eigenvalue, the offset n . t / 2. When a global plane (not an axial family) lies within
// `max_angle_deg` of that normal and `max_offset_res` x eps_res of that offset, its reflection
// G replaces T_i if G^-1 carries at least `min_relative_landing` x as many of the instance's own
// points (a sample of `samples`) to within tolerance_res x eps_res + 2 x noise of the urshape's
// points as T_i^-1 does. Tight, so that the more accurate map wins; on the urshape, since a map
// that carries a window onto its neighbour's place still lands on the scan.
#pragma once

#include <cstddef>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/symmetry/detect_symmetries.h"
#include "engine/symmetry/global_reflections.h"

namespace symscan {

struct ReflectionSnapOptions {
  bool enabled = true;
  double max_angle_deg = 3;            // (0, 30]
  double max_offset_res = 20;          // > 0
  double tolerance_res = 1;            // > 0
  double min_relative_landing = 0.98;  // (0, 2]
  std::size_t samples = 512;           // >= 16
  Status Validate() const;
};

// Snaps the instances of `detection` (per point of `cloud`) and returns how many were snapped. INVALID_ARGUMENT for bad options or eps_res <= 0, or a
// detection whose labels do not match the cloud.
StatusOr<std::size_t> SnapToGlobalReflections(const PointCloud& cloud, double epsilon_res,
                                              double noise, const GlobalReflectionResult& planes,
                                              const ReflectionSnapOptions& options, SymmetryDetection& detection);

}  // namespace symscan
