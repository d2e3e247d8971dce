#include "engine/symmetry/point_labels.h"

#include <thread>

#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(PointLabelsTest, ReadsLikeTheDenseVector) {
  const PointLabels labels(10, {{7, 2}, {1, 0}, {4, 1}});
  EXPECT_EQ(labels.size(), 10u);
  EXPECT_EQ(labels.labelled(), 3u);
  EXPECT_EQ(labels.points(), (std::vector<std::uint32_t>{1, 4, 7}));
  EXPECT_EQ(labels.labels(), (std::vector<std::int32_t>{0, 1, 2}));
  const std::vector<std::int32_t> dense{-1, 0, -1, -1, 1, -1, -1, 2, -1, -1};
  EXPECT_EQ(labels.Dense(), dense);
  for (std::size_t p = 0; p < dense.size(); ++p) EXPECT_EQ(labels[p], dense[p]) << p;
  EXPECT_EQ(labels[1000], -1);  // beyond the scan: unlabelled
  EXPECT_EQ(PointLabels().Dense(), std::vector<std::int32_t>{});
}

TEST(PointLabelsTest, EqualityComparesEveryLabel) {
  EXPECT_EQ(PointLabels(5, {{1, 0}, {3, 1}}), PointLabels(5, {{3, 1}, {1, 0}}));
  EXPECT_FALSE(PointLabels(5, {{1, 0}, {3, 1}}) == PointLabels(5, {{1, 0}, {3, 2}}));
  EXPECT_FALSE(PointLabels(5, {{1, 0}}) == PointLabels(6, {{1, 0}}));
}

// A scratch array goes back to the pool clean: the next validation sees no label of the last.
TEST(LabelScratchTest, ComesBackClearedAndIsReused) {
  LabelPool pool;
  {
    LabelScratch s(pool, 100);
    s.Set(5, 3);
    s.Set(99, 0);
    EXPECT_EQ(s[5], 3);
    EXPECT_EQ(s[6], -1);
    const PointLabels l = s.Labels(100);
    EXPECT_EQ(l.size(), 100u);
    EXPECT_EQ(l.points(), (std::vector<std::uint32_t>{5, 99}));
    EXPECT_EQ(l.labels(), (std::vector<std::int32_t>{3, 0}));
  }
  // The same array, all -1 again, also for a smaller scan.
  std::vector<std::int32_t> back = pool.Take(50);
  ASSERT_EQ(back.size(), 100u);
  EXPECT_EQ(back, std::vector<std::int32_t>(100, -1));
  const std::int32_t* data = back.data();
  pool.Give(std::move(back));
  {
    LabelScratch s(pool, 50);
    EXPECT_EQ(s.Labels(50).labelled(), 0u);
    std::vector<std::int32_t> other = pool.Take(50);  // taken while the first is out: another array
    EXPECT_NE(other.data(), data);
    pool.Give(std::move(other));
  }
  {
    LabelScratch s(pool, 200);  // a larger scan gets an array that fits
    for (std::uint32_t p = 0; p < 200; ++p) ASSERT_EQ(s[p], -1) << p;
  }
}

TEST(LabelScratchTest, ThreadsShareOnePool) {
  LabelPool pool;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&pool, t] {
      for (int round = 0; round < 200; ++round) {
        LabelScratch s(pool, 64);
        for (std::uint32_t p = 0; p < 64; ++p) ASSERT_EQ(s[p], -1);
        for (std::uint32_t p = static_cast<std::uint32_t>(t); p < 64; p += 4) s.Set(p, t);
        ASSERT_EQ(s.Labels(64).labelled(), 16u);
      }
    });
  for (auto& th : threads) th.join();
}

}  // namespace
}  // namespace symscan
