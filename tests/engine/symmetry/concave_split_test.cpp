// SplitAtConcaveCreases: two overlapping spheres (a ball model's atoms) fall apart at the
// circle where they meet; a single sphere, a box (convex edges only) and both sides of a thin
// sheet stay one part; a segment of two touching boxes splits where one stands on the other.
#include "engine/symmetry/concave_split.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

constexpr double kSpacing = 0.02;

void Append(PointCloud& to, const PointCloud& from, const Eigen::Vector3f& at,
            const std::function<bool(const Eigen::Vector3f&)>& keep = {}) {
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector3f p = from.positions[i] + at;
    if (keep && !keep(p)) continue;
    to.positions.push_back(p);
    to.normals.push_back(from.normals[i]);
  }
}

std::vector<std::uint32_t> All(const PointCloud& c) {
  std::vector<std::uint32_t> all(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  return all;
}

std::vector<std::vector<std::uint32_t>> Parts(const PointCloud& c, std::size_t min_points) {
  auto parts = SplitAtConcaveCreases(c, All(c), 4 * kSpacing, kSpacing, {});
  std::erase_if(parts, [&](const auto& p) { return p.size() < min_points; });
  return parts;
}

// Gaussian noise of `sigma` on the normals, renormalized (estimated normals are never exact).
void NoisyNormals(PointCloud& c, double sigma) {
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0, static_cast<float>(sigma));
  for (auto& n : c.normals) n = (n + Eigen::Vector3f(g(rng), g(rng), g(rng))).normalized();
}

TEST(ConcaveSplitTest, OverlappingSpheresSplitWhereTheyMeet) {
  const PointCloud sphere = testing::SampleSphere(0.5, {.spacing = kSpacing});
  const Eigen::Vector3f a(0, 0, 0), b(0.7f, 0, 0);
  PointCloud c;
  Append(c, sphere, a, [&](const Eigen::Vector3f& p) { return (p - b).norm() > 0.5f; });
  const std::size_t first = c.size();
  Append(c, sphere, b, [&](const Eigen::Vector3f& p) { return (p - a).norm() > 0.5f; });
  NoisyNormals(c, 0.05);
  const auto parts = Parts(c, 100);
  ASSERT_EQ(parts.size(), 2u);
  for (const auto& part : parts) {
    const bool on_a = part.front() < first;
    const auto wrong = std::count_if(part.begin(), part.end(), [&](std::uint32_t p) { return (p < first) != on_a; });
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(part.size(), (on_a ? first : c.size() - first) * 8 / 10);
  }
}

TEST(ConcaveSplitTest, ConvexShapesStayWhole) {
  const PointCloud sphere = testing::SampleSphere(0.5, {.spacing = kSpacing});
  const PointCloud box = testing::SampleBox({0.6, 0.4, 0.3}, {.spacing = kSpacing});
  for (const PointCloud* shape : {&sphere, &box}) {
    PointCloud c = *shape;
    NoisyNormals(c, 0.05);
    const auto parts = Parts(c, 100);
    ASSERT_EQ(parts.size(), 1u);
    EXPECT_GT(parts[0].size(), c.size() * 9 / 10);
  }
}

TEST(ConcaveSplitTest, ThinSheetSeenFromBothSidesStaysWhole) {
  const PointCloud plane = testing::SamplePlane(0.8, 0.8, {.spacing = kSpacing});
  PointCloud c = plane;
  for (std::size_t i = 0; i < plane.size(); ++i) {
    c.positions.push_back(plane.positions[i] - 0.01f * plane.normals[i]);
    c.normals.push_back(-plane.normals[i]);
  }
  const auto parts = Parts(c, 100);
  ASSERT_EQ(parts.size(), 1u);
}

TEST(ConcaveSplitTest, BoxStandingOnABoxSplitsAtTheirJoint) {
  // A small box on a larger one: their joint is a concave crease all round.
  const PointCloud base = testing::SampleBox({0.8, 0.8, 0.2}, {.spacing = kSpacing});
  const PointCloud top = testing::SampleBox({0.3, 0.3, 0.3}, {.spacing = kSpacing});
  PointCloud c;
  // The base's top face under the small box is hidden; so is the small box's bottom.
  Append(c, base, {0, 0, 0}, [](const Eigen::Vector3f& p) {
    return !(p.z() > 0.19f && std::abs(p.x() - 0.4f) < 0.15f && std::abs(p.y() - 0.4f) < 0.15f);
  });
  const std::size_t first = c.size();
  Append(c, top, {0.25f, 0.25f, 0.2f}, [](const Eigen::Vector3f& p) { return p.z() > 0.21f; });
  const auto parts = Parts(c, 100);
  ASSERT_EQ(parts.size(), 2u);
  for (const auto& part : parts) {
    const bool on_base = part.front() < first;
    const auto wrong = std::count_if(part.begin(), part.end(), [&](std::uint32_t p) { return (p < first) != on_base; });
    EXPECT_EQ(wrong, 0);
  }
}

TEST(ConcaveSplitTest, OptionsAreChecked) {
  EXPECT_TRUE(ConcaveSplitOptions{}.Validate().ok());
  EXPECT_FALSE(ConcaveSplitOptions{.min_bend_deg = 0}.Validate().ok());
  EXPECT_FALSE(ConcaveSplitOptions{.min_bend_deg = 180}.Validate().ok());
  EXPECT_FALSE(ConcaveSplitOptions{.neighbours = 1}.Validate().ok());
  EXPECT_FALSE(ConcaveSplitOptions{.crease_curvature_res = 0}.Validate().ok());
  EXPECT_FALSE(ConcaveSplitOptions{.weak_crease_fraction = 0}.Validate().ok());
  EXPECT_FALSE(ConcaveSplitOptions{.weak_crease_fraction = 1.5}.Validate().ok());
}

TEST(ConcaveSplitTest, EmptyAndRepeatedInput) {
  PointCloud c;
  EXPECT_TRUE(SplitAtConcaveCreases(c, {}, 0.1, 0.02, {}).empty());
  c.positions = {Eigen::Vector3f(0, 0, 0)};
  c.normals = {Eigen::Vector3f(0, 0, 1)};
  const auto parts = SplitAtConcaveCreases(c, {0, 0}, 0.1, 0.02, {});
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0], std::vector<std::uint32_t>{0});
}

}  // namespace
}  // namespace symscan
