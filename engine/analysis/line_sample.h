// LineSample: one point of a point-sampled feature line (thesis 4.2.1 output, 4.3.2 input).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace symscan {

struct LineSample {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // relative frame of the cloud
  Eigen::Vector3f tangent = Eigen::Vector3f::UnitX();  // unit, along the line (sign arbitrary)
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();   // unit surface normal, orthogonal to tangent
  // Curvature of the line itself (1/radius of the circular arc; 0 = straight), 1/length units.
  float line_curvature = 0;
  // Mean curvature of the surface at the line (window eps_feat), signed w.r.t. `normal`.
  float surface_curvature = 0;
  // Centre of curvature's axis for arcs: the rotation axis of the slippable motion passes
  // through `axis_point` along `axis` (both zero for straight lines).
  Eigen::Vector3f axis = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis_point = Eigen::Vector3f::Zero();
  // 1 - lambda_1/lambda_2 in [0, 1]: how clearly the region is 1-D slippable.
  float strength = 0;
};

}  // namespace symscan
