// The line fragmentation probe decides on a fifth of a noisy facade what the thesis settings'
// extraction over the whole scan would: the lines come out in pieces. The pipeline then skips
// that extraction and gets the same lines.
#include "engine/pipeline/line_fragmentation_probe.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "engine/pipeline/features_pipeline.h"
#include "tests/support/facade_scene.h"

namespace symscan {
namespace {

bool HasStage(const FeaturesResult& r, const std::string& stage) {
  return std::any_of(r.timings.begin(), r.timings.end(), [&](const StageTiming& t) { return t.stage == stage; });
}

StatusOr<FeaturesResult> Features(const PointCloud& cloud, double probe_fraction, double above_noise_res = 0.3) {
  ScanData in;
  in.cloud = cloud;
  FeaturesOptions o;
  o.noisy.probe_fraction = probe_fraction;
  o.noisy.above_noise_res = above_noise_res;
  return RunFeatures(std::move(in), o);
}

TEST(LineFragmentationProbeTest, TheNoisyFacadesLinesAreSeenInPiecesAndExtractedOnce) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene(
      {.points = 400'000, .floors = 3, .windows_per_floor = 3, .trees = 0, .stations = 3, .noise = 0.006, .seed = 3});
  auto probed = Features(scene.cloud, 0.2);
  auto full = Features(scene.cloud, 1.0);
  ASSERT_TRUE(probed.ok()) << probed.status().ToString();
  ASSERT_TRUE(full.ok()) << full.status().ToString();
  std::printf("probe: %zu of %zu points, %zu line samples in %zu clusters; whole-scan extraction with the same settings: "
              "%s\n", probed->line_probe.probed_points, scene.cloud.size(), probed->line_probe.samples,
              probed->line_probe.clusters, HasStage(*full, "line_features") ? "ran" : "skipped");
  EXPECT_TRUE(probed->line_probed);
  EXPECT_LT(probed->line_probe.samples, 2 * probed->line_probe.clusters);
  EXPECT_LT(probed->line_probe.probed_points, scene.cloud.size() / 3);
  // Both end on the noisy-scan settings with the same lines; only the probed run skipped the
  // whole-scan extraction with the defaults.
  EXPECT_TRUE(probed->noise_adapted);
  EXPECT_TRUE(full->noise_adapted);
  EXPECT_FALSE(HasStage(*probed, "line_features"));
  EXPECT_TRUE(HasStage(*full, "line_features"));
  EXPECT_TRUE(HasStage(*probed, "line_probe"));
  EXPECT_FALSE(HasStage(*full, "line_probe"));
  EXPECT_EQ(probed->lines.size(), full->lines.size());
  EXPECT_EQ(probed->bases.size(), full->bases.size());
}

TEST(LineFragmentationProbeTest, ACleanFacadesLinesHoldTogether) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene(
      {.points = 400'000, .floors = 3, .windows_per_floor = 3, .trees = 0, .stations = 3, .seed = 3});
  // The probe runs on any scan whose noise is above this (a clean one's included).
  auto r = Features(scene.cloud, 0.2, 1e-6);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::printf("clean facade probe: %zu line samples in %zu clusters\n", r->line_probe.samples, r->line_probe.clusters);
  EXPECT_TRUE(r->line_probed);
  EXPECT_GE(r->line_probe.samples, 2 * r->line_probe.clusters);
  EXPECT_FALSE(r->noise_adapted);
  EXPECT_TRUE(HasStage(*r, "line_features"));
}

TEST(LineFragmentationProbeTest, BadOptionsAndInputsAreClear) {
  LineProbeOptions o{.smoothing_sigma = 0.03};
  o.lines.epsilon_feat = 0.07;
  EXPECT_TRUE(o.Validate().ok());
  for (auto bad : {LineProbeOptions{.block_feat = 2}, LineProbeOptions{.fraction = 0}, LineProbeOptions{.fraction = 1.5},
                   LineProbeOptions{.smoothing_neighbors = 2}}) {
    bad.smoothing_sigma = bad.smoothing_sigma > 0 ? bad.smoothing_sigma : 0.03;
    bad.lines.epsilon_feat = 0.07;
    EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  }
  LineProbeOptions no_sigma = o;
  no_sigma.smoothing_sigma = 0;
  EXPECT_EQ(no_sigma.Validate().code(), StatusCode::kInvalidArgument);
  PointCloud cloud;
  cloud.positions = {Eigen::Vector3f(0, 0, 0)};
  EXPECT_EQ(ProbeLineFragmentation(cloud, o).status().code(), StatusCode::kFailedPrecondition);  // no normals
  FeaturesOptions fo;
  fo.noisy.probe_fraction = 0;
  EXPECT_EQ(fo.Validate().code(), StatusCode::kInvalidArgument);
  fo = {};
  fo.noisy.probe_block_feat = 1;
  EXPECT_EQ(fo.Validate().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
