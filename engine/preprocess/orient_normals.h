// OrientNormals: gives unoriented normals a consistent sign (thesis 3.1). Toward the scanner
// when its position is known; otherwise by propagation over a k-nearest-neighbour graph
// (Hoppe et al. 1992): a maximum-spanning-tree walk preferring nearly parallel neighbours,
// seeded in each connected component at its highest point with the normal pointing up
// (+z), which is right for scans of buildings and objects standing on the ground.
//
// Beyond Hoppe et al.: the walk runs in parallel on blocks of consecutive points (a spatially
// sorted cloud makes them compact), each block's components ("pieces") oriented on their own.
// The pieces are then joined by the same walk on a graph of pieces, whose edge between two
// pieces sums the signed normal agreement of every k-NN edge between them: the sign of the sum
// decides a flip, and the strongest sums are followed first. Blocks depend on the point count
// only, so the result is the same for every thread count.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"
#include "engine/spatial/neighbor_table.h"

namespace symscan {

struct NormalOrientationOptions {
  // Scanner position in the cloud's relative frame; overrides propagation when set.
  std::optional<Eigen::Vector3d> scanner_position;
  int k_neighbors = 8;  // propagation graph degree; [2, 64]
  std::size_t block_points = 65536;  // points per parallel block; >= 16
  Status Validate() const;
};

// Returns `normals` with signs flipped as needed (same size as the cloud).
StatusOr<std::vector<Eigen::Vector3f>> OrientNormals(const PointCloud& cloud, const KdTree& tree,
                                                     std::vector<Eigen::Vector3f> normals,
                                                     const NormalOrientationOptions& options,
                                                     Progress& progress = NullProgress());
// The same from a table of at least k_neighbors + 1 neighbours per point (the same graph).
StatusOr<std::vector<Eigen::Vector3f>> OrientNormals(const PointCloud& cloud, const NeighborTable& table,
                                                     std::vector<Eigen::Vector3f> normals,
                                                     const NormalOrientationOptions& options,
                                                     Progress& progress = NullProgress());

}  // namespace symscan
