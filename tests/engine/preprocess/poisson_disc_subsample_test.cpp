#include "engine/preprocess/poisson_disc_subsample.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/spatial/kd_tree.h"
#include "tests/support/reference_poisson_disc.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(PoissonDiscSubsampleTest, MinimumDistanceAndMaximality) {
  const PointCloud c = testing::SamplePlane(1, 1, {.spacing = 0.005});
  const double r = 0.03;
  auto keep = PoissonDiscSubsample(c.positions, {.radius = r, .seed = 4});
  ASSERT_TRUE(keep.ok());
  std::vector<Eigen::Vector3f> kept;
  for (auto i : *keep) kept.push_back(c.positions[i]);
  KdTree tree(kept);
  std::vector<Neighbor> nb;
  for (const auto& p : kept) {
    tree.Knn(p, 2, nb);
    EXPECT_GE(std::sqrt(nb[1].second), r * 0.999);
  }
  for (const auto& p : c.positions) {  // every dropped point is covered
    tree.Knn(p, 1, nb);
    EXPECT_LT(std::sqrt(nb[0].second), r);
  }
  // Same seed, same subset; another seed, another subset.
  EXPECT_EQ(*PoissonDiscSubsample(c.positions, {.radius = r, .seed = 4}), *keep);
  EXPECT_NE(*PoissonDiscSubsample(c.positions, {.radius = r, .seed = 5}), *keep);
  EXPECT_EQ(PoissonDiscSubsample(c.positions, {.radius = 0}).status().code(), StatusCode::kInvalidArgument);
}

// The fast grid (2r cells, inline slots, overflow lists, growth) keeps exactly the subset of the
// plain greedy, on clouds that stress each part of it.
TEST(PoissonDiscSubsampleTest, KeepsTheSameSubsetAsThePlainGreedy) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  struct Case {
    const char* name;
    std::vector<Eigen::Vector3f> points;
    double radius;
  };
  std::vector<Case> cases;
  std::vector<Eigen::Vector3f> volume(200000);  // a filled cube: more than 4 kept per cell, overflow lists
  for (auto& p : volume) p = {u(rng), u(rng), u(rng)};
  cases.push_back({"volume", volume, 0.06});
  std::vector<Eigen::Vector3f> far = volume;  // far from the origin, negative cell indices
  for (auto& p : far) p = p * 50.0f + Eigen::Vector3f(-3000, 1200, -75);
  cases.push_back({"far", far, 0.7});
  std::vector<Eigen::Vector3f> lattice;  // points exactly r apart, on cell borders
  for (int x = -20; x < 20; ++x)
    for (int y = -20; y < 20; ++y)
      for (int z = 0; z < 3; ++z) lattice.push_back(Eigen::Vector3f(x, y, z) * 0.25f);
  cases.push_back({"lattice", lattice, 0.25});
  cases.push_back({"lattice, radius a little over the spacing", lattice, 0.2500001});
  cases.push_back({"plane", testing::SamplePlane(2, 1, {.spacing = 0.004}).positions, 0.013});
  cases.push_back({"few", {volume.begin(), volume.begin() + 5}, 0.5});
  cases.push_back({"none", {}, 0.5});
  for (const Case& c : cases) {
    for (std::uint64_t seed : {1u, 9u}) {
      auto keep = PoissonDiscSubsample(c.points, {.radius = c.radius, .seed = seed});
      ASSERT_TRUE(keep.ok()) << c.name;
      EXPECT_EQ(*keep, testing::ReferencePoissonDisc(c.points, c.radius, seed)) << c.name << ", seed " << seed;
    }
  }
}

}  // namespace
}  // namespace symscan
