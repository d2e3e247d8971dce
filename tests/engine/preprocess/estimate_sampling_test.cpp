#include "engine/preprocess/estimate_sampling.h"

#include <gtest/gtest.h>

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
    }
  }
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
