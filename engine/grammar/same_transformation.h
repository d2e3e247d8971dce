// SameTransformation: whether two rigid motions are the same on a bounded model: the same
// handedness, and every corner of the box [lo, hi] moved to points within `tolerance` of each
// other (so a small angle far from the origin counts as much as it moves the model). Pure.
#pragma once

#include <Eigen/Core>

#include "engine/core/rigid_transform.h"

namespace symscan {

inline bool SameTransformation(const RigidTransform& a, const RigidTransform& b, const Eigen::Vector3d& lo,
                               const Eigen::Vector3d& hi, double tolerance) {
  if (a.is_reflection() != b.is_reflection()) return false;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d x((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(), (corner & 4) ? hi.z() : lo.z());
    if ((a.Apply(x) - b.Apply(x)).norm() > tolerance) return false;
  }
  return true;
}

}  // namespace symscan
