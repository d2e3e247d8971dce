// EstimateMeanCurvature: per-point mean curvature H from a Gaussian-weighted quadratic
// height-field fit over the k nearest neighbours (thesis 4.2.1). Sign convention: H > 0
// where the surface bends away from its normal (convex for outward normals).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/spatial/neighbor_table.h"

namespace symscan {

struct MeanCurvatureOptions {
  int k_neighbors = 24;  // [6, 1000]
  double sigma = 0;      // Gaussian weight (input units); > 0
  Status Validate() const;
};

// `cloud` must have normals. Returns one value per point (0 where the fit failed).
StatusOr<std::vector<float>> EstimateMeanCurvature(const PointCloud& cloud, const KdTree& tree,
                                                   const MeanCurvatureOptions& options,
                                                   Progress& progress = NullProgress());
// The same from a table of at least k_neighbors neighbours per point (the same neighbours;
// distances are recomputed, so results agree to float rounding).
StatusOr<std::vector<float>> EstimateMeanCurvature(const PointCloud& cloud, const NeighborTable& table,
                                                   const MeanCurvatureOptions& options,
                                                   Progress& progress = NullProgress());

}  // namespace symscan
