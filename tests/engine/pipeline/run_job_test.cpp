#include "engine/pipeline/run_job.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>

#include "engine/io/ply_writer.h"
#include "tests/support/json_schema.h"
#include "tests/support/synthetic_shapes.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

using nlohmann::ordered_json;

bool Contains(const Status& s, const std::string& part) { return s.message().find(part) != std::string::npos; }

ordered_json Read(const std::string& path) { return ordered_json::parse(testing::ReadFile(path)); }

// A small box scan with one NaN record, without normals, written as binary PLY.
std::string WriteBoxScan(const testing::TempDir& dir) {
  PointCloud c = testing::SampleBox({0.3, 0.25, 0.2}, {.spacing = 0.01, .seed = 2});
  c.normals.clear();
  c.positions.insert(c.positions.begin() + 5, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  const std::string path = dir.File("box.ply");
  EXPECT_TRUE(WritePly(path, c).ok());
  return path;
}

TEST(RunJobTest, TheSpecValidatesTheOptionsItsKindUses) {
  EXPECT_TRUE(JobSpec{}.Validate().ok());
  JobSpec read;
  read.read.max_points = 0;
  EXPECT_EQ(read.Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(read.Validate(), "max_points")) << read.Validate().message();
  // Symmetry settings matter to a detect job only.
  JobSpec detect;
  detect.detect.symmetry.max_outer = 0;
  EXPECT_EQ(detect.Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(detect.Validate(), "max_outer")) << detect.Validate().message();
  JobSpec features = detect;
  features.kind = JobKind::kFeatures;
  EXPECT_TRUE(features.Validate().ok()) << features.Validate().ToString();
  features.detect.features.epsilon_res = -1.0;
  EXPECT_EQ(features.Validate().code(), StatusCode::kInvalidArgument);
}

TEST(RunJobTest, ABadSpecIsRefusedBeforeTheFileIsOpened) {
  testing::TempDir dir;
  JobSpec spec;
  spec.detect.symmetry.max_outer = 0;
  const auto r = RunJob(dir.File("does_not_exist.ply"), spec, dir.File("out"));
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);  // not NOT_FOUND
  EXPECT_FALSE(std::filesystem::exists(dir.File("out")));
}

