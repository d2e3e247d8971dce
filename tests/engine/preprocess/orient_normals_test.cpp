#include "engine/preprocess/orient_normals.h"

#include <gtest/gtest.h>

#include "engine/core/threading.h"
#include "engine/preprocess/estimate_normals.h"
#include "engine/spatial/morton_order.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

// A shape's points in Morton order (as the features pipeline sorts them), with unoriented
// normals estimated from the points; `truth` gets the sampled outward normals.
PointCloud Unoriented(PointCloud c, std::vector<Eigen::Vector3f>& truth, double sigma) {
  const std::vector<std::uint32_t> order = MortonOrder(c.positions, 4 * sigma);
  PointCloud s;
  for (std::uint32_t i : order) {
    s.positions.push_back(c.positions[i]);
    truth.push_back(c.normals[i]);
  }
  KdTree tree(s.positions);
  s.normals = *EstimateNormals(s, tree, {.k_neighbors = 16, .sigma = sigma});
  return s;
}

std::size_t Agreeing(const std::vector<Eigen::Vector3f>& n, const std::vector<Eigen::Vector3f>& truth) {
  std::size_t agree = 0;
  for (std::size_t i = 0; i < n.size(); ++i) agree += n[i].dot(truth[i]) > 0 ? 1 : 0;
  return agree;
}

TEST(OrientNormalsTest, BlocksJoinIntoOneOrientationOnASphere) {
  std::vector<Eigen::Vector3f> truth;
  const PointCloud c = Unoriented(testing::SampleSphere(1.0, {.spacing = 0.03}), truth, 0.045);
  KdTree tree(c.positions);
  // About 14k points: one block (the serial walk) and blocks of 256 and of 1000 points.
  for (std::size_t block : {std::size_t{65536}, std::size_t{256}, std::size_t{1000}}) {
    auto o = OrientNormals(c, tree, c.normals, {.block_points = block});
    ASSERT_TRUE(o.ok()) << block;
    EXPECT_EQ(Agreeing(*o, truth), c.size()) << "block_points " << block;
  }
}

TEST(OrientNormalsTest, BlocksJoinAcrossTheEdgesOfABox) {
  std::vector<Eigen::Vector3f> truth;
  const PointCloud c = Unoriented(testing::SampleBox({1, 0.8, 0.6}, {.spacing = 0.02}), truth, 0.03);
  KdTree tree(c.positions);
  for (std::size_t block : {std::size_t{65536}, std::size_t{500}}) {
    auto o = OrientNormals(c, tree, c.normals, {.block_points = block});
    ASSERT_TRUE(o.ok());
    // Points on the edges have blurred normals that may go either way.
    EXPECT_GT(static_cast<double>(Agreeing(*o, truth)) / c.size(), 0.99) << "block_points " << block;
  }
}

TEST(OrientNormalsTest, SameResultForEveryThreadCount) {
  std::vector<Eigen::Vector3f> truth;
  const PointCloud c = Unoriented(testing::SampleBox({1, 0.8, 0.6}, {.spacing = 0.02}), truth, 0.03);
  KdTree tree(c.positions);
  std::vector<Eigen::Vector3f> one, two;
  ThreadLimit(1).Run([&] { one = *OrientNormals(c, tree, c.normals, {.block_points = 300}); });
  ThreadLimit(2).Run([&] { two = *OrientNormals(c, tree, c.normals, {.block_points = 300}); });
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) ASSERT_EQ(one[i], two[i]) << i;
}

TEST(OrientNormalsTest, RejectsBadOptionsAndHonoursCancellation) {
  std::vector<Eigen::Vector3f> truth;
  const PointCloud c = Unoriented(testing::SampleSphere(0.5, {.spacing = 0.05}), truth, 0.075);
  KdTree tree(c.positions);
  EXPECT_EQ(OrientNormals(c, tree, c.normals, {.k_neighbors = 1}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(OrientNormals(c, tree, c.normals, {.block_points = 15}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(OrientNormals(c, tree, {}, {}).status().code(), StatusCode::kInvalidArgument);
  Progress stop;
  stop.RequestStop();
  EXPECT_EQ(OrientNormals(c, tree, c.normals, {}, stop).status().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
