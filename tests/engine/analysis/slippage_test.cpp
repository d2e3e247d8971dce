// Slippage eigen-structure for the Figure 2.1 cases (thesis 2.2).
#include "engine/analysis/slippage.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

using testing::SampleOptions;

SlippageAnalysis Analyze(const PointCloud& c) {
  std::vector<Eigen::Vector3d> p, n;
  for (std::size_t i = 0; i < c.size(); ++i) p.push_back(c.positions[i].cast<double>()), n.push_back(c.normals[i].cast<double>());
  return AnalyzeSlippage(p, n);
}

constexpr double kZero = 1e-4;  // relative eigenvalue counted as slippable

TEST(SlippageTest, PlaneHasTwoTranslationsAndOneRotation) {
  const auto a = Analyze(testing::SamplePlane(1, 1, {.spacing = 0.02}));
  ASSERT_EQ(a.SlippableCount(kZero), 3);
  for (int i = 0; i < 3; ++i) {
    const SlippableMotion m = a.Motion(i);
    // Slippable motions of the plane z=0: translations in x/y and rotation about z.
    EXPECT_NEAR(m.translation.z(), 0.0, 1e-6);
    EXPECT_NEAR(m.rotation.x(), 0.0, 1e-6);
    EXPECT_NEAR(m.rotation.y(), 0.0, 1e-6);
  }
}

TEST(SlippageTest, SphereHasThreeRotations) {
  const auto a = Analyze(testing::SampleSphere(1.0, {.spacing = 0.05}));
  ASSERT_EQ(a.SlippableCount(kZero), 3);
  for (int i = 0; i < 3; ++i) {
    const SlippableMotion m = a.Motion(i);
    // Pure rotations about the centre: velocity at the centre is zero.
    EXPECT_LT(m.VelocityAt(Eigen::Vector3d::Zero()).norm(), 1e-3);
    EXPECT_GT(m.rotation.norm(), 0.5);
  }
}

TEST(SlippageTest, CylinderHasRotationAndTranslationAlongAxis) {
  const auto a = Analyze(testing::SampleCylinder(0.5, 2.0, false, {.spacing = 0.02}));
  ASSERT_EQ(a.SlippableCount(kZero), 2);
  // The null space is spanned by the rotation about z and the translation along z.
  for (int i = 0; i < 2; ++i) {
    const SlippableMotion m = a.Motion(i);
    EXPECT_NEAR(m.rotation.x(), 0.0, 1e-4);
    EXPECT_NEAR(m.rotation.y(), 0.0, 1e-4);
    const Eigen::Vector3d v0 = m.VelocityAt(Eigen::Vector3d(0, 0, 1));  // on the axis
    EXPECT_NEAR(v0.x(), 0.0, 1e-4);
    EXPECT_NEAR(v0.y(), 0.0, 1e-4);
  }
}

TEST(SlippageTest, HelicoidHasOneScrewMotion) {
  const double pitch = 0.5;
  const auto a = Analyze(testing::SampleHelicoid(0.2, 1.0, pitch, 1.5, {.spacing = 0.02}));
  ASSERT_EQ(a.SlippableCount(kZero), 1);
  const SlippableMotion m = a.Motion(0);
  // Screw about z: rotation w along z and velocity on the axis w * pitch / (2 pi) along z.
  EXPECT_NEAR(std::fabs(m.rotation.normalized().z()), 1.0, 1e-3);
  const Eigen::Vector3d v_axis = m.VelocityAt(Eigen::Vector3d::Zero());
  EXPECT_NEAR(v_axis.z() / m.rotation.z(), pitch / (2 * M_PI), 1e-3);
}

TEST(SlippageTest, SurfaceOfRevolutionHasOneRotation) {
  const auto a = Analyze(testing::SampleRevolution(0.5, 0.3, 0.7, 1.5, {.spacing = 0.02}));
  ASSERT_EQ(a.SlippableCount(kZero), 1);
  const SlippableMotion m = a.Motion(0);
  EXPECT_NEAR(std::fabs(m.rotation.normalized().z()), 1.0, 1e-3);
  EXPECT_LT(m.VelocityAt(Eigen::Vector3d(0, 0, 0.7)).norm(), 1e-3);
}

TEST(SlippageTest, BoxCornerIsNotSlippable) {
  const auto a = Analyze(testing::SampleBox({1, 1, 1}, {.spacing = 0.05}));
  EXPECT_EQ(a.SlippableCount(kZero), 0);
}

TEST(SlippageTest, CircularArcCurvatureIsOneOverRadius) {
  // A cylinder rim (side + cap) slips only by rotation; the path curvature at the rim is 1/r.
  const double r = 0.4;
  const auto c = testing::SampleCylinder(r, 0.3, true, {.spacing = 0.01});
  PointCloud top;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.positions[i].z() > 0.15f) top.positions.push_back(c.positions[i]), top.normals.push_back(c.normals[i]);
  const auto a = Analyze(top);
  ASSERT_EQ(a.SlippableCount(kZero), 1);
  EXPECT_NEAR(a.Motion(0).CurvatureAt(Eigen::Vector3d(r, 0, 0.3)), 1.0 / r, 1e-3);
}

TEST(SlippageTest, WindowedAnalysisUsesTheNeighbourhood) {
  const auto box = testing::SampleBox({1, 1, 1}, {.spacing = 0.01});
  KdTree tree(box.positions);
  std::vector<Neighbor> scratch;
  // On an edge (x = 1, y = 1, z = 0.5): one slippable motion, translation along z.
  const auto a = AnalyzeSlippageAt(box.positions, box.normals, tree, Eigen::Vector3d(1, 1, 0.5), {.sigma = 0.05}, scratch);
  EXPECT_EQ(a.SlippableCount(1e-3), 1);
  const SlippableMotion m = a.Motion(0);
  EXPECT_NEAR(std::fabs(m.VelocityAt(Eigen::Vector3d(1, 1, 0.5)).normalized().z()), 1.0, 1e-3);
  EXPECT_NEAR(m.CurvatureAt(Eigen::Vector3d(1, 1, 0.5)), 0.0, 1e-2);
  EXPECT_TRUE(SlippageOptions{.sigma = 0.0}.Validate().code() == StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
