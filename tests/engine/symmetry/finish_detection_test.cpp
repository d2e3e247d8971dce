// The detection's last stages (finish_detection.cpp): deferred global symmetries validated
// again on what is left, completion and gap closing over the kept symmetries, and the final
// order with its renumbered labels, and instance verification (verify_instances.h).
#include "engine/symmetry/detection_state.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "tests/support/detection_state_scene.h"

namespace symscan {
namespace {

TEST(OrderByImportanceTest, SortsByScoreRenumbersLabelsAndSortsRelationsBySupport) {
  SymmetryDetection out;
  out.symmetries.resize(3);
  out.symmetries[0].score = 1;
  out.symmetries[1].score = 3;
  out.symmetries[2].score = 2;
  out.symmetries[0].base0 = 10;
  out.symmetries[1].base0 = 11;
  out.symmetries[2].base0 = 12;
  out.point_symmetry = {0, 1, 2, -1, 2};
  out.relations = {{RigidTransform(), 0.2, 0}, {RigidTransform(), 0.9, 2}, {RigidTransform(), 0.5, -1}, {RigidTransform(), 0.7, 1}};
  OrderByImportance(out);
  ASSERT_EQ(out.symmetries.size(), 3u);
  EXPECT_EQ(out.symmetries[0].base0, 11u);  // score 3
  EXPECT_EQ(out.symmetries[1].base0, 12u);  // score 2
  EXPECT_EQ(out.symmetries[2].base0, 10u);  // score 1
  EXPECT_EQ(out.point_symmetry, (std::vector<std::int32_t>{2, 0, 1, -1, 1}));
  ASSERT_EQ(out.relations.size(), 4u);
  EXPECT_DOUBLE_EQ(out.relations[0].support, 0.9);
  EXPECT_EQ(out.relations[0].symmetry, 1);  // was symmetry 2
  EXPECT_EQ(out.relations[1].symmetry, 0);  // support 0.7, was 1
  EXPECT_EQ(out.relations[2].symmetry, -1);
  EXPECT_EQ(out.relations[3].symmetry, 2);  // support 0.2, was 0
}

TEST(OrderByImportanceTest, EqualScoresKeepTheirOrder) {
  SymmetryDetection out;
  out.symmetries.resize(2);
  out.symmetries[0].score = out.symmetries[1].score = 5;
  out.symmetries[1].base0 = 1;
  out.point_symmetry = {1, 0};
  OrderByImportance(out);
  EXPECT_EQ(out.symmetries[1].base0, 1u);
  EXPECT_EQ(out.point_symmetry, (std::vector<std::int32_t>{1, 0}));
}

// Two boxes 0.6 m apart: a deferred global symmetry (the translation between them) that still
// validates on the unclaimed scan is kept as symmetry `id` with its relation pointing at it.
class FinishDetectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SymmetryDetectionOptions o;
    o.free_point_trees = false;
    auto s = testing::DetectionStateScene::WithoutFeatures(testing::BoxRow(2, 0.6), 0.01, o);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    scene_ = std::move(s).value();
  }
  // The deferred candidate: box 0 onto box 1, grown from box 0's top corner.
  void Defer() {
    SymmetryCandidate g;
    g.reference = Eigen::Vector3d(0.2, 0.125, 0.2);
    g.validated.instances = {RigidTransform(), RigidTransform::Translation({0.6, 0, 0})};
    scene_->state().deferred.push_back(g);
  }
  std::unique_ptr<testing::DetectionStateScene> scene_;
};

TEST_F(FinishDetectionTest, ADeferredGlobalThatStillValidatesIsKept) {
  DetectionState& s = scene_->state();
  Defer();
  ASSERT_TRUE(KeepDeferredGlobals(s).ok());
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  const DetectedSymmetry& d = s.out.symmetries[0];
  EXPECT_EQ(d.found_by, SymmetrySource::kDeferredGlobal);
  ASSERT_EQ(d.instances.size(), 2u);
  EXPECT_NEAR(d.instances[1].translation().x(), 0.6, 1e-9);
  EXPECT_GE(d.instance_points[0] + d.instance_points[1], s.options.min_points);
  ASSERT_EQ(s.out.relations.size(), 1u);
  EXPECT_EQ(s.out.relations[0].symmetry, 0);
  std::size_t labelled = 0;
  for (std::int32_t id : s.out.point_symmetry) labelled += id == 0 ? 1 : 0;
  EXPECT_EQ(labelled, d.instance_points[0] + d.instance_points[1]);
}

TEST_F(FinishDetectionTest, ADeferredGlobalOnClaimedPointsIsNotKept) {
  DetectionState& s = scene_->state();
  std::fill(s.out.point_symmetry.begin(), s.out.point_symmetry.end(), 7);  // an earlier symmetry owns it all
  Defer();
  ASSERT_TRUE(KeepDeferredGlobals(s).ok());
  EXPECT_TRUE(s.out.symmetries.empty());
  EXPECT_TRUE(s.out.relations.empty());
}

TEST_F(FinishDetectionTest, AStoppedProgressCancelsTheDeferredValidation) {
  Defer();
  scene_->progress.RequestStop();
  EXPECT_EQ(KeepDeferredGlobals(scene_->state()).code(), StatusCode::kCancelled);
  EXPECT_TRUE(scene_->state().out.symmetries.empty());
}

