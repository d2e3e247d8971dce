#include "engine/spatial/sparse_voxel_grid.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace symscan {
namespace {

std::size_t CountValue(const SparseVoxelGrid& g, std::int32_t value) {
  std::size_t n = 0;
  for (const Eigen::Vector3i& v : g.ActiveVoxels()) n += g.Get(v) == value ? 1 : 0;
  return n;
}

TEST(SparseVoxelGridTest, IndicesFloorAndCentresSitMidVoxel) {
  const SparseVoxelGrid g(0.1, -1);
  EXPECT_EQ(g.voxel_size(), 0.1);
  EXPECT_EQ(g.background(), -1);
  EXPECT_EQ(g.IndexOf({0.05, 0.15, 0.25}), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(g.IndexOf({-0.01, -0.1001, 0.0}), Eigen::Vector3i(-1, -2, 0));  // floor, not truncation
  EXPECT_EQ(g.IndexOf({123.456, -78.95, 0.31}), Eigen::Vector3i(1234, -790, 3));
  EXPECT_TRUE(g.CenterOf({0, 0, 0}).isApprox(Eigen::Vector3d(0.05, 0.05, 0.05)));
  EXPECT_TRUE(g.CenterOf({-1, 2, -3}).isApprox(Eigen::Vector3d(-0.05, 0.25, -0.25)));
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.37, -4.21, 9.99), Eigen::Vector3d(-0.001, 0.5, -7.77)})
    EXPECT_LE((g.CenterOf(g.IndexOf(p)) - p).cwiseAbs().maxCoeff(), 0.05 + 1e-12);
}

TEST(SparseVoxelGridTest, UnsetVoxelsReadAsBackground) {
  SparseVoxelGrid g(1.0, 7);
  EXPECT_EQ(g.ActiveCount(), 0u);
  EXPECT_TRUE(g.ActiveVoxels().empty());
  EXPECT_EQ(g.Get({3, -4, 5}), 7);
  EXPECT_FALSE(g.IsSet({3, -4, 5}));
  g.Set({3, -4, 5}, 42);
  g.Set({-100000, 0, 100000}, 7);  // set to the background value: still active
  EXPECT_EQ(g.Get({3, -4, 5}), 42);
  EXPECT_TRUE(g.IsSet({3, -4, 5}));
  EXPECT_TRUE(g.IsSet({-100000, 0, 100000}));
  EXPECT_EQ(g.Get({3, -4, 6}), 7);
  EXPECT_EQ(g.ActiveCount(), 2u);
  g.Set({3, -4, 5}, 43);  // overwrite
  EXPECT_EQ(g.Get({3, -4, 5}), 43);
  EXPECT_EQ(g.ActiveCount(), 2u);
}

TEST(SparseVoxelGridTest, ActiveVoxelsAreSortedWhateverTheInsertionOrder) {
  SparseVoxelGrid g(1.0, 0);
  const std::vector<Eigen::Vector3i> in = {{5, 0, 0}, {-3, 2, 1}, {0, 0, 0}, {-3, 2, -1}, {0, -9, 4}, {5000, -5000, 1}};
  for (std::size_t i = 0; i < in.size(); ++i) g.Set(in[i], static_cast<std::int32_t>(i + 1));
  const std::vector<Eigen::Vector3i> out = g.ActiveVoxels();
  EXPECT_EQ(out, (std::vector<Eigen::Vector3i>{{-3, 2, -1}, {-3, 2, 1}, {0, -9, 4}, {0, 0, 0}, {5, 0, 0}, {5000, -5000, 1}}));
  EXPECT_EQ(g.Get({0, -9, 4}), 5);
}

TEST(SparseVoxelGridTest, DilationGrowsByTheFullNeighbourhoodAndFillsNewVoxels) {
  SparseVoxelGrid g(0.5, 0);
  g.Set({10, -10, 3}, 9);
  g.Dilate(0, 1);  // no-op
  EXPECT_EQ(g.ActiveCount(), 1u);
  g.Dilate(1, 2);
  EXPECT_EQ(g.ActiveCount(), 27u);  // 26 neighbours: faces, edges and corners
  EXPECT_EQ(g.Get({10, -10, 3}), 9);
  EXPECT_EQ(g.Get({11, -9, 4}), 2);  // a corner neighbour
  EXPECT_EQ(CountValue(g, 2), 26u);
  EXPECT_FALSE(g.IsSet({12, -10, 3}));
  g.Dilate(1, 3);
  EXPECT_EQ(g.ActiveCount(), 125u);
  EXPECT_EQ(CountValue(g, 2), 26u);  // earlier voxels keep their values
  EXPECT_EQ(CountValue(g, 3), 125u - 27u);
  SparseVoxelGrid two(0.5, 0);
  two.Set({0, 0, 0}, 1);
  two.Dilate(2, 5);
  EXPECT_EQ(two.ActiveCount(), 125u);
}

TEST(SparseVoxelGridTest, ErosionKeepsOnlyVoxelsWithAFullNeighbourhood) {
  SparseVoxelGrid g(1.0, -1);
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 5; ++z) g.Set({x, y, z}, x);
  g.Set({20, 20, 20}, 0);  // an isolated voxel disappears
  g.Erode(0);
  EXPECT_EQ(g.ActiveCount(), 126u);
  g.Erode(1);
  EXPECT_EQ(g.ActiveCount(), 27u);
  const std::vector<Eigen::Vector3i> left = g.ActiveVoxels();
  EXPECT_EQ(left.front(), Eigen::Vector3i(1, 1, 1));
  EXPECT_EQ(left.back(), Eigen::Vector3i(3, 3, 3));
  EXPECT_EQ(g.Get({3, 2, 1}), 3);  // survivors keep their values
  // Eroded voxels are unset, so they read as the background again, also beside survivors.
  EXPECT_FALSE(g.IsSet({20, 20, 20}));
  EXPECT_EQ(g.Get({20, 20, 20}), -1);
  EXPECT_FALSE(g.IsSet({4, 2, 2}));
  EXPECT_EQ(g.Get({4, 2, 2}), -1);
  EXPECT_EQ(g.Get({0, 0, 0}), -1);
  g.Erode(2);
  EXPECT_EQ(g.ActiveCount(), 0u);
}

TEST(SparseVoxelGridTest, MovedGridsKeepTheirVoxels) {
  SparseVoxelGrid a(0.25, 0);
  a.Set({1, 2, 3}, 4);
  SparseVoxelGrid b(std::move(a));
  EXPECT_EQ(b.Get({1, 2, 3}), 4);
  EXPECT_EQ(b.voxel_size(), 0.25);
  SparseVoxelGrid c(1.0, -5);
  c = std::move(b);
  EXPECT_EQ(c.Get({1, 2, 3}), 4);
  EXPECT_EQ(c.background(), 0);
  EXPECT_EQ(c.ActiveCount(), 1u);
}

TEST(SparseVoxelGridTest, MemoryGrowsWithScatteredVoxels) {
  SparseVoxelGrid g(1.0, 0);
  const std::size_t empty = g.MemoryBytes();
  for (int i = 0; i < 200; ++i) g.Set({i * 64, -i * 64, i * 32}, i);  // one leaf node each
  EXPECT_EQ(g.ActiveCount(), 200u);
  EXPECT_GT(g.MemoryBytes(), empty + 200 * 512);  // each of these voxels needs its own 8^3 leaf
}

}  // namespace
}  // namespace symscan
