#include "engine/spatial/neighbor_table.h"

#include <random>

#include <gtest/gtest.h>

#include "engine/preprocess/estimate_normals.h"
#include "engine/preprocess/mean_curvature.h"
#include "engine/preprocess/orient_normals.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(NeighborTableTest, HoldsTheTreesNearestNeighbours) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Eigen::Vector3f> p(2000);
  for (auto& x : p) x = {u(rng), u(rng), u(rng)};
  KdTree tree(p);
  auto table = NeighborTable::Build(tree, 12);
  ASSERT_TRUE(table.ok());
  EXPECT_EQ(table->k(), 12u);
  EXPECT_EQ(table->size(), p.size());
  std::vector<Neighbor> want, got;
  for (std::size_t i = 0; i < p.size(); i += 7) {
    for (std::size_t k : {std::size_t{1}, std::size_t{5}, std::size_t{12}, std::size_t{40}}) {
      tree.Knn(p[i], std::min<std::size_t>(k, 12), want);
      table->Get(i, k, got);
      ASSERT_EQ(got.size(), want.size()) << i << " k " << k;
      for (std::size_t c = 0; c < got.size(); ++c) {
        EXPECT_EQ(got[c].first, want[c].first);
        EXPECT_EQ(got[c].second, want[c].second);
      }
    }
  }
  EXPECT_EQ(got.front().first, 1995u);  // the last point checked is its own nearest neighbour
}

TEST(NeighborTableTest, FewerPointsThanKAndBadK) {
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}, {1, 0, 0}, {3, 0, 0}};
  KdTree tree(p);
  auto table = NeighborTable::Build(tree, 8);
  ASSERT_TRUE(table.ok());
  std::vector<Neighbor> nb;
  table->Get(2, 8, nb);
  ASSERT_EQ(nb.size(), 3u);
  EXPECT_EQ(nb[0].first, 2u);
  EXPECT_EQ(nb[1].first, 1u);
  EXPECT_FLOAT_EQ(nb[2].second, 9.0f);
  EXPECT_EQ(NeighborTable::Build(tree, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(NeighborTable::Build(tree, 257).status().code(), StatusCode::kInvalidArgument);
  Progress stop;
  stop.RequestStop();
  EXPECT_EQ(NeighborTable::Build(tree, 2, stop).status().code(), StatusCode::kCancelled);
}

// The stages that share the table give what they give from the tree.
TEST(NeighborTableTest, NormalsOrientationAndCurvatureAgreeWithTheTree) {
  PointCloud c = testing::SampleSphere(1.0, {.spacing = 0.04});
  c.normals.clear();
  KdTree tree(c.positions);
  auto table = NeighborTable::Build(tree, 16);
  ASSERT_TRUE(table.ok());
  const NormalEstimationOptions no{.k_neighbors = 16, .sigma = 0.06};
  auto from_tree = EstimateNormals(c, tree, no);
  auto from_table = EstimateNormals(c, *table, no);
  ASSERT_TRUE(from_tree.ok() && from_table.ok());
  for (std::size_t i = 0; i < c.size(); ++i) ASSERT_GT(std::fabs((*from_tree)[i].dot((*from_table)[i])), 0.99999f) << i;
  auto o_tree = OrientNormals(c, tree, *from_tree, {});
  auto o_table = OrientNormals(c, *table, *from_tree, {});
  ASSERT_TRUE(o_tree.ok() && o_table.ok());
  EXPECT_EQ(*o_tree, *o_table);
  c.normals = *o_tree;
  auto h_tree = EstimateMeanCurvature(c, tree, {.k_neighbors = 16, .sigma = 0.06});
  auto h_table = EstimateMeanCurvature(c, *table, {.k_neighbors = 16, .sigma = 0.06});
  ASSERT_TRUE(h_tree.ok() && h_table.ok());
  for (std::size_t i = 0; i < c.size(); ++i) ASSERT_NEAR((*h_tree)[i], (*h_table)[i], 1e-4f) << i;
  // A table narrower than asked for, or of another cloud, is refused.
  EXPECT_EQ(EstimateNormals(c, *table, {.k_neighbors = 20, .sigma = 0.06}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(OrientNormals(c, *table, *from_tree, {.k_neighbors = 16}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(EstimateMeanCurvature(c, *table, {.k_neighbors = 24, .sigma = 0.06}).status().code(), StatusCode::kInvalidArgument);
  PointCloud other = testing::SampleSphere(1.0, {.spacing = 0.08});
  EXPECT_EQ(EstimateNormals(other, *table, no).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
