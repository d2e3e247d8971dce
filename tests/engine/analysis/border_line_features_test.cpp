// Border line features on surfaces with known borders (ExtractBorderLineFeatures).
#include "engine/analysis/border_line_features.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace symscan {
namespace {

constexpr double kSpacing = 0.01;
constexpr double kEpsFeat = 5 * kSpacing;

BorderLineOptions Options() {
  BorderLineOptions o;
  o.epsilon_res = kSpacing;
  o.epsilon_feat = kEpsFeat;
  return o;
}

void Add(PointCloud& c, const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  c.positions.push_back(p.cast<float>());
  c.normals.push_back(n.cast<float>());
}

// The top of a board, [0, 0.6] x [0, 0.4] at z = 0, seen from above; with `front`, three rows
// of its front face (y = 0, z down to -0.03) are sampled too, as a scanner in front sees them.
PointCloud Board(bool front) {
  PointCloud c;
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 40; ++j) Add(c, {i * kSpacing, j * kSpacing, 0}, Eigen::Vector3d::UnitZ());
  if (front)
    for (int i = 0; i <= 60; ++i)
      for (int k = 1; k <= 3; ++k) Add(c, {i * kSpacing, 0, -k * kSpacing}, -Eigen::Vector3d::UnitY());
  return c;
}

BorderLineResult Extract(const PointCloud& c, const std::vector<LineSample>& existing = {},
                         const BorderLineOptions& o = Options()) {
  const KdTree tree(c.positions);
  auto r = ExtractBorderLineFeatures(c, tree, existing, o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : BorderLineResult{};
}

TEST(BorderLineFeaturesTest, AnEdgeWhereTheSurfaceTurnsAwayIsSampledAlongItsLength) {
  const BorderLineResult r = Extract(Board(true));
  // The top ends at the edge, and so does the front face's top row (each sheet has its border
  // there): samples along the 0.6 m edge, one per half eps_feat at least.
  ASSERT_GE(r.samples.size(), 15u);
  std::size_t on_top = 0;
  for (const LineSample& s : r.samples) {
    EXPECT_LT(std::abs(s.position.y()), 0.5 * kSpacing) << s.position.transpose();
    EXPECT_LT(std::abs(s.position.z()), 1.2 * kSpacing) << s.position.transpose();
    EXPECT_GT(std::abs(s.tangent.x()), 0.99f) << s.tangent.transpose();
    EXPECT_TRUE(s.normal.z() > 0.99f || s.normal.y() < -0.99f) << s.normal.transpose();
    on_top += s.normal.z() > 0.99f;
    if (s.position.x() > kEpsFeat && s.position.x() < 0.6 - kEpsFeat) EXPECT_EQ(s.line_curvature, 0.0f) << s.position.transpose();
  }
  EXPECT_GE(on_top, 5u);
  EXPECT_EQ(r.kept, r.samples.size());
}

TEST(BorderLineFeaturesTest, TheEndOfTheScanIsNoBorder) {
  // The board's other three edges, and all four without the front face, have nothing beyond
  // them: the scan ends there.
  const BorderLineResult with_front = Extract(Board(true));
  for (const LineSample& s : with_front.samples) EXPECT_LT(s.position.y(), 0.05f);
  const BorderLineResult alone = Extract(Board(false));
  EXPECT_TRUE(alone.samples.empty());
  EXPECT_EQ(alone.border_points, 0u);
  EXPECT_GE(alone.view_border_points, 196u);  // the plate's perimeter
  // Without the turn-away rule every edge of the plate is a border.
  BorderLineOptions all = Options();
  all.min_beyond_points = 0;
  const BorderLineResult every = Extract(Board(false), {}, all);
  EXPECT_GE(every.samples.size(), 4u * 10u);
}

TEST(BorderLineFeaturesTest, AnEdgeTheLinesAlreadyHoldIsNotSampledAgain) {
  std::vector<LineSample> existing;
  for (int i = 0; i <= 60; i += 2) {
    LineSample s;
    s.position = Eigen::Vector3f(static_cast<float>(i * kSpacing), 0, 0);
    existing.push_back(s);
  }
  const BorderLineResult r = Extract(Board(true), existing);
  EXPECT_TRUE(r.samples.empty());
  EXPECT_GE(r.rejected_near_line, 15u);
}

TEST(BorderLineFeaturesTest, ACircularBorderGivesItsRadiusAndAxis) {
  // A disc of radius 0.2 at z = 0, sampled in rings, with three rows of its rim below.
  const double radius = 0.2;
  PointCloud c;
  Add(c, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  for (int ring = 1; ring <= 20; ++ring) {
    const double rr = ring * kSpacing;
    const int count = static_cast<int>(2 * std::numbers::pi * rr / kSpacing);
    for (int a = 0; a < count; ++a) {
      const double t = 2 * std::numbers::pi * (a + 0.5 * ring) / count;
      Add(c, Eigen::Vector3d(rr * std::cos(t), rr * std::sin(t), 0), Eigen::Vector3d::UnitZ());
    }
  }
  const int around = static_cast<int>(2 * std::numbers::pi * radius / kSpacing);
  for (int a = 0; a < around; ++a) {
    const double t = 2 * std::numbers::pi * a / around;
    const Eigen::Vector3d out(std::cos(t), std::sin(t), 0);
    for (int k = 1; k <= 3; ++k) Add(c, radius * out - Eigen::Vector3d(0, 0, k * kSpacing), out);
  }
  const BorderLineResult r = Extract(c);
  ASSERT_GE(r.samples.size(), 15u) << r.border_points << " border points, " << r.candidates << " candidates, "
                                   << r.rejected_few_points << " few points, " << r.rejected_residual << " residual, "
                                   << r.rejected_tight_arc << " tight";
  for (const LineSample& s : r.samples) {
    EXPECT_NEAR(s.position.norm(), radius, kSpacing);
    EXPECT_NEAR(s.line_curvature, 1 / radius, 0.15 / radius);
    EXPECT_GT(std::abs(s.axis.z()), 0.99f);
    EXPECT_LT(s.axis_point.head<2>().norm(), 0.1 * radius) << s.axis_point.transpose();
    EXPECT_LT(std::abs(s.tangent.dot(s.position.normalized())), 0.1f);
  }
}

TEST(BorderLineFeaturesTest, BadOptionsAndCloudsAreRefused) {
  PointCloud c = Board(true);
  const KdTree tree(c.positions);
  BorderLineOptions o = Options();
  o.epsilon_res = 0;
  EXPECT_EQ(ExtractBorderLineFeatures(c, tree, {}, o).status().code(), StatusCode::kInvalidArgument);
  o = Options();
  o.min_gap_deg = 20;
  EXPECT_EQ(ExtractBorderLineFeatures(c, tree, {}, o).status().code(), StatusCode::kInvalidArgument);
  c.normals.clear();
  EXPECT_EQ(ExtractBorderLineFeatures(c, tree, {}, Options()).status().code(), StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace symscan
