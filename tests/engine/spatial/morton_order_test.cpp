#include "engine/spatial/morton_order.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "engine/core/threading.h"

namespace symscan {
namespace {

// The Morton key of grid cell (x, y, z): bit b of x, y, z goes to bit 3b, 3b+1, 3b+2.
std::uint64_t Key(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  std::uint64_t k = 0;
  for (int b = 0; b < 21; ++b)
    k |= (std::uint64_t{(x >> b) & 1u} << (3 * b)) | (std::uint64_t{(y >> b) & 1u} << (3 * b + 1)) |
         (std::uint64_t{(z >> b) & 1u} << (3 * b + 2));
  return k;
}

// Cell centres of an n^3 grid of `cell`-sized cells starting at `lo`, in a shuffled order.
std::vector<Eigen::Vector3f> ShuffledGrid(int n, float cell, const Eigen::Vector3f& lo, std::vector<std::uint64_t>& keys) {
  std::vector<Eigen::Vector3f> points;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        points.push_back(lo + cell * Eigen::Vector3f(x + 0.5f, y + 0.5f, z + 0.5f));
        keys.push_back(Key(x, y, z));
      }
  std::vector<std::size_t> perm(points.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
  std::vector<Eigen::Vector3f> p2;
  std::vector<std::uint64_t> k2;
  for (std::size_t i : perm) p2.push_back(points[i]), k2.push_back(keys[i]);
  keys = k2;
  return p2;
}

TEST(MortonOrderTest, TheEightCellsOfACubeComeInZOrder) {
  // Listed in the order x fastest; the Z-order is x, then y, then z bit.
  const std::vector<Eigen::Vector3f> p = {{1.5f, 1.5f, 1.5f}, {0.5f, 0.5f, 0.5f}, {1.5f, 0.5f, 0.5f}, {0.5f, 1.5f, 0.5f},
                                          {1.5f, 1.5f, 0.5f}, {0.5f, 0.5f, 1.5f}, {1.5f, 0.5f, 1.5f}, {0.5f, 1.5f, 1.5f}};
  EXPECT_EQ(MortonOrder(p, 1.0), (std::vector<std::uint32_t>{1, 2, 3, 4, 5, 6, 7, 0}));
}

TEST(MortonOrderTest, AGridIsSortedByItsInterleavedCellBits) {
  std::vector<std::uint64_t> keys;
  const std::vector<Eigen::Vector3f> p = ShuffledGrid(8, 0.25f, {-3, 10, 0.5f}, keys);
  const std::vector<std::uint32_t> order = MortonOrder(p, 0.25);
  ASSERT_EQ(order.size(), p.size());
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);  // a permutation
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(keys[order[i]], i) << i;  // keys 0..511 in order
}

TEST(MortonOrderTest, TheGridStartsAtTheLowestCornerSoATranslationChangesNothing) {
  std::vector<std::uint64_t> keys;
  const std::vector<Eigen::Vector3f> p = ShuffledGrid(4, 0.25f, {0, 0, 0}, keys);
  std::vector<Eigen::Vector3f> moved = p;
  for (auto& x : moved) x += Eigen::Vector3f(1024.0f, -512.0f, 64.0f);  // exact in float
  const std::vector<std::uint32_t> order = MortonOrder(p, 0.25);
  EXPECT_EQ(MortonOrder(moved, 0.25), order);
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(keys[order[i]], i) << i;
}

TEST(MortonOrderTest, PointsSharingACellKeepTheirInputOrder) {
  const std::vector<Eigen::Vector3f> p = {{2.5f, 0, 0}, {0.3f, 0, 0}, {0.1f, 0, 0}, {2.7f, 0, 0}, {0.2f, 0, 0}};
  EXPECT_EQ(MortonOrder(p, 1.0), (std::vector<std::uint32_t>{1, 2, 4, 0, 3}));
}

TEST(MortonOrderTest, EmptyAndSingletonInputs) {
  EXPECT_TRUE(MortonOrder({}, 0.5).empty());
  EXPECT_EQ(MortonOrder({{5, 5, 5}}, 0.5), (std::vector<std::uint32_t>{0}));
}

TEST(MortonOrderTest, TheOrderIsTheSameForEveryThreadCount) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<Eigen::Vector3f> p(50000);
  for (auto& x : p) x = Eigen::Vector3f(u(rng), u(rng), u(rng));
  std::vector<std::uint32_t> one, two;
  ThreadLimit(1).Run([&] { one = MortonOrder(p, 0.01); });
  ThreadLimit(2).Run([&] { two = MortonOrder(p, 0.01); });
  EXPECT_EQ(one, two);
  // Consecutive points are close: the mean step is a small fraction of the input order's.
  double sorted_step = 0, input_step = 0;
  for (std::size_t i = 1; i < one.size(); ++i) {
    sorted_step += (p[one[i]] - p[one[i - 1]]).norm();
    input_step += (p[i] - p[i - 1]).norm();
  }
  EXPECT_LT(sorted_step, 0.25 * input_step);
}

}  // namespace
}  // namespace symscan
