// Instance verification (beyond the thesis): the last check that an instance's transform is the
// same geometry, on the points. The lattice and mirror searches and completion place instances
// from maps measured elsewhere, and a placement can validate on the planes it compares while
// its points lie off the surface its map claims (a window's recess mapped onto plain wall).
//
// An instance i passes when T_0 T_i^-1 carries at least `min_landing` of a sample of its own
// points to within tolerance_res x eps_res + 3 x noise of a scan point (instance 0, the
// urshape, is the scan frame). The test uses the instance's own points, which the scanner saw,
// mapped onto the urshape's place: a copy the scanner saw only in part still passes.
//
// A symmetry whose urshape lies on the support planes (SupportPlanes, from the segment stage)
// with more than `max_support_share` of its points is dropped: it is a patch of wall or plate
// that matches other patches because a plane matches a plane under any motion in it. So is an
// instance whose own points lie on the support planes that much, where the urshape does not
// (completion placing a chair's foot all over the floor).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/core/rigid_transform.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct InstanceVerificationOptions {
  bool enabled = true;
  double tolerance_res = 2.5;      // > 0
  double min_landing = 0.6;        // [0, 1]
  std::size_t samples = 64;        // points tested per instance; >= 8
  double max_support_share = 0.8;  // (0, 1]; 1 = off
  Status Validate() const;
};

// The share of `points` (scan indices; at most `samples` of them, evenly strided) that `t`
// carries to within `tolerance` of a point of `tree` (over cloud.positions). 0 for no points.
double LandingShare(const PointCloud& cloud, const KdTree& tree, const std::vector<std::uint32_t>& points,
                    const RigidTransform& t, double tolerance, std::size_t samples);

}  // namespace symscan
