#include "engine/matching/bases.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

// An "L": one line along +x and one along +y meeting at `corner`, plus a parallel x-line.
std::vector<LineSample> Corner(const Eigen::Vector3f& corner) {
  std::vector<LineSample> s;
  for (int i = 1; i <= 8; ++i) {
    LineSample a;
    a.position = corner + Eigen::Vector3f(0.05f * i, 0, 0);
    a.tangent = Eigen::Vector3f::UnitX();
    s.push_back(a);
  }
  for (int i = 1; i <= 8; ++i) {
    LineSample b;
    b.position = corner + Eigen::Vector3f(0, 0.05f * i, 0);
    b.tangent = -Eigen::Vector3f::UnitY();  // sign of a tangent is arbitrary
    s.push_back(b);
  }
  for (int i = 1; i <= 8; ++i) {
    LineSample c;
    c.position = corner + Eigen::Vector3f(0.05f * i, 0.1f, 0);
    c.tangent = Eigen::Vector3f::UnitX();
    s.push_back(c);
  }
  return s;
}

TEST(BasesTest, PerpendicularLinesGiveTwoMirroredBasesParallelLinesNone) {
  const auto s = Corner({1, 2, 3});
  auto g = BuildFeatureGraph(s, {.k_neighbors = 100, .distance_tolerance = 0.005, .curvature_tolerance = 1});
  ASSERT_TRUE(g.ok());
  ASSERT_EQ(g->clusters.size(), 3u);
  auto bases = ExtractBases(s, *g, {.min_cluster_segments = 4});
  ASSERT_TRUE(bases.ok());
  // (x, y), (y, x), (y, x2), (x2, y); the parallel pair (x, x2) is slippable and gives none.
  ASSERT_EQ(bases->size(), 4u);
  const Base& b0 = (*bases)[0];
  EXPECT_LT((b0.corner - Eigen::Vector3f(1, 2, 3)).norm(), 1e-4f);
  EXPECT_TRUE(b0.frame.col(0).isApprox(Eigen::Vector3f::UnitX(), 1e-5f));  // toward the cluster
  EXPECT_TRUE(b0.frame.col(1).isApprox(Eigen::Vector3f::UnitY(), 1e-5f));
  EXPECT_NEAR(b0.descriptor.angle, M_PI / 2, 1e-5);
  EXPECT_TRUE(b0.descriptor.both_straight);
  const Base& b1 = (*bases)[1];
  EXPECT_EQ(b1.cluster_a, b0.cluster_b);
  // Third axes follow the surface normal (+z); the swapped base has the other handedness.
  EXPECT_TRUE(b0.frame.col(2).isApprox(Eigen::Vector3f::UnitZ(), 1e-5f));
  EXPECT_TRUE(b1.frame.col(2).isApprox(Eigen::Vector3f::UnitZ(), 1e-5f));
  EXPECT_NEAR(b0.frame.determinant(), 1.0f, 1e-5f);
  EXPECT_NEAR(b1.frame.determinant(), -1.0f, 1e-5f);
  // Clusters with too few segments give no bases.
  EXPECT_TRUE(ExtractBases(s, *g, {.min_cluster_segments = 9})->empty());
}

TEST(BasesTest, LineNormalsAreStoredInTheFrameAndMoveWithIt) {
  const auto s = Corner({1, 2, 3});
  auto g = BuildFeatureGraph(s, {.k_neighbors = 100, .distance_tolerance = 0.005, .curvature_tolerance = 1});
  ASSERT_TRUE(g.ok());
  auto bases = ExtractBases(s, *g, {.min_cluster_segments = 4});
  ASSERT_TRUE(bases.ok());
  ASSERT_FALSE(bases->empty());
  // Every sample's normal is +z, the third axis of every frame here.
  for (const Base& b : *bases) {
    EXPECT_TRUE(b.descriptor.normal_a.isApprox(Eigen::Vector3f::UnitZ(), 1e-5f));
    EXPECT_TRUE(b.descriptor.normal_b.isApprox(Eigen::Vector3f::UnitZ(), 1e-5f));
  }
  // Rotated and mirrored, the corner gives the same frame coordinates of its normals.
  const Eigen::Matrix3f rot = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, -1).normalized()).toRotationMatrix();
  const Eigen::Matrix3f mirror = rot * Eigen::Vector3f(-1, 1, 1).asDiagonal();
  auto moved = s;
  for (auto& x : moved) {
    x.position = mirror * x.position + Eigen::Vector3f(4, -1, 2);
    x.tangent = mirror * x.tangent;
    x.normal = mirror * x.normal;
  }
  auto gm = BuildFeatureGraph(moved, {.k_neighbors = 100, .distance_tolerance = 0.005, .curvature_tolerance = 1});
  ASSERT_TRUE(gm.ok());
  auto mb = ExtractBases(moved, *gm, {.min_cluster_segments = 4});
  ASSERT_TRUE(mb.ok());
  ASSERT_EQ(mb->size(), bases->size());
  for (const Base& b : *mb) {
    EXPECT_NEAR(b.descriptor.normal_a.z(), 1.0f, 1e-4f);
    EXPECT_NEAR(b.descriptor.normal_b.z(), 1.0f, 1e-4f);
  }
}

}  // namespace
}  // namespace symscan
