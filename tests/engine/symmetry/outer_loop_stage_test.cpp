// The outer loop (thesis 4.5, outer_loop_stage.cpp) over a DetectionState: on a small glyph
// plate it keeps symmetries that cover min_points, labels their points and visits their bases;
// with fewer than two bases it does nothing; a stopped Progress cancels it.
#include "engine/symmetry/detection_state.h"

#include <gtest/gtest.h>

#include "tests/support/detection_state_scene.h"
#include "tests/support/glyph_plate.h"

namespace symscan {
namespace {

std::unique_ptr<testing::DetectionStateScene> PlateScene() {
  SymmetryDetectionOptions o;
  o.inner.min_match_score = 8;  // a glyph carries few line samples at this resolution
  o.max_outer = 3;
  const auto plate = testing::GenerateGlyphPlate({.copies_per_type = 2, .mirrored_per_type = 0, .spacing = 0.015, .seed = 5});
  auto s = testing::DetectionStateScene::WithFeatures(plate.cloud, {.seed = 2}, o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? std::move(s).value() : nullptr;
}

TEST(OuterLoopStageTest, KeepsSymmetriesOfTheGlyphsAndLabelsTheirPoints) {
  auto scene = PlateScene();
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  ASSERT_GE(s.features.bases.size(), 2u);
  ASSERT_TRUE(RunOuterLoop(s).ok());
  EXPECT_GE(s.out.outer_rounds, 1);
  ASSERT_FALSE(s.out.symmetries.empty());
  EXPECT_GT(s.out.funnel.validations, 0u);
  for (std::size_t id = 0; id < s.out.symmetries.size(); ++id) {
    const DetectedSymmetry& d = s.out.symmetries[id];
    EXPECT_TRUE(d.found_by == SymmetrySource::kOuterLoop || d.found_by == SymmetrySource::kOuterRunnerUp) << id;
    ASSERT_GE(d.instances.size(), 2u) << id;
    std::size_t covered = 0, labelled = 0;
    for (std::size_t n : d.instance_points) covered += n;
    for (std::int32_t x : s.out.point_symmetry) labelled += x == static_cast<std::int32_t>(id) ? 1 : 0;
    EXPECT_GE(covered, s.options.min_points) << id;
    EXPECT_EQ(labelled, covered) << id;
    EXPECT_EQ(s.usable[d.base0], 0) << "a kept symmetry's base is visited";
  }
  EXPECT_FALSE(s.out.relations.empty());
}

TEST(OuterLoopStageTest, FewerThanTwoBasesEndTheLoopAtOnce) {
  auto s = testing::DetectionStateScene::WithoutFeatures(testing::BoxRow(2, 0.6), 0.01);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_TRUE(RunOuterLoop((*s)->state()).ok());
  EXPECT_EQ((*s)->state().out.outer_rounds, 1);
  EXPECT_TRUE((*s)->state().out.symmetries.empty());
}

TEST(OuterLoopStageTest, AStoppedProgressCancelsTheLoop) {
  auto scene = PlateScene();
  ASSERT_NE(scene, nullptr);
  scene->progress.RequestStop();
  EXPECT_EQ(RunOuterLoop(scene->state()).code(), StatusCode::kCancelled);
  EXPECT_TRUE(scene->state().out.symmetries.empty());
}

}  // namespace
}  // namespace symscan
