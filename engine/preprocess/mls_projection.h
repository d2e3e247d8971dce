// MlsProject: quadratic moving-least-squares projection (thesis 3.1): each point moves to the
// Gaussian-weighted quadric fitted around it and takes the fitted surface normal. Smooths
// noise; optional in the features pipeline (--mls).
#pragma once

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct MlsProjectionOptions {
  double sigma = 0;           // Gaussian weight (input units); > 0
  double radius_sigmas = 2.0; // neighbourhood radius in sigmas; [1, 5]
  Status Validate() const;
};

// `cloud` must have normals. Returns the projected cloud (same order, same attributes).
StatusOr<PointCloud> MlsProject(const PointCloud& cloud, const KdTree& tree, const MlsProjectionOptions& options,
                                Progress& progress = NullProgress());

}  // namespace symscan
