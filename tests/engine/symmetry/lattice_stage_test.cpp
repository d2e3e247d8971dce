// The lattice stage (lattice_stage.cpp) over a DetectionState: without lattice steps it searches
// nothing; under the step of a row of identical boxes it keeps a lattice symmetry whose
// instances sit at multiples of the step; a stopped Progress cancels it.
#include "engine/symmetry/detection_state.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/detection_state_scene.h"

namespace symscan {
namespace {

constexpr double kStep = 0.6;

std::unique_ptr<testing::DetectionStateScene> BoxRowScene() {
  auto s = testing::DetectionStateScene::WithFeatures(testing::BoxRow(4, kStep), {.seed = 2});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  if (!s.ok()) return nullptr;
  // The step an earlier symmetry would have recorded, both ways.
  (*s)->state().lattice = {{RigidTransform::Translation({kStep, 0, 0}), 3}, {RigidTransform::Translation({-kStep, 0, 0}), 3}};
  return std::move(s).value();
}

TEST(LatticeStageTest, WithoutStepsNothingIsSearched) {
  auto s = testing::DetectionStateScene::WithoutFeatures(testing::BoxRow(2, kStep), 0.01);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_TRUE(RunLatticeStage((*s)->state()).ok());
  EXPECT_TRUE((*s)->state().out.symmetries.empty());
}

TEST(LatticeStageTest, TheBoxesAreFoundUnderTheirStep) {
  auto scene = BoxRowScene();
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  ASSERT_TRUE(RunLatticeStage(s).ok());
  ASSERT_FALSE(s.out.symmetries.empty());
  const DetectedSymmetry& d = s.out.symmetries[0];
  EXPECT_EQ(d.found_by, SymmetrySource::kLattice);
  EXPECT_GE(d.instances.size(), 3u);
  for (const RigidTransform& t : d.instances) {
    EXPECT_TRUE(IsTranslation(t));
    const double k = t.translation().x() / kStep;
    EXPECT_NEAR(k, std::round(k), 0.05) << t.translation().transpose();
  }
  std::size_t covered = 0;
  for (std::size_t n : d.instance_points) covered += n;
  EXPECT_GE(covered, s.options.min_points);
  EXPECT_FALSE(s.out.relations.empty());
}

TEST(LatticeStageTest, AStoppedProgressCancelsTheSearch) {
  auto scene = BoxRowScene();
  ASSERT_NE(scene, nullptr);
  scene->progress.RequestStop();
  EXPECT_EQ(RunLatticeStage(scene->state()).code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
