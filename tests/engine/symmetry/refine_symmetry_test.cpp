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

// Three bays 2.5 apart, the last two mirrored about the plane between them: the relations are the
// bay step both ways, the mirror, and the mirror composed with the step, each counted once per
// ordered pair that shows it.
TEST(RefineSymmetryTest, RelationsBetweenInstancesMergeRepeatedMaps) {
  const RigidTransform step = RigidTransform::Translation({2.5, 0, 0});
  const RigidTransform mirror = RigidTransform::PlaneReflection({1, 0, 0}, 3.75);  // x -> 7.5 - x
  const std::vector<RigidTransform> bays = {RigidTransform(), step, step * step};
  std::vector<std::pair<RigidTransform, int>> relations;
  const Eigen::Vector3d centre(1.25, 0, 0);
  RelationsBetweenInstances(bays, Eigen::Vector3d::Zero(), centre, 0.1, 8, relations);
  // 0->1 and 1->2 are +step, 1->0 and 2->1 are -step, 0->2 and 2->0 are +-2 steps.
  ASSERT_EQ(relations.size(), 4u);
  auto count_of = [&](const RigidTransform& t) {
    for (const auto& [r, n] : relations)
      if (r.is_reflection() == t.is_reflection() && (r.Apply(centre) - t.Apply(centre)).norm() < 1e-9) return n;
    return 0;
  };
  EXPECT_EQ(count_of(step), 2);
  EXPECT_EQ(count_of(step.Inverse()), 2);
  EXPECT_EQ(count_of(step * step), 1);
  // One neighbour each: the two-step maps are never formed.
  std::vector<std::pair<RigidTransform, int>> nearest_only;
  RelationsBetweenInstances(bays, Eigen::Vector3d::Zero(), centre, 0.1, 1, nearest_only);
  for (const auto& [r, n] : nearest_only) EXPECT_LT((r.Apply(centre) - centre).norm(), 2.6);
  // A mirrored instance: its maps to the others are reflections, merged with what is there.
  RelationsBetweenInstances({RigidTransform(), mirror}, Eigen::Vector3d::Zero(), centre, 0.1, 8, relations);
  EXPECT_EQ(count_of(mirror), 2);  // the mirror is its own inverse
  EXPECT_EQ(relations.size(), 5u);
}

}  // namespace
}  // namespace symscan
