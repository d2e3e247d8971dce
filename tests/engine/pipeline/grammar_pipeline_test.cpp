#include "engine/pipeline/grammar_pipeline.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/window_wall.h"

namespace symscan {
namespace {

ScanData MeshInput(const TriangleMesh& mesh) {
  ScanData scan;
  scan.mesh = mesh;
  scan.cloud.positions = mesh.vertices;
  scan.format = "obj";
  return scan;
}

GrammarJobOptions Options() {
  GrammarJobOptions o;
  o.detect.features.threads = 2;
  return o;
}

TEST(GrammarPipelineTest, AWallOfFramedWindowsGivesItsBayGrid) {
  const testing::WindowWallSpec spec;
  auto run = RunGrammar(MeshInput(testing::BoxWall(spec)), Options());
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  EXPECT_GE(run->detected_symmetries, 1u);
  EXPECT_GT(run->candidates, 0u);
  EXPECT_NEAR(run->r, 0.016 * spec.count * spec.bay, 1e-6);
  EXPECT_NEAR(run->epsilon_s, run->r / 4, 1e-12);
  ASSERT_TRUE(run->geometry.has_value());
  EXPECT_EQ(run->voxels.voxels, run->geometry->size());
  // A 1-grid of all five windows under the bay translation (either direction).
  bool bay_grid = false;
  for (const GrammarGrid& grid : run->grammar.grids) {
    const RigidTransform& t = run->grammar.transformations[grid.generators[0]];
    if (!t.is_reflection() && t.RotationAngleTo(RigidTransform()) < 1e-3 &&
        std::fabs(std::fabs(t.translation().x()) - spec.bay) < 1e-3 && grid.counts[0] == spec.count)
      bay_grid = true;
  }
  EXPECT_TRUE(bay_grid);
  EXPECT_TRUE(run->grammar.empty_reason.empty());
  ASSERT_EQ(run->timings.size(), 3u);
  EXPECT_GT(run->peak_memory_mb, 0);
}

TEST(GrammarPipelineTest, CandidatesAreTheMapsBetweenInstancesThenTheRelations) {
  SymmetryDetection d;
  DetectedSymmetry s;
  s.instances = {RigidTransform(), RigidTransform::Translation(Eigen::Vector3d(1, 0, 0)),
                 RigidTransform::Translation(Eigen::Vector3d(2, 0, 0))};
  d.symmetries.push_back(s);
  d.relations.push_back({RigidTransform::Translation(Eigen::Vector3d(0, 5, 0)), 0.5, -1});
  const auto all = CandidateTransformations(d, 100);
  ASSERT_EQ(all.size(), 7u);  // 3 x 2 ordered pairs, then the relation
  EXPECT_TRUE(all[0].translation().isApprox(Eigen::Vector3d(1, 0, 0)));   // T_1 T_0^-1
  EXPECT_TRUE(all[2].translation().isApprox(Eigen::Vector3d(-1, 0, 0)));  // T_0 T_1^-1
  EXPECT_TRUE(all[6].translation().isApprox(Eigen::Vector3d(0, 5, 0)));
  EXPECT_EQ(CandidateTransformations(d, 3).size(), 3u);
}

TEST(GrammarPipelineTest, APointCloudAndBadOptionsAreRefused) {
  ScanData cloud;
  cloud.format = "xyz";
  cloud.cloud.positions.assign(100, Eigen::Vector3f::Zero());
  auto refused = RunGrammar(cloud, Options());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("point cloud"), std::string::npos);
  GrammarJobOptions bad = Options();
  bad.r = -1;
  EXPECT_EQ(RunGrammar(MeshInput(testing::BoxWall({.count = 2})), bad).status().code(), StatusCode::kInvalidArgument);
  bad = Options();
  bad.voxels_per_r = 0.5;
  auto status = bad.Validate();
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("voxels_per_r"), std::string::npos);
  bad = Options();
  bad.grammar.rule_trials = 0;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
