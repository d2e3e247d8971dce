#include "engine/pipeline/detect_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "tests/support/glyph_plate.h"
#include "tests/support/synthetic_shapes.h"

namespace symscan {
namespace {

bool Contains(const Status& s, const std::string& part) { return s.message().find(part) != std::string::npos; }

ScanData Box(std::uint64_t seed = 2) {
  ScanData in;
  in.cloud = testing::SampleBox({0.4, 0.3, 0.2}, {.spacing = 0.01, .seed = seed});
  in.cloud.normals.clear();
  return in;
}

std::vector<std::string> Names(const std::vector<StageTiming>& timings) {
  std::vector<std::string> out;
  for (const auto& t : timings) out.push_back(t.stage);
  return out;
}

TEST(DetectPipelineTest, BadOptionsAreRefusedBeforeAnyWork) {
  DetectOptions o;
  o.symmetry.max_outer = 0;
  const auto r = RunDetect(ScanData{}, o);  // no points either: the options are checked first
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(r.status(), "max_outer")) << r.status().message();
}

TEST(DetectPipelineTest, TooFewPointsAreRefusedByTheFeatures) {
  ScanData few;
  few.cloud.positions.assign(10, Eigen::Vector3f::Zero());
  const auto r = RunDetect(std::move(few), {});
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(Contains(r.status(), "RunFeatures")) << r.status().message();
}

TEST(DetectPipelineTest, OptionalStagesRunWhenAskedAndReportTheirTimes) {
  DetectOptions all;
  all.reconstruct = true;
  std::vector<std::string> stages;
  Progress progress([&](const std::string& stage, int) {
    if (stages.empty() || stages.back() != stage) stages.push_back(stage);
  });
  auto r = RunDetect(Box(), all, progress);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Names(r->timings), (std::vector<std::string>{"symmetry_detection", "global_reflections", "reconstruction"}));
  for (const auto& t : r->timings) EXPECT_GE(t.seconds, 0.0) << t.stage;
  ASSERT_TRUE(r->reconstructed.has_value());
  EXPECT_GT(r->peak_memory_mb, 0.0);
  EXPECT_FALSE(r->features.lines.empty());
  EXPECT_EQ(r->detection.point_symmetry.size(), r->features.cloud.size());
  // The detection stages follow the features' in the order of their timings.
  const auto at = [&](const std::string& s) { return std::find(stages.begin(), stages.end(), s) - stages.begin(); };
  ASSERT_LT(at("bases"), static_cast<long>(stages.size()));
  EXPECT_LT(at("bases"), at("symmetry_detection"));
  EXPECT_LT(at("symmetry_detection"), at("global_reflections"));
  EXPECT_LT(at("global_reflections"), at("reconstruction"));
  EXPECT_EQ(stages.back(), "reconstruction");

  DetectOptions bare;
  bare.global_reflections.enabled = false;
  auto b = RunDetect(Box(), bare);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(Names(b->timings), (std::vector<std::string>{"symmetry_detection"}));
  EXPECT_FALSE(b->reconstructed.has_value());
  EXPECT_TRUE(b->global_reflections.planes.empty());
}

TEST(DetectPipelineTest, AStopDuringDetectionCancelsIt) {
  Progress* self = nullptr;
  Progress progress([&](const std::string& stage, int) {
    if (stage == "symmetry_detection") self->RequestStop();
  });
  self = &progress;
  const auto r = RunDetect(Box(), {}, progress);
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled) << r.status().ToString();
}

TEST(DetectPipelineTest, TheFeaturesSeedIsTheDetectionsSeed) {
  // --seed is one setting: the detection takes features.seed whatever symmetry.seed says.
  const PointCloud plate = testing::GenerateGlyphPlate({.copies_per_type = 2, .mirrored_per_type = 1, .holes = 0, .seed = 3}).cloud;
  DetectOptions a;
  a.global_reflections.enabled = false;
  a.symmetry.inner.min_match_score = 8;
  a.features.seed = 11;
  a.symmetry.seed = 1;
  DetectOptions b = a;
  b.symmetry.seed = 999;
  ScanData ia, ib;
  ia.cloud = ib.cloud = plate;
  auto ra = RunDetect(std::move(ia), a);
  auto rb = RunDetect(std::move(ib), b);
  ASSERT_TRUE(ra.ok() && rb.ok());
  ASSERT_FALSE(ra->detection.symmetries.empty());
  EXPECT_EQ(ra->detection.point_symmetry, rb->detection.point_symmetry);
  EXPECT_EQ(ra->detection.point_instance, rb->detection.point_instance);
  ASSERT_EQ(ra->detection.symmetries.size(), rb->detection.symmetries.size());
  for (std::size_t s = 0; s < ra->detection.symmetries.size(); ++s)
    EXPECT_EQ(ra->detection.symmetries[s].score, rb->detection.symmetries[s].score) << s;
}

}  // namespace
}  // namespace symscan
