// SmoothNormals: Gaussian band-limiting of normals (thesis 3.1.1), bilateral in the normal.
#include "engine/preprocess/smooth_normals.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

// The angle between a smoothed normal and the true face normal of the box [0,s]^3 at points
// within `band` of an edge, worst case.
double WorstEdgeAngleDeg(const PointCloud& box, const std::vector<Eigen::Vector3f>& normals, const Eigen::Vector3f& s,
                         float band) {
  double worst = 0;
  for (std::size_t i = 0; i < box.size(); ++i) {
    const Eigen::Vector3f& p = box.positions[i];
    int close = 0;
    for (int a = 0; a < 3; ++a) close += (p[a] < band || p[a] > s[a] - band) ? 1 : 0;
    if (close != 2) continue;  // near exactly one edge
    const double c = std::abs(normals[i].dot(box.normals[i]));
    worst = std::max(worst, std::acos(std::min(1.0, c)) * 180.0 / M_PI);
  }
  return worst;
}

TEST(SmoothNormalsTest, BilateralSmoothingKeepsCreasesSharp) {
  const Eigen::Vector3f size(0.4f, 0.3f, 0.2f);
  const PointCloud box = testing::SampleBox(size.cast<double>(), {.spacing = 0.005});
  const KdTree tree(box.positions);
  auto plain = SmoothNormals(box, tree, {.sigma = 0.015, .max_neighbors = 32});
  auto bilateral = SmoothNormals(box, tree, {.sigma = 0.015, .max_neighbors = 32, .max_angle_deg = 45});
  ASSERT_TRUE(plain.ok() && bilateral.ok());
  const double worst_plain = WorstEdgeAngleDeg(box, *plain, size, 0.012f);
  const double worst_bilateral = WorstEdgeAngleDeg(box, *bilateral, size, 0.012f);
  std::printf("worst normal error within 1.2 cm of an edge: plain %.1f deg, bilateral %.1f deg\n", worst_plain, worst_bilateral);
  EXPECT_GT(worst_plain, 20.0);
  EXPECT_LT(worst_bilateral, 1.0);
}

TEST(SmoothNormalsTest, BilateralSmoothingStillAveragesNoiseOnAPlane) {
  PointCloud plane = testing::SamplePlane(1.0, 1.0, {.spacing = 0.01});
  std::mt19937 gen(4);
  std::normal_distribution<float> noise(0.0f, 0.15f);  // about 8.5 deg of normal noise
  for (auto& n : plane.normals) n = (n + Eigen::Vector3f(noise(gen), noise(gen), 0)).normalized();
  const KdTree tree(plane.positions);
  auto smoothed = SmoothNormals(plane, tree, {.sigma = 0.03, .max_neighbors = 32, .max_angle_deg = 45});
  ASSERT_TRUE(smoothed.ok());
  double before = 0, after = 0;
  for (std::size_t i = 0; i < plane.size(); ++i) {
    before += std::acos(std::min(1.0f, std::abs(plane.normals[i].z())));
    after += std::acos(std::min(1.0f, std::abs((*smoothed)[i].z())));
  }
  EXPECT_LT(after, 0.35 * before);
}

TEST(SmoothNormalsTest, RejectsBadOptions) {
  const PointCloud plane = testing::SamplePlane(0.2, 0.2, {.spacing = 0.01});
  const KdTree tree(plane.positions);
  EXPECT_FALSE(SmoothNormals(plane, tree, {.sigma = 0.01, .max_angle_deg = 0}).ok());
  EXPECT_FALSE(SmoothNormals(plane, tree, {.sigma = 0.01, .max_angle_deg = 95}).ok());
  EXPECT_FALSE(SmoothNormals(plane, tree, {.sigma = 0}).ok());
}

}  // namespace
}  // namespace symscan
