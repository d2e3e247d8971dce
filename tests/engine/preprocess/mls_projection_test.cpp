#include "engine/preprocess/mls_projection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

// RMS distance of the points from the sphere of radius `r` around the origin.
double RadialRms(const PointCloud& c, double r) {
  double s = 0;
  for (const auto& p : c.positions) s += std::pow(p.cast<double>().norm() - r, 2);
  return std::sqrt(s / c.size());
}

TEST(MlsProjectionTest, ReducesNoiseOnAPlane) {
  const double noise = 0.003;
  PointCloud c = testing::SamplePlane(1, 1, {.spacing = 0.01, .noise = noise, .seed = 2});
  KdTree tree(c.positions);
  auto p = MlsProject(c, tree, {.sigma = 0.02});
  ASSERT_TRUE(p.ok());
  double before = 0, after = 0;
  for (std::size_t i = 0; i < c.size(); ++i) before += c.positions[i].z() * c.positions[i].z(), after += p->positions[i].z() * p->positions[i].z();
  EXPECT_LT(std::sqrt(after / c.size()), 0.5 * std::sqrt(before / c.size()));
}

TEST(MlsProjectionTest, ProjectsANoisySphereOntoItAndKeepsTheNormalsSide) {
  const double r = 0.3, noise = 0.002;
  PointCloud c = testing::SampleSphere(r, {.spacing = 0.01, .noise = noise, .seed = 4});
  c.intensity.assign(c.size(), 0.5f);
  c.colors.assign(c.size(), {1, 2, 3});
  c.origin = Eigen::Vector3d(10, 20, 30);
  for (auto& n : c.normals) n = -n;  // inward: the projection keeps the side it was given
  KdTree tree(c.positions);
  auto p = MlsProject(c, tree, {.sigma = 0.02});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  ASSERT_EQ(p->size(), c.size());
  EXPECT_LT(RadialRms(*p, r), 0.5 * RadialRms(c, r));
  EXPECT_EQ(p->origin, c.origin);
  EXPECT_EQ(p->intensity, c.intensity);
  EXPECT_EQ(p->colors, c.colors);
  std::size_t inward = 0;
  for (std::size_t i = 0; i < p->size(); ++i) {
    EXPECT_NEAR(p->normals[i].norm(), 1.0f, 1e-4f) << i;
    const Eigen::Vector3f radial = p->positions[i].normalized();
    inward += p->normals[i].dot(radial) < -0.99f ? 1 : 0;  // the fitted normal, on the inside
    // Points move along their normal only.
    const Eigen::Vector3f move = p->positions[i] - c.positions[i];
    EXPECT_LT((move - move.dot(c.normals[i]) * c.normals[i]).norm(), 1e-6f) << i;
  }
  EXPECT_EQ(inward, p->size());
}

TEST(MlsProjectionTest, ANoiseFreePlaneStaysWhereItIs) {
  const PointCloud c = testing::SamplePlane(0.5, 0.5, {.spacing = 0.01, .seed = 3});
  KdTree tree(c.positions);
  auto p = MlsProject(c, tree, {.sigma = 0.02, .radius_sigmas = 3});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_LT((p->positions[i] - c.positions[i]).norm(), 1e-6f) << i;
    EXPECT_LT((p->normals[i] - Eigen::Vector3f::UnitZ()).norm(), 1e-4f) << i;
  }
}

TEST(MlsProjectionTest, PointsWithTooFewNeighboursAreLeftAsTheyAre) {
  PointCloud c;
  c.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.2f}};  // one metre apart: nobody within 2 sigma
  c.normals.assign(3, Eigen::Vector3f::UnitZ());
  KdTree tree(c.positions);
  auto p = MlsProject(c, tree, {.sigma = 0.01});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->positions, c.positions);
  EXPECT_EQ(p->normals, c.normals);
}

TEST(MlsProjectionTest, OptionsAreCheckedByName) {
  EXPECT_TRUE(MlsProjectionOptions{.sigma = 0.01}.Validate().ok());
  EXPECT_TRUE((MlsProjectionOptions{.sigma = 0.01, .radius_sigmas = 1}.Validate().ok()));
  EXPECT_TRUE((MlsProjectionOptions{.sigma = 0.01, .radius_sigmas = 5}.Validate().ok()));
  for (const double sigma : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const Status s = MlsProjectionOptions{.sigma = sigma}.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << sigma;
    EXPECT_EQ(s.message(), "MlsProjectionOptions.sigma must be > 0") << sigma;
  }
  for (const double k : {0.99, 5.01, std::numeric_limits<double>::quiet_NaN()}) {
    const Status s = MlsProjectionOptions{.sigma = 0.01, .radius_sigmas = k}.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << k;
    EXPECT_EQ(s.message(), "MlsProjectionOptions.radius_sigmas must be in [1, 5]") << k;
  }
  // MlsProject refuses them before any work.
  const PointCloud c = testing::SamplePlane(0.1, 0.1, {.spacing = 0.01});
  KdTree tree(c.positions);
  EXPECT_EQ(MlsProject(c, tree, {}).status().code(), StatusCode::kInvalidArgument);  // sigma unset
}

TEST(MlsProjectionTest, ACloudWithoutNormalsIsRefused) {
  PointCloud c = testing::SamplePlane(0.1, 0.1, {.spacing = 0.01});
  c.normals.clear();
  KdTree tree(c.positions);
  const Status s = MlsProject(c, tree, {.sigma = 0.02}).status();
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(s.message(), "MlsProject: the cloud has no normals");
  const PointCloud empty;
  KdTree none(empty.positions);
  EXPECT_EQ(MlsProject(empty, none, {.sigma = 0.02}).status().code(), StatusCode::kFailedPrecondition);
}

TEST(MlsProjectionTest, AStoppedProjectionIsCancelledAndLeavesItsInput) {
  const PointCloud c = testing::SamplePlane(1, 1, {.spacing = 0.01, .noise = 0.002, .seed = 5});
  const PointCloud copy = c;
  KdTree tree(c.positions);
  Progress stop;
  stop.RequestStop();
  const Status s = MlsProject(c, tree, {.sigma = 0.02}, stop).status();
  EXPECT_EQ(s.code(), StatusCode::kCancelled);
  EXPECT_EQ(s.message(), "MlsProject: cancelled");
  EXPECT_EQ(c.positions, copy.positions);
  EXPECT_EQ(c.normals, copy.normals);
}

}  // namespace
}  // namespace symscan
