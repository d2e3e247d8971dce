#include "engine/preprocess/mean_curvature.h"

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(MeanCurvatureTest, SphereAndCylinderAndPlane) {
  const double r = 0.5;
  const PointCloud sphere = testing::SampleSphere(r, {.spacing = 0.01});
  KdTree ts(sphere.positions);
  auto hs = EstimateMeanCurvature(sphere, ts, {.k_neighbors = 24, .sigma = 0.015});
  ASSERT_TRUE(hs.ok());
  // |H| = 1/r on a sphere and 1/(2r) on a cylinder (the sign depends on the normal's side).
  for (std::size_t i = 0; i < sphere.size(); i += 97) EXPECT_NEAR(std::fabs((*hs)[i]), 1.0 / r, 0.05 / r);
  const PointCloud cyl = testing::SampleCylinder(r, 1.0, false, {.spacing = 0.01});
  KdTree tc(cyl.positions);
  auto hc = EstimateMeanCurvature(cyl, tc, {.k_neighbors = 24, .sigma = 0.015});
  ASSERT_TRUE(hc.ok());
  for (std::size_t i = 0; i < cyl.size(); i += 97) {
    if (cyl.positions[i].z() < 0.05f || cyl.positions[i].z() > 0.95f) continue;  // open ends
    EXPECT_NEAR(std::fabs((*hc)[i]), 0.5 / r, 0.05 / r);
  }
  const PointCloud plane = testing::SamplePlane(1, 1, {.spacing = 0.01});
  KdTree tp(plane.positions);
  auto hp = EstimateMeanCurvature(plane, tp, {.k_neighbors = 24, .sigma = 0.015});
  ASSERT_TRUE(hp.ok());
  for (float h : *hp) EXPECT_NEAR(h, 0.0f, 1e-3f);
}

}  // namespace
}  // namespace symscan
