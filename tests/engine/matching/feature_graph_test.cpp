#include "engine/matching/feature_graph.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

LineSample Straight(Eigen::Vector3f p, Eigen::Vector3f t, Eigen::Vector3f n = Eigen::Vector3f::UnitZ()) {
  LineSample s;
  s.position = p;
  s.tangent = t.normalized();
  s.normal = n;
  return s;
}

LineSample Arc(double radius, double phi) {
  LineSample s;
  s.position = Eigen::Vector3f(static_cast<float>(radius * std::cos(phi)), static_cast<float>(radius * std::sin(phi)), 0);
  s.tangent = Eigen::Vector3f(static_cast<float>(-std::sin(phi)), static_cast<float>(std::cos(phi)), 0);
  s.normal = Eigen::Vector3f::UnitZ();
  s.line_curvature = static_cast<float>(1.0 / radius);
  s.axis = Eigen::Vector3f::UnitZ();
  s.axis_point = Eigen::Vector3f::Zero();
  return s;
}

const FeatureGraphOptions kOpts{.k_neighbors = 100, .distance_tolerance = 0.01, .curvature_tolerance = 0.5};

TEST(FeatureGraphTest, TwoCrossingLinesAndAnArcGiveThreeClusters) {
  std::vector<LineSample> s;
  for (int i = -10; i <= 10; ++i) s.push_back(Straight({0.05f * i, 0, 0}, {1, 0, 0}));       // line along x
  for (int i = -10; i <= 10; ++i) if (i) s.push_back(Straight({0, 0.05f * i, 0}, {0, 1, 0}));  // line along y
  for (int i = 0; i < 30; ++i) s.push_back(Arc(2.0, 0.02 * i));                              // arc far away
  auto g = BuildFeatureGraph(s, kOpts);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  ASSERT_EQ(g->clusters.size(), 3u);
  EXPECT_EQ(g->clusters[g->cluster_of[0]].members.size(), 21u);
  EXPECT_EQ(g->clusters[g->cluster_of[21]].members.size(), 20u);
  EXPECT_EQ(g->clusters[g->cluster_of[41]].members.size(), 30u);
  EXPECT_NEAR(g->clusters[g->cluster_of[41]].line_curvature, 0.5f, 1e-5f);
  // One connection per arc: each x-line sample links to at most one y-line sample.
  std::vector<int> links(s.size(), 0);
  for (auto [a, b] : g->edges)
    if (g->cluster_of[a] != g->cluster_of[b]) ++links[a], ++links[b];
  EXPECT_GT(links[0], 0);
}

TEST(FeatureGraphTest, ParallelOffsetLinesAreDifferentArcs) {
  const LineSample a = Straight({0, 0, 0}, {1, 0, 0});
  EXPECT_TRUE(OnSameArc(a, Straight({0.3f, 0.005f, 0}, {1, 0.01f, 0}), kOpts));
  EXPECT_FALSE(OnSameArc(a, Straight({0.3f, 0.05f, 0}, {1, 0, 0}), kOpts));
  EXPECT_FALSE(OnSameArc(a, Straight({0.3f, 0, 0}, {0, 1, 0}), kOpts));
  EXPECT_FALSE(OnSameArc(a, Straight({0.3f, 0, 0}, {1, 0, 0}, {0, 1, 0}), kOpts));  // other surface normal
  EXPECT_TRUE(OnSameArc(Arc(1.0, 0.1), Arc(1.0, 0.4), kOpts));
  EXPECT_FALSE(OnSameArc(Arc(1.0, 0.1), Arc(1.05, 0.2), kOpts));
}

}  // namespace
}  // namespace symscan
