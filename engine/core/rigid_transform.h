// RigidTransform: an isometry x -> R x + t with R orthogonal, det(R) = +1 (proper rotation)
// or -1 (reflection). The reflection flag is explicit and always equals det(R) < 0; it is how
// mirror symmetries (thesis 4.2.2, bases stored in both orderings) are reported.
#pragma once

#include <array>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/status.h"

namespace symscan {

class RigidTransform {
 public:
  RigidTransform() = default;  // identity

  // Builds from an orthogonal matrix and translation. Fails if `linear` is not orthogonal
  // within `tolerance` (max abs entry of R^T R - I).
  static StatusOr<RigidTransform> FromLinearTranslation(const Eigen::Matrix3d& linear,
                                                        const Eigen::Vector3d& translation,
                                                        double tolerance = 1e-6);
  // Builds from a 4x4 matrix whose last row is (0 0 0 1).
  static StatusOr<RigidTransform> FromMatrix(const Eigen::Matrix4d& m, double tolerance = 1e-6);
  // Nearest rigid transform (SVD projection); keeps the reflection if det(linear) < 0.
  static RigidTransform Orthonormalized(const Eigen::Matrix3d& linear, const Eigen::Vector3d& translation);
  static RigidTransform Translation(const Eigen::Vector3d& t);
  // Reflection through the plane {x : n.x = d}, n unit.
  static RigidTransform PlaneReflection(const Eigen::Vector3d& n, double d);

  const Eigen::Matrix3d& linear() const { return linear_; }
  const Eigen::Vector3d& translation() const { return translation_; }
  bool is_reflection() const { return reflection_; }
  Eigen::Matrix4d matrix() const;
  // Row-major 4x4 as 16 numbers (the output contract of result.json).
  std::array<double, 16> RowMajor() const;

  Eigen::Vector3d Apply(const Eigen::Vector3d& x) const { return linear_ * x + translation_; }
  Eigen::Vector3d ApplyToVector(const Eigen::Vector3d& v) const { return linear_ * v; }
  // (this * other)(x) = this(other(x)).
  RigidTransform operator*(const RigidTransform& other) const;
  RigidTransform Inverse() const;

  // Rotation angle of the proper part in radians, and translation norm, as error measures.
  double RotationAngleTo(const RigidTransform& other) const;

 private:
  RigidTransform(const Eigen::Matrix3d& l, const Eigen::Vector3d& t);
  Eigen::Matrix3d linear_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
  bool reflection_ = false;
};

}  // namespace symscan
