// EstimateNormals: PCA normals with a Gaussian weight (thesis 3.1, after Hoppe et al. 1992):
// the normal is the least-variance direction of the k nearest neighbours, each weighted by
// exp(-d^2 / (2 sigma^2)), sigma = 1.5 x median spacing. Unoriented (see OrientNormals).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/spatial/neighbor_table.h"

namespace symscan {

struct NormalEstimationOptions {
  int k_neighbors = 16;    // neighbourhood size; [3, 1000]
  double sigma = 0;        // Gaussian weight std. dev. (input units); > 0, usually 1.5 x spacing
  Status Validate() const;
};

// One unit normal per point (zero where fewer than 3 distinct neighbours exist).
StatusOr<std::vector<Eigen::Vector3f>> EstimateNormals(const PointCloud& cloud, const KdTree& tree,
                                                       const NormalEstimationOptions& options,
                                                       Progress& progress = NullProgress());
// The same from a table of at least k_neighbors neighbours per point (the same neighbours;
// distances are recomputed, so results agree to float rounding).
StatusOr<std::vector<Eigen::Vector3f>> EstimateNormals(const PointCloud& cloud, const NeighborTable& table,
                                                       const NormalEstimationOptions& options,
                                                       Progress& progress = NullProgress());

}  // namespace symscan
