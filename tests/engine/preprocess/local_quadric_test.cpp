#include "engine/preprocess/local_quadric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace symscan {
namespace {

// A grid of (2n+1)^2 points (x, y, height(x, y)) around the origin, and all of them as the
// neighbourhood.
struct Patch {
  std::vector<Eigen::Vector3f> points;
  std::vector<Neighbor> neighbors;
};

Patch HeightField(const std::function<double(double, double)>& height, int n = 6, double step = 0.01) {
  Patch p;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) {
      const double x = i * step, y = j * step;
      p.neighbors.emplace_back(static_cast<std::uint32_t>(p.points.size()), 0.0f);
      p.points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(height(x, y)));
    }
  return p;
}

TEST(LocalQuadricTest, APlaneHasNoCurvatureAndItsOwnNormal) {
  const Patch p = HeightField([](double, double) { return 0.0; });
  const LocalQuadric q = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03);
  ASSERT_TRUE(q.ok);
  EXPECT_NEAR(q.mean_curvature, 0, 1e-6);
  EXPECT_NEAR(q.gauss_curvature, 0, 1e-6);
  EXPECT_NEAR(q.height, 0, 1e-7);
  EXPECT_TRUE(q.surface_normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-6));
}

TEST(LocalQuadricTest, HeightIsTheSurfaceOffsetAlongTheNormal) {
  const Patch p = HeightField([](double, double) { return 0.004; });
  const LocalQuadric q = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03);
  ASSERT_TRUE(q.ok);
  EXPECT_NEAR(q.height, 0.004, 1e-6);
  // Seen from the other side, the surface is below the centre.
  const LocalQuadric below = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ(), 0.03);
  ASSERT_TRUE(below.ok);
  EXPECT_NEAR(below.height, -0.004, 1e-6);
}

TEST(LocalQuadricTest, ATiltedPlaneTiltsTheFittedNormal) {
  const Patch p = HeightField([](double x, double y) { return 0.2 * x - 0.1 * y; });
  // A normal that is off by a little (and not unit length) still gives the plane's normal.
  const LocalQuadric q = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 3), 0.03);
  ASSERT_TRUE(q.ok);
  EXPECT_TRUE(q.surface_normal.isApprox(Eigen::Vector3d(-0.2, 0.1, 1).normalized(), 1e-5)) << q.surface_normal.transpose();
  EXPECT_NEAR(q.mean_curvature, 0, 1e-4);
}

TEST(LocalQuadricTest, AParaboloidGivesItsCurvaturesAtTheApex) {
  // z = a x^2 + b y^2: H = a + b, K = 4 a b at the apex with the normal +z.
  const double a = 2.0, b = -0.5;
  const Patch p = HeightField([&](double x, double y) { return a * x * x + b * y * y; });
  const LocalQuadric q = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03);
  ASSERT_TRUE(q.ok);
  EXPECT_NEAR(q.mean_curvature, a + b, 1e-3);
  EXPECT_NEAR(q.gauss_curvature, 4 * a * b, 1e-2);
  EXPECT_NEAR(q.height, 0, 1e-6);
  // The sign of H follows the normal.
  const LocalQuadric flipped = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ(), 0.03);
  ASSERT_TRUE(flipped.ok);
  EXPECT_NEAR(flipped.mean_curvature, -(a + b), 1e-3);
  EXPECT_NEAR(flipped.gauss_curvature, 4 * a * b, 1e-2);
}

TEST(LocalQuadricTest, ASphereCurvesAwayFromItsOutwardNormal) {
  const double r = 0.2;
  const Patch p = HeightField([&](double x, double y) { return std::sqrt(r * r - x * x - y * y) - r; });
  const LocalQuadric q = FitLocalQuadric(p.points, p.neighbors, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03);
  ASSERT_TRUE(q.ok);
  EXPECT_NEAR(q.mean_curvature, -1 / r, 0.03 / r);
  EXPECT_NEAR(q.gauss_curvature, 1 / (r * r), 0.06 / (r * r));
}

TEST(LocalQuadricTest, WeightsAreGaussianInTheDistanceToTheCentre) {
  const Patch p = HeightField([](double, double) { return 0.0; }, 2, 0.01);
  const double sigma = 0.02;
  const Eigen::Vector3d centre(0.005, 0, 0.001);
  double expected = 0;
  for (const auto& x : p.points) expected += std::exp(-(x.cast<double>() - centre).squaredNorm() / (2 * sigma * sigma));
  const LocalQuadric q = FitLocalQuadric(p.points, p.neighbors, centre, Eigen::Vector3d::UnitZ(), sigma);
  ASSERT_TRUE(q.ok);
  EXPECT_NEAR(q.total_weight, expected, 1e-9);
  EXPECT_NEAR(q.height, -0.001, 1e-6);  // measured from the centre
}

TEST(LocalQuadricTest, TooFewOrCollinearPointsAreNotFitted) {
  const Patch p = HeightField([](double, double) { return 0.0; });
  const std::vector<Neighbor> five(p.neighbors.begin(), p.neighbors.begin() + 5);
  const LocalQuadric few = FitLocalQuadric(p.points, five, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03);
  EXPECT_FALSE(few.ok);
  EXPECT_EQ(few.total_weight, 0.0);
  EXPECT_FALSE(FitLocalQuadric(p.points, {}, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03).ok);
  // Twenty points on one line: the quadric across the line is undetermined.
  std::vector<Eigen::Vector3f> line;
  std::vector<Neighbor> all;
  for (int i = 0; i < 20; ++i) {
    all.emplace_back(static_cast<std::uint32_t>(i), 0.0f);
    line.emplace_back(0.01f * (i - 10), 0.0f, 0.0f);
  }
  EXPECT_FALSE(FitLocalQuadric(line, all, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03).ok);
}

}  // namespace
}  // namespace symscan
