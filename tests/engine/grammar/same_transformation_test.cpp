#include "engine/grammar/same_transformation.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(SameTransformationTest, ComparesMotionsAtTheBoxCorners) {
  const Eigen::Vector3d lo(0, 0, 0), hi(10, 10, 10);
  const RigidTransform a = RigidTransform::Translation(Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(SameTransformation(a, RigidTransform::Translation(Eigen::Vector3d(1.0005, 0, 0)), lo, hi, 1e-3));
  EXPECT_FALSE(SameTransformation(a, RigidTransform::Translation(Eigen::Vector3d(1.01, 0, 0)), lo, hi, 1e-3));
  // A small rotation about the origin moves the far corner by about 10 x angle x sqrt 2.
  auto rotated = RigidTransform::FromLinearTranslation(
      Eigen::AngleAxisd(1e-3, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(1, 0, 0));
  ASSERT_TRUE(rotated.ok());
  EXPECT_FALSE(SameTransformation(a, *rotated, lo, hi, 1e-3));
  EXPECT_TRUE(SameTransformation(a, *rotated, lo, hi, 0.02));
  EXPECT_FALSE(SameTransformation(RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0),
                                  RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0) *
                                      RigidTransform::PlaneReflection(Eigen::Vector3d::UnitY(), 0),
                                  lo, hi, 100));
}

}  // namespace
}  // namespace symscan
