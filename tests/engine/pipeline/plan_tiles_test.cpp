#include "engine/pipeline/plan_tiles.h"

#include <gtest/gtest.h>

#include <random>

namespace symscan {
namespace {

PointCloud RandomCloud(const Eigen::Vector3f& extent, std::size_t n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.positions.emplace_back(u(rng) * extent.x(), u(rng) * extent.y(), u(rng) * extent.z());
  // Points on the far faces belong to the last cells.
  c.positions.push_back(extent);
  c.positions.emplace_back(0, 0, 0);
  return c;
}

TEST(PlanTilesTest, CoresPartitionTheScanAndPaddedBoxesHoldTheirNeighboursEdges) {
  const PointCloud c = RandomCloud({40, 5, 9}, 20000);
  auto plan = PlanTiles(ComputeBounds(c.positions), 0.1, {.size = 10});
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  // 40 / 10 = 4 along x; y (5) and z (9) are not split.
  EXPECT_EQ(plan->grid, Eigen::Vector3i(4, 1, 1));
  ASSERT_EQ(plan->tiles.size(), 4u);
  // Derived overlap: max(12 eps_feat, 0.05 x size) = max(1.2, 0.5).
  EXPECT_TRUE(plan->overlap_derived);
  EXPECT_NEAR(plan->overlap, 1.2, 1e-9);
  for (const auto& p : c.positions) {
    int owners = 0;
    for (const Tile& t : plan->tiles) owners += t.InCore(p) ? 1 : 0;
    EXPECT_EQ(owners, 1) << p.transpose();
  }
  for (const Tile& t : plan->tiles) {
    EXPECT_NEAR(t.core_max.x() - t.core_min.x(), 10, 1e-4);
    // Padded along the split axis only.
    EXPECT_NEAR(t.core_min.x() - t.min.x(), 1.2, 1e-9);
    EXPECT_EQ(t.min.y(), t.core_min.y());
    EXPECT_EQ(t.max.z(), t.core_max.z());
    // The padded box holds the core and a strip of each neighbour.
    const std::vector<std::uint32_t> pts = TilePoints(c, t);
    std::size_t core = 0;
    for (auto i : pts) core += t.InCore(c.positions[i]) ? 1 : 0;
    EXPECT_GT(pts.size(), core);
  }
}

TEST(PlanTilesTest, AGivenOverlapIsUsedAndAbsurdPlansAreRefused) {
  const Bounds b = ComputeBounds(RandomCloud({100, 100, 10}, 100).positions);
  auto plan = PlanTiles(b, 0.1, {.size = 30, .overlap = 2.5});
  ASSERT_TRUE(plan.ok());
  EXPECT_FALSE(plan->overlap_derived);
  EXPECT_EQ(plan->overlap, 2.5);
  EXPECT_EQ(plan->grid, Eigen::Vector3i(4, 4, 1));
  EXPECT_EQ(PlanTiles(b, 0.1, {.size = 0.01}).status().code(), StatusCode::kResourceExhausted);
  // A tile size so small the tile count overflows any integer is refused, not wrapped.
  EXPECT_EQ(PlanTiles(b, 0.1, {.size = 1e-9}).status().code(), StatusCode::kResourceExhausted);
  const Bounds cube = ComputeBounds(RandomCloud({1000, 1000, 1000}, 10).positions);
  EXPECT_EQ(PlanTiles(cube, 0.1, {.size = 1e-7, .max_tiles = 1'000'000}).status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(PlanTiles(b, 0.1, {.size = -1}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PlanTiles(b, 0.1, {.size = 0}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PlanTiles(b, 0.1, {.size = 10, .overlap = 100}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PlanTiles(b, 0.1, {.size = std::nan("")}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PlanTiles(Bounds{}, 0.1, {.size = 10}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PlanTiles(b, 0, {.size = 10}).status().code(), StatusCode::kInvalidArgument);  // no eps_feat to derive from
}

TEST(PlanTilesTest, CropScanKeepsEveryAttributeAndNamesTheInputsRecords) {
  ScanData s;
  s.format = "ply";
  for (int i = 0; i < 10; ++i) {
    s.cloud.positions.emplace_back(static_cast<float>(i), 0.f, 0.f);
    s.cloud.intensity.push_back(static_cast<float>(10 * i));
    s.classification.push_back(static_cast<std::uint8_t>(i));
    s.source_index.push_back(static_cast<std::uint64_t>(100 + i));
  }
  s.cloud.origin = {1, 2, 3};
  const ScanData c = CropScan(s, {2, 5, 7});
  ASSERT_EQ(c.cloud.size(), 3u);
  EXPECT_EQ(c.cloud.positions[1].x(), 5.f);
  EXPECT_EQ(c.cloud.intensity[2], 70.f);
  EXPECT_EQ(c.classification[0], 2);
  EXPECT_EQ(c.source_index, (std::vector<std::uint64_t>{102, 105, 107}));
  EXPECT_EQ(c.cloud.origin, s.cloud.origin);
  s.source_index.clear();  // no dropped records: point i is record i
  EXPECT_EQ(CropScan(s, {2, 5}).source_index, (std::vector<std::uint64_t>{2, 5}));
}

}  // namespace
}  // namespace symscan
