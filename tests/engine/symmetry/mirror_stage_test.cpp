// The mirror stage (mirror_stage.cpp) over a DetectionState: without verified reflections it
// searches nothing; a box is its own mirror image about its mid-plane, and under that verified
// reflection its halves are kept as a mirror symmetry; a stopped Progress cancels the search.
#include "engine/symmetry/detection_state.h"

#include <gtest/gtest.h>

#include "tests/support/detection_state_scene.h"

namespace symscan {
namespace {

// The box's mirror plane x = 0.2 (it is 0.4 m long), as a relation earlier stages verified.
const RigidTransform kMirror = RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0.2);

std::unique_ptr<testing::DetectionStateScene> BoxScene() {
  auto s = testing::DetectionStateScene::WithFeatures(testing::BoxRow(1, 0), {.seed = 2});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  if (!s.ok()) return nullptr;
  (*s)->state().out.relations.push_back({kMirror, 1.0, -1});
  return std::move(s).value();
}

TEST(MirrorStageTest, WithoutReflectionsNothingIsSearched) {
  auto s = testing::DetectionStateScene::WithoutFeatures(testing::BoxRow(1, 0), 0.01);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  (*s)->state().out.relations.push_back({RigidTransform::Translation({1, 0, 0}), 1.0, -1});
  ASSERT_TRUE(RunMirrorStage((*s)->state()).ok());
  EXPECT_TRUE((*s)->state().out.symmetries.empty());
}

TEST(MirrorStageTest, TheBoxHalvesAreKeptUnderItsMirror) {
  auto scene = BoxScene();
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  ASSERT_TRUE(RunMirrorStage(s).ok());
  ASSERT_FALSE(s.out.symmetries.empty());
  const DetectedSymmetry& d = s.out.symmetries[0];
  EXPECT_EQ(d.found_by, SymmetrySource::kMirror);
  ASSERT_EQ(d.instances.size(), 2u);
  EXPECT_TRUE(d.instances[1].is_reflection());
  EXPECT_LT(d.instances[1].RotationAngleTo(kMirror), 0.05);
  EXPECT_GE(d.instance_points[0] + d.instance_points[1], s.options.min_points);
}

TEST(MirrorStageTest, AStoppedProgressCancelsTheSearch) {
  auto scene = BoxScene();
  ASSERT_NE(scene, nullptr);
  scene->progress.RequestStop();
  EXPECT_EQ(RunMirrorStage(scene->state()).code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