// Completion and gap closing keep the labels and the per-instance counts consistent.
TEST_F(FinishDetectionTest, CompletionAndGapClosingKeepLabelsAndCountsConsistent) {
  DetectionState& s = scene_->state();
  ASSERT_TRUE(CompleteAllSymmetries(s).ok());  // nothing kept yet: nothing to do
  ASSERT_TRUE(CloseAllInstanceGaps(s).ok());
  EXPECT_EQ(s.out.gap_closing.added, 0u);
  Defer();
  ASSERT_TRUE(KeepDeferredGlobals(s).ok());
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  ASSERT_TRUE(CompleteAllSymmetries(s).ok());
  std::size_t before = 0;
  for (std::int32_t id : s.out.point_symmetry) before += id >= 0 ? 1 : 0;
  ASSERT_TRUE(CloseAllInstanceGaps(s).ok());
  std::size_t after = 0;
  std::vector<std::size_t> per_instance(s.out.symmetries[0].instances.size(), 0);
  for (std::size_t p = 0; p < s.out.point_symmetry.size(); ++p) {
    if (s.out.point_symmetry[p] < 0) continue;
    ++after;
    ++per_instance[static_cast<std::size_t>(s.out.point_instance[p])];
  }
  EXPECT_EQ(after, before + s.out.gap_closing.added);
  EXPECT_EQ(per_instance, s.out.symmetries[0].instance_points);
  const auto& u = s.out.symmetries[0].urshape_points;
  EXPECT_TRUE(std::is_sorted(u.begin(), u.end()));
  EXPECT_EQ(u.size(), s.out.symmetries[0].instance_points[0]);
}

// Instance verification: the deferred box symmetry's instance passes; with its transform lifted
// 0.3 m off the boxes it no longer carries its own points onto the scan, so it is dropped and the
// symmetry, left with one instance, goes with it (labels freed, relations unpointed).
TEST_F(FinishDetectionTest, VerificationKeepsTrueInstancesAndDropsOnesThatLandOffTheScan) {
  DetectionState& s = scene_->state();
  Defer();
  ASSERT_TRUE(KeepDeferredGlobals(s).ok());
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  ASSERT_TRUE(VerifyAllInstances(s).ok());
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  EXPECT_EQ(s.out.symmetries[0].instances.size(), 2u);
  EXPECT_EQ(s.out.funnel.unverified_instances, 0u);
  s.out.symmetries[0].instances[1] = RigidTransform::Translation({0.6, 0, 0.3});
  ASSERT_TRUE(VerifyAllInstances(s).ok());
  EXPECT_TRUE(s.out.symmetries.empty());
  EXPECT_EQ(s.out.funnel.unverified_instances, 1u);
  EXPECT_EQ(s.out.funnel.unverified_symmetries, 1u);
  EXPECT_TRUE(std::all_of(s.out.point_symmetry.begin(), s.out.point_symmetry.end(), [](std::int32_t id) { return id < 0; }));
  EXPECT_TRUE(std::all_of(s.out.point_instance.begin(), s.out.point_instance.end(), [](std::int32_t i) { return i < 0; }));
  for (const auto& r : s.out.relations) EXPECT_EQ(r.symmetry, -1);
}

// An urshape lying on the support planes (as the segment stage marks them) is a patch of plane.
TEST_F(FinishDetectionTest, VerificationDropsASymmetryOnTheSupportPlanes) {
  DetectionState& s = scene_->state();
  Defer();
  ASSERT_TRUE(KeepDeferredGlobals(s).ok());
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  s.on_support.assign(s.cloud.size(), 1);
  ASSERT_TRUE(VerifyAllInstances(s).ok());
  EXPECT_TRUE(s.out.symmetries.empty());
}

TEST(LandingShareTest, CountsTheSampledPointsThatLandOnTheScan) {
  PointCloud cloud;
  for (int i = 0; i < 100; ++i) cloud.positions.emplace_back(0.01f * static_cast<float>(i), 0.f, 0.f);
  const KdTree tree(cloud.positions);
  std::vector<std::uint32_t> all(100);
  for (std::uint32_t i = 0; i < 100; ++i) all[i] = i;
  EXPECT_DOUBLE_EQ(LandingShare(cloud, tree, all, RigidTransform(), 0.001, 64), 1.0);
  EXPECT_DOUBLE_EQ(LandingShare(cloud, tree, all, RigidTransform::Translation({0, 0.1, 0}), 0.01, 64), 0.0);
  // Half the row lands beyond its end.
  EXPECT_NEAR(LandingShare(cloud, tree, all, RigidTransform::Translation({0.5, 0, 0}), 0.001, 100), 0.5, 0.02);
  EXPECT_EQ(LandingShare(cloud, tree, {}, RigidTransform(), 0.01, 64), 0.0);
  InstanceVerificationOptions bad;
  bad.min_landing = 2;
  EXPECT_NE(bad.Validate().message().find("min_landing"), std::string::npos);
  bad = {};
  bad.max_support_share = 0;
  EXPECT_NE(bad.Validate().message().find("max_support_share"), std::string::npos);
}

}  // namespace
}  // namespace symscan
