#include "engine/core/rigid_transform.h"

#include <Eigen/SVD>
#include <cmath>
#include <string>

namespace symscan {

RigidTransform::RigidTransform(const Eigen::Matrix3d& l, const Eigen::Vector3d& t)
    : linear_(l), translation_(t), reflection_(l.determinant() < 0.0) {}

StatusOr<RigidTransform> RigidTransform::FromLinearTranslation(const Eigen::Matrix3d& linear,
                                                               const Eigen::Vector3d& translation,
                                                               double tolerance) {
  if (!linear.allFinite() || !translation.allFinite()) {
    return InvalidArgumentError("RigidTransform: non-finite entries");
  }
  const double err = (linear.transpose() * linear - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > tolerance) {
    return InvalidArgumentError("RigidTransform: linear part is not orthogonal (|R^T R - I| = " +
                                std::to_string(err) + ")");
  }
  return RigidTransform(linear, translation);
}

StatusOr<RigidTransform> RigidTransform::FromMatrix(const Eigen::Matrix4d& m, double tolerance) {
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance) {
    return InvalidArgumentError("RigidTransform: last row of the 4x4 matrix is not (0 0 0 1)");
  }
  return FromLinearTranslation(m.topLeftCorner<3, 3>(), m.topRightCorner<3, 1>(), tolerance);
}

RigidTransform RigidTransform::Orthonormalized(const Eigen::Matrix3d& linear, const Eigen::Vector3d& translation) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(linear, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  return RigidTransform(r, translation);
}

RigidTransform RigidTransform::Translation(const Eigen::Vector3d& t) {
  return RigidTransform(Eigen::Matrix3d::Identity(), t);
}

RigidTransform RigidTransform::PlaneReflection(const Eigen::Vector3d& n, double d) {
  const Eigen::Vector3d u = n.normalized();
  const Eigen::Matrix3d h = Eigen::Matrix3d::Identity() - 2.0 * u * u.transpose();
  return RigidTransform(h, 2.0 * d * u);
}

Eigen::Matrix4d RigidTransform::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = linear_;
  m.topRightCorner<3, 1>() = translation_;
  return m;
}

std::array<double, 16> RigidTransform::RowMajor() const {
  std::array<double, 16> out{};
  const Eigen::Matrix4d m = matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[r * 4 + c] = m(r, c);
  return out;
}

RigidTransform RigidTransform::operator*(const RigidTransform& other) const {
  return RigidTransform(linear_ * other.linear_, linear_ * other.translation_ + translation_);
}

RigidTransform RigidTransform::Inverse() const {
  const Eigen::Matrix3d rt = linear_.transpose();
  return RigidTransform(rt, -(rt * translation_));
}

double RigidTransform::RotationAngleTo(const RigidTransform& other) const {
  const Eigen::Matrix3d d = linear_.transpose() * other.linear_;
  const double c = std::clamp((d.trace() - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c);
}

}  // namespace symscan
