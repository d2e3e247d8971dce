#include "engine/matching/base_matching.h"

#include <cmath>

namespace symscan {

Status BaseMatchOptions::Validate() const {
  if (!(curvature_tolerance > 0)) return InvalidArgumentError("BaseMatchOptions.curvature_tolerance must be > 0");
  if (!(angle_tolerance > 0 && angle_tolerance <= M_PI / 2)) return InvalidArgumentError("BaseMatchOptions.angle_tolerance must be in (0, pi/2]");
  if (!(normal_tolerance >= 0 && normal_tolerance <= 2)) return InvalidArgumentError("BaseMatchOptions.normal_tolerance must be in [0, 2]");
  return Status::Ok();
}

bool DescriptorsMatch(const BaseDescriptor& a, const BaseDescriptor& b, const BaseMatchOptions& o) {
  if (std::fabs(a.curvature_a - b.curvature_a) > o.curvature_tolerance) return false;
  if (std::fabs(a.curvature_b - b.curvature_b) > o.curvature_tolerance) return false;
  if (std::fabs(a.surface_curvature - b.surface_curvature) > o.curvature_tolerance) return false;
  if (a.both_straight && b.both_straight && std::fabs(a.angle - b.angle) > o.angle_tolerance) return false;
  if (o.normal_tolerance > 0) {
    const auto tol = static_cast<float>(o.normal_tolerance);
    if ((a.normal_a - b.normal_a).cwiseAbs().maxCoeff() > tol || (a.normal_b - b.normal_b).cwiseAbs().maxCoeff() > tol)
      return false;
  }
  return a.both_straight == b.both_straight;
}

RigidTransform AlignBases(const Base& from, const Base& to) {
  const Eigen::Matrix3d f = from.frame.cast<double>(), t = to.frame.cast<double>();
  const Eigen::Matrix3d r = t * f.transpose();  // frames are orthonormal: inverse = transpose
  const Eigen::Vector3d trans = to.corner.cast<double>() - r * from.corner.cast<double>();
  return RigidTransform::Orthonormalized(r, trans);
}

}  // namespace symscan
