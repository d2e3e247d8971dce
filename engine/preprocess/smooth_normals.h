// SmoothNormals: Gaussian low-pass filter of (oriented) normals, n'_i = normalize(sum_j w_ij n_j),
// w_ij = exp(-|x_i - x_j|^2 / (2 sigma^2)). The thesis band-limits normals to the analysis
// scale before slippage (3.1.1, Fig. 3.2); without it, PCA-normal noise on scans makes planes
// look non-slippable and edges look slippable in more than one direction.
//
// Beyond the thesis: the filter is bilateral in the normal. Neighbours whose normal is more
// than `max_angle_deg` from the point's own (either orientation) are left out, so the filter
// averages noise within a surface but does not blur across a crease. A plain Gaussian turns the
// normals of a short wall (a letter standing 12 eps_res proud of a plate, sampled more sparsely
// than the surfaces around it) towards its neighbours', and the wall stops constraining the
// slippage of the edge above it.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct NormalSmoothingOptions {
  double sigma = 0;            // Gaussian std. dev. (input units); > 0
  int max_neighbors = 64;      // nearest neighbours used (within 2 sigma); [4, 1000]
  double max_angle_deg = 90;   // neighbours' normals further off are not averaged; (0, 90]; 90 = plain Gaussian
  Status Validate() const;
};

StatusOr<std::vector<Eigen::Vector3f>> SmoothNormals(const PointCloud& cloud, const KdTree& tree,
                                                     const NormalSmoothingOptions& options,
                                                     Progress& progress = NullProgress());

}  // namespace symscan
