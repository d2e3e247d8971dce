#include "engine/pipeline/features_output.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "engine/io/read_scan.h"
#include "engine/visualize/render_points.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

using nlohmann::ordered_json;

// A features result made by hand: three line samples, the first two in cluster 4 and the
// third beyond the graph, one base, and some counts.
FeaturesResult HandMade() {
  FeaturesResult r;
  r.cloud.origin = Eigen::Vector3d(300000.0, 5000000.0, 12.5);
  r.cloud.positions.assign(100, Eigen::Vector3f::Zero());
  for (int i = 0; i < 3; ++i) {
    LineSample s;
    s.position = Eigen::Vector3f(0.5f * i, -1.0f, 2.0f);
    s.tangent = Eigen::Vector3f(0, i == 2 ? 1.0f : 0.0f, i == 2 ? 0.0f : 1.0f);
    s.normal = Eigen::Vector3f(1, 0, 0);
    s.line_curvature = 0.25f * i;
    s.surface_curvature = -1.5f;
    s.strength = 0.9f;
    r.lines.push_back(s);
  }
  r.graph.cluster_of = {4, 4};
  r.graph.clusters.resize(5);
  r.graph.edges = {{0, 1}};
  Base b;
  b.cluster_a = 4;
  b.cluster_b = 2;
  b.sample_a = 1;
  b.sample_b = 2;
  b.corner = Eigen::Vector3f(1, 2, 3);
  b.frame << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // columns: axis 1 = (0,1,0), axis 2 = (-1,0,0), axis 3 = (0,0,1)
  b.descriptor = {.curvature_a = 0.5f, .curvature_b = 0, .surface_curvature = 0.25f, .angle = 1.5f, .both_straight = true};
  r.bases = {b};
  r.sampling = {.spacing = 0.01, .spacing_area_weighted = 0.011, .spacing_density = 0.012, .noise = 0.002};
  r.epsilon_res = {.value = 0.01, .estimated = true, .derivation = "max(spacing=0.01, noise=0.002) = spacing"};
  r.epsilon_feat = 0.05;
  r.normals_estimated = true;
  r.line_stats.seeds = 40;
  r.line_stats.merged = 7;
  r.timings = {{"kd_tree", 0.5}, {"normals", 1.25}};
  r.peak_memory_mb = 321;
  r.warnings = {"few bases"};
  return r;
}

FeaturesOutputInfo Info(OutputFrame frame) {
  return {.input_path = "scan.ply", .format = "ply/binary_little_endian", .input_points = 101, .dropped_non_finite = 1,
          .read_seconds = 0.25, .frame = frame};
}

ordered_json Read(const std::string& path) { return ordered_json::parse(testing::ReadFile(path)); }

const std::vector<float>& Column(const ScanData& s, const std::string& name) {
  for (const auto& [n, values] : s.extra_properties)
    if (n == name) return values;
  static const std::vector<float> none;
  ADD_FAILURE() << "no column " << name;
  return none;
}

TEST(FeaturesOutputTest, LinesPlyHoldsEverySampleWithItsColumns) {
  testing::TempDir dir;
  const FeaturesResult r = HandMade();
  ASSERT_TRUE(WriteFeaturesOutput(dir.File("out"), r, Info(OutputFrame::kLocal)).ok());
  ReadOptions ro;
  ro.keep_extra_properties = true;
  auto lines = ReadScan(dir.File("out/lines.ply"), ro);
  ASSERT_TRUE(lines.ok()) << lines.status().ToString();
  ASSERT_EQ(lines->cloud.size(), 3u);
  EXPECT_EQ(lines->cloud.origin, r.cloud.origin);  // local frame: float positions plus the origin comment
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(lines->cloud.positions[i], r.lines[i].position) << i;
    EXPECT_EQ(lines->cloud.normals[i], r.lines[i].normal) << i;
  }
  EXPECT_EQ(Column(*lines, "scalar_ty"), (std::vector<float>{0, 0, 1}));
  EXPECT_EQ(Column(*lines, "scalar_tz"), (std::vector<float>{1, 1, 0}));
  EXPECT_EQ(Column(*lines, "scalar_line_curvature"), (std::vector<float>{0, 0.25f, 0.5f}));
  EXPECT_EQ(Column(*lines, "scalar_surface_curvature"), (std::vector<float>{-1.5f, -1.5f, -1.5f}));
  EXPECT_EQ(Column(*lines, "scalar_strength"), (std::vector<float>{0.9f, 0.9f, 0.9f}));
  // A sample the graph does not cover is in no cluster (-1), and coloured grey.
  EXPECT_EQ(Column(*lines, "scalar_cluster"), (std::vector<float>{4, 4, -1}));
  EXPECT_EQ(Column(*lines, "quality"), (std::vector<float>{4, 4, -1}));
  EXPECT_EQ(lines->cloud.colors[0], LabelColor(4));
  EXPECT_EQ(lines->cloud.colors[2], LabelColor(-1));
}

