#include "engine/preprocess/poisson_disc_subsample.h"

#include <gtest/gtest.h>

#include "engine/spatial/kd_tree.h"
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

}  // namespace
}  // namespace symscan
