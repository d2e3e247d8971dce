#include "engine/spatial/kd_tree.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace symscan {
namespace {

std::vector<Eigen::Vector3f> RandomPoints(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Eigen::Vector3f> p(n);
  for (auto& x : p) x = {u(rng), u(rng), u(rng)};
  return p;
}

// Brute force: the k nearest within r (r = inf: the k nearest).
std::vector<Neighbor> BruteKnn(const std::vector<Eigen::Vector3f>& p, const Eigen::Vector3f& q, std::size_t k, float r) {
  std::vector<Neighbor> all;
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const float d2 = (p[i] - q).squaredNorm();
    if (d2 < r * r) all.emplace_back(i, d2);
  }
  std::sort(all.begin(), all.end(), [](const Neighbor& a, const Neighbor& b) { return a.second < b.second; });
  if (all.size() > k) all.resize(k);
  return all;
}

TEST(KdTreeTest, KnnMatchesBruteForceWithAndWithoutARadius) {
  const auto pts = RandomPoints(5000, 1);
  const KdTree tree(pts);
  const auto queries = RandomPoints(200, 2);
  std::vector<Neighbor> nb;
  std::size_t partial = 0;
  for (const auto& q : queries) {
    for (float r : {std::numeric_limits<float>::infinity(), 0.05f, 0.02f}) {
      tree.Knn(q, 4, nb, r);
      const auto truth = BruteKnn(pts, q, 4, r);
      ASSERT_EQ(nb.size(), truth.size()) << "radius " << r;
      for (std::size_t i = 0; i < nb.size(); ++i) {
        EXPECT_FLOAT_EQ(nb[i].second, truth[i].second);
        EXPECT_LT(nb[i].second, r * r);
      }
      partial += nb.size() < 4 ? 1 : 0;
    }
  }
  EXPECT_GT(partial, 0u);  // some bounded queries found fewer than k: the bound is exercised
}

TEST(KdTreeTest, BoundedKnnFarFromEveryPointFindsNothing) {
  const auto pts = RandomPoints(1000, 3);
  const KdTree tree(pts);
  std::vector<Neighbor> nb;
  tree.Knn({5, 5, 5}, 4, nb, 1.0f);
  EXPECT_TRUE(nb.empty());
  tree.Knn({5, 5, 5}, 4, nb);
  EXPECT_EQ(nb.size(), 4u);
}

TEST(KdTreeTest, EveryLeafSizeFindsTheSamePoints) {
  const auto pts = RandomPoints(4000, 6);
  const KdTree reference(pts);
  const auto queries = RandomPoints(50, 7);
  auto as_set = [](std::vector<Neighbor> nb) {
    std::sort(nb.begin(), nb.end());
    return nb;
  };
  for (std::size_t leaf : {std::size_t{1}, KdTree::kWideLeafSize, std::size_t{200}}) {
    const KdTree tree(pts, leaf);
    std::vector<Neighbor> a, b;
    for (const auto& q : queries) {
      reference.Radius(q, 0.1f, a);
      tree.Radius(q, 0.1f, b);
      ASSERT_FALSE(a.empty());
      EXPECT_EQ(as_set(a), as_set(b)) << "leaf size " << leaf;
      reference.Knn(q, 7, a);
      tree.Knn(q, 7, b);
      EXPECT_EQ(a, b) << "leaf size " << leaf;
    }
  }
}

TEST(KdTreeTest, CountWithinMatchesBruteForceUpToTheLimit) {
  const auto pts = RandomPoints(5000, 4);
  const KdTree tree(pts);
  const auto queries = RandomPoints(100, 5);
  auto even = [](std::uint32_t j) { return j % 2 == 0; };
  std::size_t capped = 0, below = 0;
  for (const auto& q : queries) {
    for (float r : {0.03f, 0.08f}) {
      std::size_t truth = 0;
      for (std::uint32_t i = 0; i < pts.size(); ++i) truth += (pts[i] - q).squaredNorm() < r * r && even(i) ? 1 : 0;
      for (std::size_t limit : {std::size_t{1}, std::size_t{6}, std::size_t{100000}}) {
        EXPECT_EQ(tree.CountWithin(q, r, limit, even), std::min(truth, limit)) << "radius " << r << " limit " << limit;
        capped += truth > limit ? 1 : 0;
        below += truth < limit ? 1 : 0;
      }
    }
  }
  EXPECT_GT(capped, 0u);  // both sides of the limit are exercised
  EXPECT_GT(below, 0u);
  EXPECT_EQ(tree.CountWithin(queries[0], 0.1f, 0, even), 0u);
}

}  // namespace
}  // namespace symscan
