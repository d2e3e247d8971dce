#include "engine/preprocess/estimate_sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

TEST(EstimateSamplingTest, RecoversGeneratorSpacingAndNoise) {
  for (double spacing : {0.005, 0.02}) {
    for (double noise_factor : {0.0, 0.25, 0.5}) {
      const double noise = noise_factor * spacing;
      const PointCloud c = testing::SamplePlane(200 * spacing, 150 * spacing, {.spacing = spacing, .noise = noise, .jitter = 0.02, .seed = 11});
      KdTree tree(c.positions);
      auto e = EstimateSampling(c, tree);
      ASSERT_TRUE(e.ok()) << e.status().ToString();
      EXPECT_NEAR(e->spacing, spacing, 0.08 * spacing) << "spacing " << spacing << " noise " << noise;
      EXPECT_NEAR(e->noise, noise, 0.15 * noise + 0.02 * spacing) << "spacing " << spacing << " noise " << noise;
      EXPECT_NEAR(e->spacing_area_weighted, spacing, 0.08 * spacing);
    }
  }
}

TEST(EstimateSamplingTest, AreaWeightedSpacingFollowsTheSurfaceNotThePointCount) {
  // 1 m^2 at 5 mm spacing (40,000 points) beside 3 m^2 at 20 mm (7,500 points): most points are
  // dense, most surface is sparse.
  PointCloud dense = testing::SamplePlane(1, 1, {.spacing = 0.005, .jitter = 0.02});
  const PointCloud sparse = testing::SamplePlane(3, 1, {.spacing = 0.02, .jitter = 0.02});
  for (auto p : sparse.positions) dense.positions.push_back(p + Eigen::Vector3f(1.5f, 0, 0));
  KdTree tree(dense.positions);
  auto e = EstimateSampling(dense, tree, {.max_samples = 200000});
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->spacing, 0.005, 0.0005);
  EXPECT_NEAR(e->spacing_area_weighted, 0.02, 0.002);
  auto area = ChooseEpsilonRes(*e, std::nullopt, SpacingStatistic::kAreaWeightedMedian);
  ASSERT_TRUE(area.ok());
  EXPECT_NEAR(area->value, 0.02, 0.002);
}

TEST(EstimateSamplingTest, DensitySpacingIsTheMeanSpacingForGridAndRandomSamplings) {
  // Same density (one point per 1 cm^2) once as a near-regular grid and once uniformly at
  // random, as an unstructured scan would be: the nearest-neighbour median drops to about
  // sqrt(ln 2 / pi) = 0.47 cm on the random one, the density statistic stays at 1 cm.
  const double h = 0.01;
  const PointCloud grid = testing::SamplePlane(2, 2, {.spacing = h, .jitter = 0.02, .seed = 3});
  PointCloud random;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  for (std::size_t i = 0; i < grid.size(); ++i) random.positions.emplace_back(u(rng), u(rng), 0.0f);
  for (const PointCloud* c : {&grid, static_cast<const PointCloud*>(&random)}) {
    KdTree tree(c->positions);
    auto e = EstimateSampling(*c, tree);
    ASSERT_TRUE(e.ok()) << e.status().ToString();
    EXPECT_NEAR(e->spacing_density, h, 0.08 * h) << (c == &grid ? "grid" : "random");
    auto choice = ChooseEpsilonRes(*e, std::nullopt, SpacingStatistic::kDensity);
    ASSERT_TRUE(choice.ok());
    EXPECT_DOUBLE_EQ(choice->value, e->spacing_density);
    EXPECT_NE(choice->derivation.find("density"), std::string::npos) << choice->derivation;
    if (c == &random) {
      EXPECT_NEAR(e->spacing, std::sqrt(std::log(2.0) / M_PI) * h, 0.08 * h);
    } else {
      EXPECT_NEAR(e->spacing, h, 0.08 * h);
    }
  }
}

TEST(EstimateSamplingTest, SpacingStatisticNames) {
  EXPECT_EQ(*ParseSpacingStatistic("auto"), SpacingStatistic::kAuto);
  EXPECT_EQ(*ParseSpacingStatistic("median"), SpacingStatistic::kMedian);
  EXPECT_EQ(*ParseSpacingStatistic("area-weighted"), SpacingStatistic::kAreaWeightedMedian);
  EXPECT_EQ(*ParseSpacingStatistic("density"), SpacingStatistic::kDensity);
  auto bad = ParseSpacingStatistic("Median");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("'Median'"), std::string::npos);
}

TEST(EstimateSamplingTest, EpsilonResIsTheLargerOrTheUsersValue) {
  SamplingEstimate e{.spacing = 0.01, .noise = 0.03};
  auto auto_eps = ChooseEpsilonRes(e, std::nullopt);
  ASSERT_TRUE(auto_eps.ok());
  EXPECT_DOUBLE_EQ(auto_eps->value, 0.03);
  EXPECT_TRUE(auto_eps->estimated);
  EXPECT_NE(auto_eps->derivation.find("noise"), std::string::npos);
  auto user = ChooseEpsilonRes(e, 0.5);
  ASSERT_TRUE(user.ok());
  EXPECT_DOUBLE_EQ(user->value, 0.5);
  EXPECT_FALSE(user->estimated);
  EXPECT_EQ(ChooseEpsilonRes(e, -1.0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ChooseEpsilonRes(e, 0.0).status().code(), StatusCode::kInvalidArgument);
}

TEST(EstimateSamplingTest, TooFewOrCoincidentPoints) {
  PointCloud c;
  c.positions.assign(5, Eigen::Vector3f::Zero());
  KdTree t5(c.positions);
  EXPECT_EQ(EstimateSampling(c, t5).status().code(), StatusCode::kFailedPrecondition);
  c.positions.assign(100, Eigen::Vector3f(1, 2, 3));
  KdTree t100(c.positions);
  EXPECT_EQ(EstimateSampling(c, t100).status().code(), StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace symscan
