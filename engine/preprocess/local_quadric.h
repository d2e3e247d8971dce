// FitLocalQuadric: weighted least-squares height field h(u,v) = a u^2 + b uv + c v^2 + d u +
// e v + f over a neighbourhood, in the tangent frame of a given normal at a given centre.
// Used for mean curvature (thesis 4.2.1), MLS projection (thesis 3.1) and line projection.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/spatial/kd_tree.h"

namespace symscan {

struct LocalQuadric {
  bool ok = false;               // false when the system was singular (too few points)
  double mean_curvature = 0;     // H = (k1 + k2) / 2 at the centre, sign w.r.t. the normal
  double gauss_curvature = 0;    // K = k1 k2
  double height = 0;             // f: offset of the fitted surface along the normal at the centre
  Eigen::Vector3d surface_normal = Eigen::Vector3d::Zero();  // fitted surface normal at the centre
  double total_weight = 0;
};

// `neighbors` index `points`; weights are exp(-|x - center|^2 / (2 sigma^2)).
LocalQuadric FitLocalQuadric(const std::vector<Eigen::Vector3f>& points, const std::vector<Neighbor>& neighbors,
                             const Eigen::Vector3d& center, const Eigen::Vector3d& normal, double sigma);

}  // namespace symscan