TEST(RunJobTest, ErrorsNameTheInputAsItsOwnerKnowsIt) {
  testing::TempDir dir;
  const std::string path = dir.File("upload-7f3a.bin.ply");
  const auto plain = RunJob(path, {}, dir.File("out"));
  EXPECT_EQ(plain.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(plain.status().message(), "ReadScan: no such file: " + path);
  JobSpec named;
  named.input_name = "facade.ply";
  const auto r = RunJob(path, named, dir.File("out"));
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(r.status().message(), "ReadScan: no such file: facade.ply");
}

TEST(RunJobTest, AScanWithoutUsablePointsIsRefused) {
  testing::TempDir dir;
  std::string xyz;
  for (int i = 0; i < 20; ++i) xyz += "nan nan nan\n";
  testing::WriteFile(dir.File("nan.xyz"), xyz);
  JobSpec named;
  named.input_name = "scan.xyz";
  const auto nan = RunJob(dir.File("nan.xyz"), named, dir.File("out"));
  EXPECT_EQ(nan.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(nan.status().message(), "scan.xyz contains no usable points (20 declared, 20 non-finite)");
  ASSERT_TRUE(WritePly(dir.File("empty.ply"), PointCloud{}).ok());
  const auto empty = RunJob(dir.File("empty.ply"), {}, dir.File("out"));
  EXPECT_EQ(empty.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(empty.status().message(), dir.File("empty.ply") + " contains no usable points (0 declared, 0 non-finite)");
  EXPECT_FALSE(std::filesystem::exists(dir.File("out")));
}

TEST(RunJobTest, TooFewPointsAreTheFeaturesPipelinesError) {
  testing::TempDir dir;
  PointCloud c;
  for (int i = 0; i < 10; ++i) c.positions.emplace_back(0.1f * i, 0, 0);
  ASSERT_TRUE(WritePly(dir.File("ten.ply"), c).ok());
  JobSpec features;
  features.kind = JobKind::kFeatures;
  const auto r = RunJob(dir.File("ten.ply"), features, dir.File("out"));
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(Contains(r.status(), "at least 50")) << r.status().message();
}

TEST(RunJobTest, AStoppedJobEndsAfterTheReadWithoutOutput) {
  testing::TempDir dir;
  const std::string path = WriteBoxScan(dir);
  std::vector<std::string> stages;
  Progress progress([&](const std::string& stage, int) {
    if (stages.empty() || stages.back() != stage) stages.push_back(stage);
  });
  progress.RequestStop();
  const auto r = RunJob(path, {}, dir.File("out"), progress);
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(r.status().message(), "RunJob: stopped");
  EXPECT_EQ(stages, (std::vector<std::string>{"read"}));
  EXPECT_FALSE(std::filesystem::exists(dir.File("out")));
}

TEST(RunJobTest, AFeaturesJobWritesTheFeatureFiles) {
  testing::TempDir dir;
  const std::string path = WriteBoxScan(dir);
  JobSpec spec;
  spec.kind = JobKind::kFeatures;
  spec.input_name = "box.ply";
  spec.output_frame = OutputFrame::kLocal;
  auto r = RunJob(path, spec, dir.File("out"));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->kind, JobKind::kFeatures);
  ASSERT_TRUE(r->features.has_value());
  EXPECT_FALSE(r->detect.has_value());
  EXPECT_EQ(r->info.input_path, "box.ply");
  EXPECT_EQ(r->info.format, "ply/binary_little_endian");
  EXPECT_EQ(r->info.dropped_non_finite, 1u);
  EXPECT_EQ(r->info.input_points, r->features->cloud.size());
  EXPECT_EQ(r->info.frame, OutputFrame::kLocal);
  EXPECT_GE(r->info.read_seconds, 0.0);
  EXPECT_FALSE(r->features->lines.empty());
  for (const char* f : {"lines.ply", "bases.json", "stats.json"}) EXPECT_TRUE(std::filesystem::exists(dir.File("out/") + f)) << f;
  EXPECT_FALSE(std::filesystem::exists(dir.File("out/result.json")));
  const ordered_json stats = Read(dir.File("out/stats.json"));
  EXPECT_EQ(stats.at("input").at("path"), "box.ply");
  EXPECT_EQ(stats.at("input").at("dropped_non_finite"), 1);
  EXPECT_EQ(stats.at("line_samples"), r->features->lines.size());
  EXPECT_EQ(stats.at("bases"), r->features->bases.size());
}

TEST(RunJobTest, ADetectJobWritesAResultThatMatchesTheSchema) {
  testing::TempDir dir;
  PointCloud sphere = testing::SampleSphere(0.3, {.spacing = 0.01, .seed = 3});
  sphere.normals.clear();
  ASSERT_TRUE(WritePly(dir.File("sphere.ply"), sphere).ok());
  JobSpec spec;
  spec.input_name = "ball.ply";
  std::vector<std::string> stages;
  Progress progress([&](const std::string& stage, int) {
    if (stages.empty() || stages.back() != stage) stages.push_back(stage);
  });
  auto r = RunJob(dir.File("sphere.ply"), spec, dir.File("out"), progress);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->kind, JobKind::kDetect);
  ASSERT_TRUE(r->detect.has_value());
  EXPECT_FALSE(r->features.has_value());
  ASSERT_FALSE(stages.empty());
  EXPECT_EQ(stages.front(), "read");
  EXPECT_NE(std::find(stages.begin(), stages.end(), "symmetry_detection"), stages.end());
  EXPECT_TRUE(testing::MatchesResultSchema(dir.File("out/result.json")));
  const ordered_json result = Read(dir.File("out/result.json"));
  EXPECT_EQ(result.at("input").at("path"), "ball.ply");
  EXPECT_EQ(result.at("output_frame"), "input");
  EXPECT_TRUE(result.at("symmetries").empty());
  EXPECT_TRUE(result.at("nothing_found").is_string());
  EXPECT_FALSE(std::filesystem::exists(dir.File("out/stats.json")));
}

}  // namespace
}  // namespace symscan
