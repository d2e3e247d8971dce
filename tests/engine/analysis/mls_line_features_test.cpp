// MLS line features on shapes with known answers (thesis 4.2.1).
#include "engine/analysis/mls_line_features.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

using testing::SampleOptions;

constexpr double kSpacing = 0.01;
constexpr double kEpsFeat = 5 * kSpacing;

MlsLineResult Extract(const PointCloud& c) {
  KdTree tree(c.positions);
  auto r = ExtractMlsLineFeatures(c, tree, {.epsilon_feat = kEpsFeat});
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : MlsLineResult{};
}

// Distance from p to the nearest of the 12 edges of the box [0,s]^3, and that edge's axis.
double DistanceToBoxEdge(const Eigen::Vector3f& p, const Eigen::Vector3f& s, int* axis) {
  double best = 1e9;
  for (int ax = 0; ax < 3; ++ax) {
    const int u = (ax + 1) % 3, v = (ax + 2) % 3;
    for (float cu : {0.0f, s[u]})
      for (float cv : {0.0f, s[v]}) {
        const double d = std::hypot(p[u] - cu, p[v] - cv);
        if (d < best) best = d, *axis = ax;
      }
  }
  return best;
}

void ExpectBoxEdges(const MlsLineResult& r, const Eigen::Vector3f& size, double tol) {
  ASSERT_GT(r.samples.size(), 12u * 5u);
  std::array<std::array<int, 4>, 3> per_edge{};  // samples per edge (axis, corner index)
  for (const LineSample& s : r.samples) {
    int axis = 0;
    const double d = DistanceToBoxEdge(s.position, size, &axis);
    EXPECT_LT(d, tol) << "sample off every edge at " << s.position.transpose();
    EXPECT_GT(std::fabs(s.tangent[axis]), 0.95f) << "tangent not along the edge at " << s.position.transpose();
    EXPECT_LT(s.line_curvature, 0.5 / kEpsFeat);
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int k = (s.position[u] > size[u] / 2 ? 1 : 0) + (s.position[v] > size[v] / 2 ? 2 : 0);
    per_edge[axis][k]++;
  }
  // Every one of the 12 edges is found, along most of its length.
  for (int ax = 0; ax < 3; ++ax)
    for (int k = 0; k < 4; ++k) EXPECT_GE(per_edge[ax][k], static_cast<int>(0.5 * size[ax] / kEpsFeat)) << "edge axis " << ax << " corner " << k;
}

TEST(MlsLineFeaturesTest, BoxGivesItsTwelveEdges) {
  const Eigen::Vector3f size(0.6f, 0.5f, 0.4f);
  const auto r = Extract(testing::SampleBox(size.cast<double>(), {.spacing = kSpacing}));
  ExpectBoxEdges(r, size, 0.3 * kEpsFeat);
}

TEST(MlsLineFeaturesTest, NoisyBoxStillGivesItsEdges) {
  const Eigen::Vector3f size(0.6f, 0.5f, 0.4f);
  const auto r = Extract(testing::SampleBox(size.cast<double>(), {.spacing = kSpacing, .noise = 0.5 * kSpacing, .seed = 3}));
  ExpectBoxEdges(r, size, 0.4 * kEpsFeat);
}

TEST(MlsLineFeaturesTest, PlaneGivesNoLines) {
  EXPECT_EQ(Extract(testing::SamplePlane(1, 1, {.spacing = kSpacing})).samples.size(), 0u);
}

TEST(MlsLineFeaturesTest, NoisyPlaneGivesNoLines) {
  EXPECT_EQ(Extract(testing::SamplePlane(1, 1, {.spacing = kSpacing, .noise = 0.5 * kSpacing, .seed = 5})).samples.size(), 0u);
}

void ExpectCylinderRims(const MlsLineResult& r, double radius, double height, double tol) {
  ASSERT_GT(r.samples.size(), 20u);
  int on_rims = 0;
  for (const LineSample& s : r.samples) {
    const double rad = std::hypot(s.position.x(), s.position.y());
    const double dz = std::min<double>(std::fabs(s.position.z()), std::fabs(s.position.z() - height));
    EXPECT_LT(std::hypot(rad - radius, dz), tol) << "sample off the rims at " << s.position.transpose();
    EXPECT_NEAR(s.line_curvature, 1.0 / radius, 0.15 / radius) << "at " << s.position.transpose();
    EXPECT_GT(std::fabs(s.axis.z()), 0.95f);
    ++on_rims;
  }
  // Both rims, most of the circumference.
  EXPECT_GT(on_rims, static_cast<int>(0.6 * 2 * 2 * M_PI * radius / kEpsFeat));
}

TEST(MlsLineFeaturesTest, CylinderGivesArcsOfCurvatureOneOverR) {
  const double r = 0.25, h = 0.4;
  ExpectCylinderRims(Extract(testing::SampleCylinder(r, h, true, {.spacing = kSpacing})), r, h, 0.3 * kEpsFeat);
}

TEST(MlsLineFeaturesTest, NoisyCylinderStillGivesArcs) {
  const double r = 0.25, h = 0.4;
  ExpectCylinderRims(Extract(testing::SampleCylinder(r, h, true, {.spacing = kSpacing, .noise = 0.5 * kSpacing, .seed = 9})), r, h,
                     0.4 * kEpsFeat);
}

TEST(MlsLineFeaturesTest, RejectsBadOptionsAndMissingNormals) {
  PointCloud c = testing::SamplePlane(0.2, 0.2, {.spacing = kSpacing});
  KdTree tree(c.positions);
  EXPECT_EQ(ExtractMlsLineFeatures(c, tree, {.epsilon_feat = -1}).status().code(), StatusCode::kInvalidArgument);
  c.normals.clear();
  EXPECT_EQ(ExtractMlsLineFeatures(c, tree, {.epsilon_feat = kEpsFeat}).status().code(), StatusCode::kFailedPrecondition);
}

