// OrientNormals: gives unoriented normals a consistent sign (thesis 3.1). Toward the scanner
// when its position is known; otherwise by propagation over a k-nearest-neighbour graph
// (Hoppe et al. 1992): a maximum-spanning-tree walk preferring nearly parallel neighbours,
// seeded in each connected component at its highest point with the normal pointing up
// (+z), which is right for scans of buildings and objects standing on the ground.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct NormalOrientationOptions {
  // Scanner position in the cloud's relative frame; overrides propagation when set.
  std::optional<Eigen::Vector3d> scanner_position;
  int k_neighbors = 8;  // propagation graph degree; [2, 64]
  Status Validate() const;
};

// Returns `normals` with signs flipped as needed (same size as the cloud).
StatusOr<std::vector<Eigen::Vector3f>> OrientNormals(const PointCloud& cloud, const KdTree& tree,
                                                     std::vector<Eigen::Vector3f> normals,
                                                     const NormalOrientationOptions& options,
                                                     Progress& progress = NullProgress());

}  // namespace symscan