TEST(FeaturesOutputTest, TheInputFrameWritesAbsolutePositions) {
  testing::TempDir dir;
  const FeaturesResult r = HandMade();
  ASSERT_TRUE(WriteFeaturesOutput(dir.File("out"), r, Info(OutputFrame::kInput)).ok());
  const std::string ply = testing::ReadFile(dir.File("out/lines.ply"));
  EXPECT_EQ(ply.find("comment origin"), std::string::npos);
  EXPECT_NE(ply.find("property double x"), std::string::npos);
  auto lines = ReadScan(dir.File("out/lines.ply"));
  ASSERT_TRUE(lines.ok()) << lines.status().ToString();
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Vector3d absolute = lines->cloud.origin + lines->cloud.positions[i].cast<double>();
    EXPECT_LT((absolute - (r.cloud.origin + r.lines[i].position.cast<double>())).norm(), 1e-6) << i;
  }
}

TEST(FeaturesOutputTest, BasesJsonListsCornerAxesColumnByColumnAndDescriptor) {
  testing::TempDir dir;
  ASSERT_TRUE(WriteFeaturesOutput(dir.File("out"), HandMade(), Info(OutputFrame::kInput)).ok());
  const ordered_json j = Read(dir.File("out/bases.json"));
  EXPECT_EQ(j.at("format"), "symscan.bases/1");
  EXPECT_EQ(j.at("origin"), ordered_json::array({300000.0, 5000000.0, 12.5}));
  ASSERT_EQ(j.at("bases").size(), 1u);
  const ordered_json& b = j.at("bases").at(0);
  EXPECT_EQ(b.at("id"), 0);
  EXPECT_EQ(b.at("cluster_a"), 4);
  EXPECT_EQ(b.at("cluster_b"), 2);
  EXPECT_EQ(b.at("sample_a"), 1);
  EXPECT_EQ(b.at("sample_b"), 2);
  EXPECT_EQ(b.at("corner"), ordered_json::array({1.0, 2.0, 3.0}));
  EXPECT_EQ(b.at("axes"), ordered_json::array({0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(b.at("curvature_a"), 0.5);
  EXPECT_EQ(b.at("surface_curvature"), 0.25);
  EXPECT_EQ(b.at("angle_rad"), 1.5);
  EXPECT_EQ(b.at("both_straight"), true);
}

TEST(FeaturesOutputTest, StatsJsonHasCountsAndTimingsThatAddUp) {
  testing::TempDir dir;
  ASSERT_TRUE(WriteFeaturesOutput(dir.File("out"), HandMade(), Info(OutputFrame::kInput)).ok());
  const ordered_json s = Read(dir.File("out/stats.json"));
  EXPECT_EQ(s.at("format"), "symscan.features_stats/1");
  EXPECT_EQ(s.at("input").at("path"), "scan.ply");
  EXPECT_EQ(s.at("input").at("format"), "ply/binary_little_endian");
  EXPECT_EQ(s.at("input").at("points"), 101);
  EXPECT_EQ(s.at("input").at("dropped_non_finite"), 1);
  EXPECT_EQ(s.at("input").at("from_mesh"), false);
  EXPECT_EQ(s.at("points"), 100);
  EXPECT_EQ(s.at("line_samples"), 3);
  EXPECT_EQ(s.at("line_clusters"), 5);
  EXPECT_EQ(s.at("graph_edges"), 1);
  EXPECT_EQ(s.at("bases"), 1);
  EXPECT_EQ(s.at("epsilon_res"), 0.01);
  EXPECT_EQ(s.at("epsilon_res_derivation"), "max(spacing=0.01, noise=0.002) = spacing");
  EXPECT_EQ(s.at("epsilon_feat"), 0.05);
  EXPECT_EQ(s.at("noise"), 0.002);
  EXPECT_EQ(s.at("spacing_density"), 0.012);
  EXPECT_EQ(s.at("line_extraction").at("method"), "mls");
  EXPECT_EQ(s.at("line_extraction").at("seeds"), 40);
  EXPECT_EQ(s.at("line_extraction").at("merged"), 7);
  EXPECT_FALSE(s.contains("line_probe"));  // no probe ran
  const ordered_json& t = s.at("timings_s");
  EXPECT_EQ(t.at("read"), 0.25);
  EXPECT_EQ(t.at("kd_tree"), 0.5);
  EXPECT_EQ(t.at("normals"), 1.25);
  EXPECT_EQ(t.at("total"), 2.0);
  EXPECT_EQ(s.at("peak_memory_mb"), 321.0);
  EXPECT_EQ(s.at("warnings"), ordered_json::array({"few bases"}));
}

TEST(FeaturesOutputTest, MeshLinesAndTheProbeAreReportedWhenTheyRan) {
  FeaturesResult r = HandMade();
  r.from_mesh = true;
  r.mesh_line_stats.runs = 12;
  r.mesh_line_stats.crease_edges = 30;
  r.line_probe = {.probed_points = 5000, .samples = 80, .clusters = 9};
  r.line_probed = true;
  const Json j = FeaturesStatsJson(r, Info(OutputFrame::kInput));
  EXPECT_EQ(j.at("input").at("from_mesh"), true);
  EXPECT_EQ(j.at("line_extraction").at("method"), "exact_mesh");
  EXPECT_EQ(j.at("line_extraction").at("runs"), 12);
  EXPECT_EQ(j.at("line_extraction").at("crease_edges"), 30);
  EXPECT_FALSE(j.at("line_extraction").contains("seeds"));
  EXPECT_EQ(j.at("line_probe"), (ordered_json{{"probed_points", 5000}, {"samples", 80}, {"clusters", 9}, {"decided", true}}));
  EXPECT_EQ(LineProbeJson(r), j.at("line_probe"));
  // A mesh whose exact extraction found no runs fell back to MLS lines.
  r.mesh_line_stats.runs = 0;
  EXPECT_EQ(FeaturesStatsJson(r, Info(OutputFrame::kInput)).at("line_extraction").at("method"), "mls");
}

TEST(FeaturesOutputTest, NoLinesStillGiveThreeValidFiles) {
  testing::TempDir dir;
  FeaturesResult r;
  r.cloud.positions.assign(60, Eigen::Vector3f::Zero());
  const std::string out = dir.File("a/b/c");  // created with its parents
  ASSERT_TRUE(WriteFeaturesOutput(out, r, Info(OutputFrame::kInput)).ok());
  auto lines = ReadScan(out + "/lines.ply");
  ASSERT_TRUE(lines.ok()) << lines.status().ToString();
  EXPECT_TRUE(lines->cloud.empty());
  EXPECT_TRUE(Read(out + "/bases.json").at("bases").empty());
  EXPECT_EQ(Read(out + "/stats.json").at("line_samples"), 0);
  for (const char* f : {"lines.ply", "bases.json", "stats.json"}) EXPECT_FALSE(std::filesystem::exists(out + "/" + f + ".tmp")) << f;
}

TEST(FeaturesOutputTest, ADirectoryThatCannotBeCreatedIsNamed) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("file"), "x");
  const std::string out = dir.File("file/out");
  const Status s = WriteFeaturesOutput(out, HandMade(), Info(OutputFrame::kInput));
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("WriteFeaturesOutput: cannot create directory " + out), std::string::npos) << s.message();
}

}  // namespace
}  // namespace symscan