TEST(MlsLineFeaturesTest, StopRequestCancels) {
  const auto c = testing::SampleBox({0.5, 0.5, 0.5}, {.spacing = kSpacing});
  KdTree tree(c.positions);
  Progress p;
  p.RequestStop();
  EXPECT_EQ(ExtractMlsLineFeatures(c, tree, {.epsilon_feat = kEpsFeat}, p).status().code(), StatusCode::kCancelled);
}

// Per edge of the box [0,s]^3: how close its samples come to each of its two corners, and the
// widest gap between consecutive samples along it.
struct EdgeReach {
  double corner_gap = 0;  // the larger of the two distances to the corners
  double max_gap = 0;
};
std::vector<EdgeReach> BoxEdgeReach(const MlsLineResult& r, const Eigen::Vector3f& size) {
  std::array<std::array<std::vector<float>, 4>, 3> along{};
  for (const LineSample& s : r.samples) {
    int axis = 0;
    DistanceToBoxEdge(s.position, size, &axis);
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int k = (s.position[u] > size[u] / 2 ? 1 : 0) + (s.position[v] > size[v] / 2 ? 2 : 0);
    along[axis][k].push_back(s.position[axis]);
  }
  std::vector<EdgeReach> out;
  for (int ax = 0; ax < 3; ++ax)
    for (int k = 0; k < 4; ++k) {
      auto& a = along[ax][k];
      std::sort(a.begin(), a.end());
      EdgeReach e;
      if (a.empty()) {
        e.corner_gap = e.max_gap = size[ax];
      } else {
        e.corner_gap = std::max<double>(a.front(), size[ax] - a.back());
        for (std::size_t i = 1; i < a.size(); ++i) e.max_gap = std::max<double>(e.max_gap, a[i] - a[i - 1]);
      }
      out.push_back(e);
    }
  return out;
}

// Near a corner the eps_feat window holds three edges and nothing slips; the smaller window of
// MlsLineOptions::corner_window_scale, traced along each line (trace_rounds), sees one, so lines
// reach towards the corners. Measured: 1.5 eps_feat at worst (2.55 with the eps_feat window
// only; 3.3 with the defaults, which leave both off); smaller windows reach 1.2 but break arcs.
TEST(MlsLineFeaturesTest, EdgesReachTowardsTheirCorners) {
  const Eigen::Vector3f size(0.6f, 0.5f, 0.4f);
  const PointCloud box = testing::SampleBox(size.cast<double>(), {.spacing = kSpacing});
  const KdTree tree(box.positions);
  auto with = ExtractMlsLineFeatures(box, tree, {.epsilon_feat = kEpsFeat, .corner_window_scale = 0.5, .trace_rounds = 4});
  auto without = ExtractMlsLineFeatures(box, tree, {.epsilon_feat = kEpsFeat, .corner_window_scale = 1.0, .trace_rounds = 4});
  auto untraced = ExtractMlsLineFeatures(box, tree, {.epsilon_feat = kEpsFeat});
  ASSERT_TRUE(with.ok() && without.ok() && untraced.ok());
  double worst_with = 0, worst_without = 0, worst_untraced = 0, widest = 0;
  for (const EdgeReach& e : BoxEdgeReach(*untraced, size)) worst_untraced = std::max(worst_untraced, e.corner_gap);
  for (const EdgeReach& e : BoxEdgeReach(*with, size)) worst_with = std::max(worst_with, e.corner_gap), widest = std::max(widest, e.max_gap);
  for (const EdgeReach& e : BoxEdgeReach(*without, size)) worst_without = std::max(worst_without, e.corner_gap);
  std::printf("furthest stop short of a corner: %.2f eps_feat (%.2f without the corner window, %.2f with the defaults); "
              "widest gap %.2f eps_feat\n", worst_with / kEpsFeat, worst_without / kEpsFeat, worst_untraced / kEpsFeat,
              widest / kEpsFeat);
  EXPECT_LE(worst_with, 1.6 * kEpsFeat);
  EXPECT_GT(worst_without, 2.0 * kEpsFeat);
  EXPECT_GT(worst_untraced, 2.0 * kEpsFeat);
  EXPECT_LE(widest, 2.0 * kEpsFeat);
  ExpectBoxEdges(*with, size, 0.3 * kEpsFeat);
}

// With tracing, at noise 0.3 eps_res no straight edge has a gap wider than 2 eps_feat.
TEST(MlsLineFeaturesTest, NoisyBoxEdgesHaveNoWideGaps) {
  const Eigen::Vector3f size(0.6f, 0.5f, 0.4f);
  const PointCloud box = testing::SampleBox(size.cast<double>(), {.spacing = kSpacing, .noise = 0.3 * kSpacing, .seed = 5});
  const KdTree tree(box.positions);
  auto r = ExtractMlsLineFeatures(box, tree, {.epsilon_feat = kEpsFeat, .corner_window_scale = 0.5, .trace_rounds = 4});
  ASSERT_TRUE(r.ok());
  double widest = 0, worst = 0;
  for (const EdgeReach& e : BoxEdgeReach(*r, size)) widest = std::max(widest, e.max_gap), worst = std::max(worst, e.corner_gap);
  std::printf("noise 0.3 eps_res: widest gap %.2f eps_feat, furthest stop short of a corner %.2f eps_feat\n", widest / kEpsFeat,
              worst / kEpsFeat);
  EXPECT_LE(widest, 2.0 * kEpsFeat);
}

}  // namespace
}  // namespace symscan
