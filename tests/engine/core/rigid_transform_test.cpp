#include "engine/core/rigid_transform.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

RigidTransform Rot(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  return *RigidTransform::FromLinearTranslation(Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(), t);
}

TEST(RigidTransformTest, ComposeInvertApply) {
  const RigidTransform a = Rot(0.7, {1, 2, 3}, {1, -2, 0.5});
  const RigidTransform b = Rot(-1.1, {0, 1, 0}, {0.3, 0, 4});
  const Eigen::Vector3d x(0.2, -0.4, 1.5);
  EXPECT_TRUE((a * b).Apply(x).isApprox(a.Apply(b.Apply(x)), 1e-12));
  EXPECT_TRUE((a * a.Inverse()).matrix().isApprox(Eigen::Matrix4d::Identity(), 1e-12));
  EXPECT_TRUE(a.Inverse().Apply(a.Apply(x)).isApprox(x, 1e-12));
  EXPECT_FALSE(a.is_reflection());
}

TEST(RigidTransformTest, ReflectionFlagFollowsDeterminant) {
  const RigidTransform m = RigidTransform::PlaneReflection({1, 0, 0}, 2.0);
  EXPECT_TRUE(m.is_reflection());
  EXPECT_TRUE(m.Apply({3, 1, 1}).isApprox(Eigen::Vector3d(1, 1, 1)));
  EXPECT_TRUE((m * m).matrix().isApprox(Eigen::Matrix4d::Identity(), 1e-12));
  EXPECT_FALSE((m * m).is_reflection());
  const RigidTransform r = Rot(0.3, {0, 0, 1}, {0, 0, 0});
  EXPECT_TRUE((m * r).is_reflection());
  EXPECT_TRUE((m * r).Inverse().is_reflection());
}

TEST(RigidTransformTest, RejectsNonOrthogonalAndBadMatrices) {
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  s(0, 0) = 2;
  EXPECT_EQ(RigidTransform::FromLinearTranslation(s, Eigen::Vector3d::Zero()).status().code(), StatusCode::kInvalidArgument);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(3, 0) = 1;
  EXPECT_EQ(RigidTransform::FromMatrix(m).status().code(), StatusCode::kInvalidArgument);
  m = Eigen::Matrix4d::Identity();
  m(0, 3) = std::nan("");
  EXPECT_FALSE(RigidTransform::FromMatrix(m).ok());
}

TEST(RigidTransformTest, OrthonormalizedProjectsAndKeepsReflection) {
  Eigen::Matrix3d noisy = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  noisy(0, 1) += 1e-3;
  const RigidTransform t = RigidTransform::Orthonormalized(noisy, {1, 2, 3});
  EXPECT_LT((t.linear().transpose() * t.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  Eigen::Matrix3d refl = Eigen::Matrix3d::Identity();
  refl(2, 2) = -1.001;
  EXPECT_TRUE(RigidTransform::Orthonormalized(refl, Eigen::Vector3d::Zero()).is_reflection());
}

TEST(RigidTransformTest, RowMajorMatchesMatrix) {
  const RigidTransform a = Rot(0.7, {1, 2, 3}, {1, -2, 0.5});
  const auto rm = a.RowMajor();
  const Eigen::Matrix4d m = a.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(rm[r * 4 + c], m(r, c));
  EXPECT_NEAR(a.RotationAngleTo(a), 0.0, 1e-7);
}

}  // namespace
}  // namespace symscan
