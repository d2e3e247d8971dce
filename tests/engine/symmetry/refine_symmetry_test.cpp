// Refinement's acceptance rule (KeepsExtension) and the neighbour search its prediction uses.
#include "engine/symmetry/refine_symmetry.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

ValidatedSymmetry Symmetry(std::size_t voxels, std::size_t instances, std::size_t points_each) {
  ValidatedSymmetry v;
  v.urshape_voxels = voxels;
  v.instance_points.assign(instances, points_each);
  v.score = static_cast<double>(voxels) * static_cast<double>(instances * instances);
  return v;
}

// A window symmetry (300 voxels, 41 instances of 200 points) and what refinement might offer.
TEST(RefineSymmetryTest, AnExtensionMustRaiseTheScoreAndTheCoverage) {
  const ValidatedSymmetry windows = Symmetry(300, 41, 200);  // score 504,300; 8,200 points
  // 1,001 instances on a one-voxel urshape: score 1,002,001 (higher), 1,001 points (less).
  EXPECT_FALSE(KeepsExtension(windows, Symmetry(1, 1001, 1)));
  // 60 instances on a slightly smaller urshape: both rise.
  EXPECT_TRUE(KeepsExtension(windows, Symmetry(280, 60, 190)));
  // More coverage but a lower score (the thesis' test fails): kept as it was.
  EXPECT_FALSE(KeepsExtension(windows, Symmetry(900, 12, 800)));
  EXPECT_FALSE(KeepsExtension(windows, windows));  // nothing gained
}

TEST(RefineSymmetryTest, OnlyTheBestScoringAdditionsAreValidated) {
  const std::vector<double> scores = {12, 40, 11, 40, 25, 10, 39};
  // 2 instances known, 2 each: the 4 best (40, 40, 39, 25), in the order they were added.
  EXPECT_EQ(AdditionsToValidate(scores, 2, 2), (std::vector<std::size_t>{1, 3, 4, 6}));
  // A tie at the cut goes to the earlier one.
  EXPECT_EQ(AdditionsToValidate(scores, 1, 1), (std::vector<std::size_t>{1}));
  EXPECT_EQ(AdditionsToValidate(scores, 2, 0).size(), scores.size());   // 0 = all
  EXPECT_EQ(AdditionsToValidate(scores, 4, 2).size(), scores.size());   // under the cap
  EXPECT_TRUE(AdditionsToValidate({}, 3, 4).empty());
}

TEST(RefineSymmetryTest, NearestInstancesByWhereTheyMapTheReference) {
  const std::vector<RigidTransform> t = {RigidTransform(), RigidTransform::Translation({1, 0, 0}),
                                         RigidTransform::Translation({5, 0, 0})};
  const auto nearest = NearestInstances(t, Eigen::Vector3d::Zero());
  ASSERT_EQ(nearest.size(), 3u);
  EXPECT_EQ(nearest[0], 1u);
  EXPECT_EQ(nearest[1], 0u);
  EXPECT_EQ(nearest[2], 1u);
  EXPECT_EQ(NearestInstances({RigidTransform()}, Eigen::Vector3d::Zero()), std::vector<std::size_t>{0});
}

}  // namespace
}  // namespace symscan
