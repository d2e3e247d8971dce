#include "engine/preprocess/estimate_normals.h"

#include <gtest/gtest.h>

#include "engine/preprocess/orient_normals.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(EstimateNormalsTest, SphereNormalsAreRadialAndOrientedOutward) {
  PointCloud c = testing::SampleSphere(1.0, {.spacing = 0.03});
  const auto truth = c.normals;
  c.normals.clear();
  KdTree tree(c.positions);
  auto n = EstimateNormals(c, tree, {.k_neighbors = 16, .sigma = 0.045});
  ASSERT_TRUE(n.ok());
  // Unoriented: parallel to the truth.
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_GT(std::fabs((*n)[i].dot(truth[i])), 0.995f);
  // Propagation (no scanner): consistent, outward because the top point points up.
  auto o = OrientNormals(c, tree, *n, {});
  ASSERT_TRUE(o.ok());
  std::size_t outward = 0;
  for (std::size_t i = 0; i < c.size(); ++i) outward += (*o)[i].dot(truth[i]) > 0 ? 1 : 0;
  EXPECT_EQ(outward, c.size());
  // Toward a scanner inside the sphere: all inward.
  auto in = OrientNormals(c, tree, *n, {.scanner_position = Eigen::Vector3d::Zero()});
  ASSERT_TRUE(in.ok());
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_LT((*in)[i].dot(truth[i]), 0);
}

TEST(EstimateNormalsTest, BoxOrientationPropagatesAcrossEdges) {
  PointCloud c = testing::SampleBox({1, 0.8, 0.6}, {.spacing = 0.02});
  const auto truth = c.normals;
  c.normals.clear();
  KdTree tree(c.positions);
  auto n = EstimateNormals(c, tree, {.k_neighbors = 16, .sigma = 0.03});
  ASSERT_TRUE(n.ok());
  auto o = OrientNormals(c, tree, *n, {});
  ASSERT_TRUE(o.ok());
  std::size_t agree = 0;
  for (std::size_t i = 0; i < c.size(); ++i) agree += (*o)[i].dot(truth[i]) > 0 ? 1 : 0;
  EXPECT_GT(static_cast<double>(agree) / c.size(), 0.99);
}

TEST(EstimateNormalsTest, OptionsAndCancellation) {
  PointCloud c = testing::SamplePlane(0.3, 0.3, {.spacing = 0.01});
  KdTree tree(c.positions);
  EXPECT_EQ(EstimateNormals(c, tree, {.k_neighbors = 2, .sigma = 1}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(EstimateNormals(c, tree, {.k_neighbors = 16, .sigma = 0}).status().code(), StatusCode::kInvalidArgument);
  Progress stop;
  stop.RequestStop();
  EXPECT_EQ(EstimateNormals(c, tree, {.k_neighbors = 16, .sigma = 0.015}, stop).status().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
