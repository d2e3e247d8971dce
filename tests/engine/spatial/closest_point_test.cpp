#include "engine/spatial/closest_point.h"

#include <random>

#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(ClosestPointTest, EachVoronoiRegionOfATriangle) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto at = [&](double x, double y, double z) { return ClosestPointOnTriangle(Eigen::Vector3d(x, y, z), a, b, c); };
  EXPECT_TRUE(at(0.2, 0.3, 5).isApprox(Eigen::Vector3d(0.2, 0.3, 0)));       // face
  EXPECT_TRUE(at(-1, -1, 0).isApprox(a));                                      // vertex a
  EXPECT_TRUE(at(2, -0.5, 1).isApprox(b));                                     // vertex b
  EXPECT_TRUE(at(-0.1, 3, 0).isApprox(c));                                     // vertex c
  EXPECT_TRUE(at(0.5, -2, 0).isApprox(Eigen::Vector3d(0.5, 0, 0)));           // edge ab
  EXPECT_TRUE(at(-2, 0.5, 0).isApprox(Eigen::Vector3d(0, 0.5, 0)));           // edge ac
  EXPECT_TRUE(at(1, 1, 0).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));            // edge bc
}

TEST(ClosestPointTest, TriangleAnswerIsNoFartherThanAnySampleOfIt) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const double d = (ClosestPointOnTriangle(p, a, b, c) - p).norm();
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; i + j <= 20; ++j) {
        const Eigen::Vector3d q = a + (b - a) * (i / 20.0) + (c - a) * (j / 20.0);
        ASSERT_LE(d, (q - p).norm() + 1e-9) << trial;
      }
  }
}

TEST(ClosestPointTest, Segment) {
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0);
  EXPECT_TRUE(ClosestPointOnSegment(Eigen::Vector3d(1, 3, 0), a, b).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(ClosestPointOnSegment(Eigen::Vector3d(-1, 1, 0), a, b).isApprox(a));
  EXPECT_TRUE(ClosestPointOnSegment(Eigen::Vector3d(5, 0, 1), a, b).isApprox(b));
  EXPECT_TRUE(ClosestPointOnSegment(Eigen::Vector3d(5, 0, 1), a, a).isApprox(a));
}

}  // namespace
}  // namespace symscan
