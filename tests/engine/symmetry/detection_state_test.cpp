// DetectionState, what the detection's stages share: Create refuses a bad scale, Keep labels a
// symmetry's points and appends it (and refreshes the free-point tree), AddRelations merges a
// map within same_map / same_angle, IsGlobal, Record collects the lattice steps.
#include "engine/symmetry/detection_state.h"

#include <gtest/gtest.h>

#include "tests/support/detection_state_scene.h"

namespace symscan {
namespace {

PointCloud Plane() { return testing::SamplePlane(0.4, 0.4, {.spacing = 0.01}); }

// A candidate with instances at x = 0, step, 2 step, ... claiming points [100 i, 100 i + 100).
SymmetryCandidate Candidate(std::size_t cloud_size, std::size_t instances, double step = 0.1) {
  SymmetryCandidate c;
  c.lines.base0 = 3;
  c.lines.score = 42;
  c.reference = Eigen::Vector3d(0.05, 0.05, 0);
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  for (std::size_t i = 0; i < instances; ++i) {
    c.validated.instances.push_back(RigidTransform::Translation({step * static_cast<double>(i), 0, 0}));
    c.validated.instance_points.push_back(100);
    for (std::uint32_t p = 0; p < 100; ++p) entries.emplace_back(static_cast<std::uint32_t>(100 * i) + p, static_cast<std::int32_t>(i));
  }
  for (std::uint32_t p = 0; p < 100; ++p) c.validated.urshape_points.push_back(p);
  c.validated.point_instance = PointLabels(cloud_size, std::move(entries));
  c.validated.urshape_voxels = 12;
  c.validated.score = 24;
  return c;
}

std::unique_ptr<testing::DetectionStateScene> PlaneScene(const SymmetryDetectionOptions& o = {}) {
  auto s = testing::DetectionStateScene::WithoutFeatures(Plane(), 0.01, o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? std::move(s).value() : nullptr;
}

TEST(DetectionStateTest, CreateStartsWithNothingLabelledAndRefusesABadScale) {
  auto scene = PlaneScene();
  ASSERT_NE(scene, nullptr);
  const DetectionState& s = scene->state();
  EXPECT_EQ(s.out.point_symmetry, std::vector<std::int32_t>(scene->cloud().size(), -1));
  EXPECT_EQ(s.out.point_instance, std::vector<std::int32_t>(scene->cloud().size(), -1));
  EXPECT_TRUE(s.out.symmetries.empty());
  EXPECT_DOUBLE_EQ(s.voxel, 5 * 0.01);  // voxel_size_res x eps_res
  EXPECT_NE(s.index, nullptr);
  auto bad = testing::DetectionStateScene::WithoutFeatures(Plane(), 0, {});
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
}

TEST(DetectionStateTest, KeepLabelsThePointsAndAppendsTheSymmetry) {
  SymmetryDetectionOptions o;
  o.free_point_trees = false;
  auto scene = PlaneScene(o);
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  const SymmetryCandidate c = Candidate(scene->cloud().size(), 3);
  RefinementStats stats;
  stats.added_by_lattice = 2;
  s.Keep(c, stats, 0, SymmetrySource::kLattice);
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  const DetectedSymmetry& d = s.out.symmetries[0];
  EXPECT_EQ(d.found_by, SymmetrySource::kLattice);
  EXPECT_EQ(d.base0, 3u);
  EXPECT_EQ(d.instances.size(), 3u);
  EXPECT_EQ(d.instance_points, (std::vector<std::size_t>{100, 100, 100}));
  EXPECT_EQ(d.urshape_points.size(), 100u);
  EXPECT_DOUBLE_EQ(d.score, 24);
  EXPECT_DOUBLE_EQ(d.line_score, 42);
  EXPECT_EQ(d.refinement.added_by_lattice, 2u);
  for (std::size_t p = 0; p < scene->cloud().size(); ++p) {
    ASSERT_EQ(s.out.point_symmetry[p], p < 300 ? 0 : -1) << p;
    ASSERT_EQ(s.out.point_instance[p], p < 300 ? static_cast<std::int32_t>(p / 100) : -1) << p;
  }
  EXPECT_EQ(s.index->free_tree, nullptr);  // free_point_trees off
  // A second symmetry gets its own id.
  SymmetryCandidate other = Candidate(scene->cloud().size(), 2);
  other.validated.point_instance = PointLabels(scene->cloud().size(), {{500, 0}, {600, 1}});
  s.Keep(other, {}, 1, SymmetrySource::kMirror);
  ASSERT_EQ(s.out.symmetries.size(), 2u);
  EXPECT_EQ(s.out.point_symmetry[500], 1);
  EXPECT_EQ(s.out.point_instance[600], 1);
  EXPECT_EQ(s.out.point_symmetry[0], 0);
}

// With free_point_trees, a Keep that claims more than a fifth of the scan rebuilds the
// validation index's free-point tree over what is left.
TEST(DetectionStateTest, KeepRebuildsTheFreePointTree) {
  auto scene = PlaneScene();
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  const std::size_t n = scene->cloud().size();
  SymmetryCandidate c = Candidate(n, 1);
  std::vector<std::pair<std::uint32_t, std::int32_t>> half;
  for (std::uint32_t p = 0; p < n / 2; ++p) half.emplace_back(p, 0);
  c.validated.point_instance = PointLabels(n, std::move(half));
  s.Keep(c, {}, 0, SymmetrySource::kOuterLoop);
  ASSERT_NE(s.index->free_tree, nullptr);
  EXPECT_EQ(s.index->free_points.size(), n - n / 2);
  EXPECT_EQ(s.index->free_points.front(), n / 2);
}

TEST(DetectionStateTest, AddRelationsMergesTheSameMapAndKeepsOthersApart) {
  auto scene = PlaneScene();
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  SymmetryCandidate c = Candidate(scene->cloud().size(), 2);
  c.validated.instance_points = {100, 50};
  s.AddRelations(c, -1);
  ASSERT_EQ(s.out.relations.size(), 1u);
  EXPECT_DOUBLE_EQ(s.out.relations[0].support, 0.5);
  EXPECT_EQ(s.out.relations[0].symmetry, -1);
  // The same map, a little off (within same_map = 2 eps_feat = 0.12): merged, support raised,
  // and it becomes part of symmetry 4.
  SymmetryCandidate again = Candidate(scene->cloud().size(), 2, 0.1 + 0.3 * s.same_map);
  again.validated.instance_points = {100, 80};
  s.AddRelations(again, 4);
  ASSERT_EQ(s.out.relations.size(), 1u);
  EXPECT_DOUBLE_EQ(s.out.relations[0].support, 0.8);
  EXPECT_EQ(s.out.relations[0].symmetry, 4);
  EXPECT_DOUBLE_EQ(s.out.relations[0].transform.translation().x(), 0.1);  // the first map stays
  // Without raise_support the support stays; a later symmetry does not take the relation over.
  again.validated.instance_points = {100, 100};
  s.AddRelations(again, 5, /*raise_support=*/false);
  ASSERT_EQ(s.out.relations.size(), 1u);
  EXPECT_DOUBLE_EQ(s.out.relations[0].support, 0.8);
  EXPECT_EQ(s.out.relations[0].symmetry, 4);
  // Another map, and a reflection at the same place: relations of their own.
  s.AddRelations(Candidate(scene->cloud().size(), 2, 1.0), -1);
  SymmetryCandidate mirror = Candidate(scene->cloud().size(), 2);
  mirror.validated.instances[1] = RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0.05);
  s.AddRelations(mirror, -1);
  ASSERT_EQ(s.out.relations.size(), 3u);
  EXPECT_TRUE(s.out.relations[2].transform.is_reflection());
  // An instance 0 without points gives no relation.
  SymmetryCandidate empty = Candidate(scene->cloud().size(), 2, 2.0);
  empty.validated.instance_points = {0, 10};
  s.AddRelations(empty, -1);
  EXPECT_EQ(s.out.relations.size(), 3u);
}

TEST(DetectionStateTest, IsGlobalMeansTwoInstancesOverMaxGlobalFraction) {
  auto scene = PlaneScene();
  ASSERT_NE(scene, nullptr);
  const DetectionState& s = scene->state();
  const std::size_t n = scene->cloud().size();
  ValidatedSymmetry v;
  v.instances.resize(2);
  v.instance_points = {n / 4 + 1, n / 4 + 1};  // just over half the scan
  EXPECT_TRUE(s.IsGlobal(v));
  v.instance_points = {n / 4, n / 4 - 1};
  EXPECT_FALSE(s.IsGlobal(v));
  v.instances.resize(3);
  v.instance_points = {n / 3, n / 3, n / 3};
  EXPECT_FALSE(s.IsGlobal(v));  // three instances are a pattern, not a global symmetry
}

TEST(DetectionStateTest, RecordCollectsTheLatticeStepsAndInstanceMaps) {
  SymmetryDetectionOptions o;
  o.early_completion = false;
  auto scene = PlaneScene(o);
  ASSERT_NE(scene, nullptr);
  DetectionState& s = scene->state();
  EXPECT_TRUE(s.TopSteps().empty());
  ASSERT_TRUE(s.Record(Candidate(scene->cloud().size(), 3), {}, 0, SymmetrySource::kOuterLoop).ok());
  ASSERT_EQ(s.out.symmetries.size(), 1u);
  ASSERT_FALSE(s.lattice.empty());
  int counted = 0;
  for (const auto& [step, n] : s.lattice) {
    EXPECT_TRUE(IsTranslation(step));
    EXPECT_NEAR(std::abs(step.translation().x()), 0.1, 1e-9);
    counted += n;
  }
  EXPECT_EQ(counted, 3);  // each instance's step to its nearest
  const std::vector<RigidTransform> top = s.TopSteps();
  ASSERT_FALSE(top.empty());
  EXPECT_NEAR(std::abs(top[0].translation().x()), 0.1, 1e-9);
  EXPECT_FALSE(s.instance_relations.empty());
  EXPECT_FALSE(s.CompletionMapsNow().empty());
}

}  // namespace
}  // namespace symscan
