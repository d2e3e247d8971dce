// The local commands of the `symscan` CLI end to end (client/cli/local_commands.cpp): the
// files `features` and `detect` write, the stats.json and result.json contracts, labels
// carried back into LAS, `info`, and the exit codes for bad parameters and bad files.
#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>

#include "engine/io/mesh_ply_writer.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "engine/visualize/render_points.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/json_schema.h"
#include "tests/support/las_builder.h"
#include "tests/support/synthetic_shapes.h"
#include "tests/support/test_files.h"
#include "tests/support/window_wall.h"

namespace symscan {
namespace {

class FeaturesCliTest : public ::testing::Test {
 protected:
  int Run(const std::string& args) {
    const std::string cmd = std::string(SYMSCAN_CLI_PATH) + " " + args + " > " + dir_.File("stdout") + " 2> " + dir_.File("stderr");
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
  testing::TempDir dir_;
};

TEST_F(FeaturesCliTest, WritesLinesBasesAndStats) {
  PointCloud box = testing::SampleBox({0.6, 0.5, 0.4}, {.spacing = 0.01});
  box.normals.clear();
  box.origin = Eigen::Vector3d(412345.0, 5678901.0, 250.0);
  ASSERT_TRUE(WritePly(dir_.File("box.ply"), box).ok());
  ASSERT_EQ(Run("features " + dir_.File("box.ply") + " --out " + dir_.File("out") + " --threads 2 --seed 3"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  for (const char* f : {"lines.ply", "bases.json", "stats.json"}) EXPECT_TRUE(std::filesystem::exists(dir_.File(std::string("out/") + f))) << f;
  const std::string stats = testing::ReadFile(dir_.File("out/stats.json"));
  EXPECT_EQ(nlohmann::json::parse(stats).at("origin"), nlohmann::json::array({412345, 5678901, 250})) << stats;
  for (const char* key : {"\"spacing\"", "\"noise\"", "\"epsilon_res\"", "\"epsilon_res_derivation\"", "\"line_samples\"",
                          "\"bases\"", "\"timings_s\"", "\"peak_memory_mb\"", "\"normals\"", "\"warnings\": []"}) {
    EXPECT_NE(stats.find(key), std::string::npos) << key;
  }
  const std::string lines = testing::ReadFile(dir_.File("out/lines.ply"));
  for (const char* prop : {"property float scalar_tx", "property float scalar_line_curvature", "property float scalar_surface_curvature",
                           "property int scalar_cluster", "property float quality", "property uchar red"})
    EXPECT_NE(lines.find(prop), std::string::npos) << prop;
  EXPECT_EQ(Run("info " + dir_.File("box.ply")), 0);
  EXPECT_NE(testing::ReadFile(dir_.File("stdout")).find("points:          14800"), std::string::npos);
}

TEST_F(FeaturesCliTest, KeypointsOfABoxAreItsCornersAndAPlaneSaysWhyItHasNone) {
  PointCloud box = testing::SampleBox({0.6, 0.5, 0.4}, {.spacing = 0.01});
  box.normals.clear();
  box.origin = Eigen::Vector3d(412345.0, 5678901.0, 250.0);
  ASSERT_TRUE(WritePly(dir_.File("box.ply"), box).ok());
  ASSERT_EQ(Run("keypoints " + dir_.File("box.ply") + " --out " + dir_.File("kp") + " --threads 2 --quiet"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  auto kp = ReadScan(dir_.File("kp/keypoints.ply"));
  ASSERT_TRUE(kp.ok()) << kp.status().ToString();
  EXPECT_EQ(kp->cloud.origin, box.origin);
  ASSERT_FALSE(kp->cloud.empty());
  EXPECT_TRUE(kp->cloud.has_normals());
  for (const auto& p : kp->cloud.positions) {
    // Near a corner of [0, 0.6] x [0, 0.5] x [0, 0.4].
    const Eigen::Vector3f c(p.x() < 0.3f ? 0.f : 0.6f, p.y() < 0.25f ? 0.f : 0.5f, p.z() < 0.2f ? 0.f : 0.4f);
    EXPECT_LT((p - c).norm(), 0.2f) << p.transpose();
  }
  const std::string header = testing::ReadFile(dir_.File("kp/keypoints.ply")).substr(0, 400);
  for (const char* prop : {"property float scale", "property float response", "property float nx"})
    EXPECT_NE(header.find(prop), std::string::npos) << prop;
  const auto j = nlohmann::json::parse(testing::ReadFile(dir_.File("kp/keypoints.json")));
  EXPECT_EQ(j.at("format"), "symscan.keypoints/1");
  EXPECT_EQ(j.at("keypoints").get<std::size_t>(), kp->cloud.size());
  EXPECT_EQ(j.at("why_none"), "");
  ASSERT_TRUE(WritePly(dir_.File("plane.ply"), testing::SamplePlane(1, 1, {.spacing = 0.01})).ok());
  ASSERT_EQ(Run("keypoints " + dir_.File("plane.ply") + " --out " + dir_.File("kp-plane") + " --quiet"), 0);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("no keypoints: the surface is slippable everywhere"), std::string::npos)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_EQ(Run("keypoints " + dir_.File("missing.ply") + " --out " + dir_.File("kp2")), 3);
  EXPECT_EQ(Run("keypoints " + dir_.File("box.ply") + " --out " + dir_.File("kp3") + " --scales 0"), 2);
}

TEST_F(FeaturesCliTest, ExitCodesForBadParametersAndBadFiles) {
  EXPECT_EQ(Run("features"), 2);
  EXPECT_EQ(Run("features x.ply --out " + dir_.File("o") + " --epsilon-res -1"), 2);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("epsilon_res"), std::string::npos);
  EXPECT_EQ(Run("features x.ply --out " + dir_.File("o") + " --threads lots"), 2);
  EXPECT_EQ(Run("features " + dir_.File("missing.ply") + " --out " + dir_.File("o")), 3);
  testing::WriteFile(dir_.File("trunc.ply"), "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\nabc");
  EXPECT_EQ(Run("features " + dir_.File("trunc.ply") + " --out " + dir_.File("o")), 3);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("DATA_LOSS"), std::string::npos);
  std::string nan;
  for (int i = 0; i < 100; ++i) nan += "nan 0 0\n";
  testing::WriteFile(dir_.File("nan.xyz"), nan);
  EXPECT_EQ(Run("features " + dir_.File("nan.xyz") + " --out " + dir_.File("o")), 3);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("no usable points"), std::string::npos);
  EXPECT_EQ(Run("features " + dir_.File("nan.xyz") + " --out " + dir_.File("o") + " --non-finite reject"), 3);
  EXPECT_EQ(Run("bogus"), 2);
}

// A LAS input's labels round-trip: --labels-las writes a LAS 1.4 copy whose Extra Bytes hold
// the same symmetry and instance labels as labels.ply, record by record.
TEST_F(FeaturesCliTest, LabelsGoBackIntoLas) {
  const auto plate = testing::GenerateGlyphPlate({.copies_per_type = 2, .mirrored_per_type = 1, .holes = 0, .seed = 3});
  std::vector<Eigen::Vector3i> xyz;
  for (const auto& p : plate.cloud.positions) xyz.push_back((p.cast<double>() * 10000).array().round().cast<int>().matrix());
  std::string source = testing::MakeLas(2, 1, 28, xyz, {1e-4, 1e-4, 1e-4}, {600000, 5200000, 50});
  for (std::size_t i = 0; i < xyz.size(); ++i) source[227 + 28 * i + 15] = static_cast<char>(i % 7);  // classes 0-6
  testing::WriteFile(dir_.File("plate.las"), source);
  ASSERT_EQ(Run("detect " + dir_.File("plate.las") + " --out " + dir_.File("det") + " --seed 4 --min-match-score 8 --labels-las " +
                dir_.File("labels.las")),
            0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.File("det/result.json")));
  ReadOptions ro;
  ro.keep_extra_properties = true;
  auto labels = ReadScan(dir_.File("det/labels.ply"), ro);
  ASSERT_TRUE(labels.ok()) << labels.status().ToString();
  const std::string las = testing::ReadFile(dir_.File("labels.las"));
  ASSERT_GT(las.size(), 375u);
  std::uint32_t offset = 0;
  std::uint16_t record = 0;
  std::memcpy(&offset, las.data() + 96, 4);
  std::memcpy(&record, las.data() + 105, 2);
  ASSERT_EQ(record, 28 + 8);
  ASSERT_EQ(las.size(), offset + xyz.size() * record);
  std::size_t labelled = 0;
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    std::int32_t sym = 0, inst = 0;
    std::memcpy(&sym, las.data() + offset + i * record + 28, 4);
    std::memcpy(&inst, las.data() + offset + i * record + 32, 4);
    ASSERT_EQ(static_cast<float>(sym), labels->extra_properties[0].second[i]) << i;
    ASSERT_EQ(static_cast<float>(inst), labels->extra_properties[1].second[i]) << i;
    labelled += sym >= 0 ? 1 : 0;
  }
  EXPECT_GT(labelled, xyz.size() / 10);
  // labels.ply carries the input's classification.
  const auto cls = std::find_if(labels->extra_properties.begin(), labels->extra_properties.end(),
                                [](const auto& p) { return p.first == "scalar_classification"; });
  ASSERT_NE(cls, labels->extra_properties.end());
  for (std::size_t i = 0; i < xyz.size(); i += 97) EXPECT_EQ(cls->second[i], static_cast<float>(i % 7)) << i;
  auto back = ReadScan(dir_.File("labels.las"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->cloud.size(), xyz.size());
  EXPECT_EQ(back->format, "las/1.4/fmt1");
  EXPECT_EQ(Run("detect " + dir_.File("det/labels.ply") + " --out " + dir_.File("x") + " --labels-las " + dir_.File("y.las")), 2);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("needs a LAS input"), std::string::npos);
}

TEST_F(FeaturesCliTest, DetectWritesTheOutputContract) {
  const auto plate = testing::GenerateGlyphPlate({.copies_per_type = 2, .mirrored_per_type = 1, .holes = 0, .seed = 3});
  PointCloud c = plate.cloud;
  c.origin = Eigen::Vector3d(300000.0, 5000000.0, 10.0);
  ASSERT_TRUE(WritePly(dir_.File("plate.ply"), c).ok());
  ASSERT_EQ(Run("detect " + dir_.File("plate.ply") + " --out " + dir_.File("det") + " --seed 4 --min-match-score 8 --reconstruct"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.File("det/result.json")));
  const std::string json = testing::ReadFile(dir_.File("det/result.json"));
  for (const char* key : {"\"format\": \"symscan.result/1\"", "\"epsilon_res\"",
                          "\"epsilon_res_estimated\": true", "\"symmetries\"", "\"urshape_file\": \"urshape_0.ply\"",
                          "\"transform\": [", "\"reflection\"", "\"relations\"", "\"timings_s\"", "\"peak_memory_mb\"",
                          "\"warnings\": []", "\"found_by\": \"", "\"candidates_keep_disjoint\": true"})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  const nlohmann::json result = nlohmann::json::parse(json);
  EXPECT_EQ(result.at("input").at("origin"), nlohmann::json::array({300000, 5000000, 10}));
  EXPECT_TRUE(std::filesystem::exists(dir_.File("det/urshape_0.ply")));
  EXPECT_TRUE(std::filesystem::exists(dir_.File("det/reconstructed.ply")));
  // labels.ply: one vertex per input point, in input order, with the two label columns.
  ReadOptions ro;
  ro.keep_extra_properties = true;
  auto labels = ReadScan(dir_.File("det/labels.ply"), ro);
  ASSERT_TRUE(labels.ok()) << labels.status().ToString();
  ASSERT_EQ(labels->cloud.size(), c.size());
  // The input frame: absolute double positions, no origin comment, so viewers overlay the input.
  const std::string header = testing::ReadFile(dir_.File("det/labels.ply")).substr(0, 400);
  EXPECT_NE(header.find("property double x"), std::string::npos);
  EXPECT_EQ(header.find("comment origin"), std::string::npos);
  for (std::size_t i = 0; i < c.size(); i += 101) {
    const Eigen::Vector3d got = labels->cloud.origin + labels->cloud.positions[i].cast<double>();
    EXPECT_LT((got - (c.origin + c.positions[i].cast<double>())).norm(), 1e-4) << i;
  }
  // Transforms in input coordinates: an instance's `transform` and `transform_local` agree
  // once the origin is shifted out.
  const auto matrix = [](const nlohmann::json& rows) {
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = rows.at(k).get<double>();
    return m;
  };
  const nlohmann::json& instance = result.at("symmetries").at(0).at("instances").back();
  const Eigen::Matrix4d in = matrix(instance.at("transform")), loc = matrix(instance.at("transform_local"));
  const Eigen::Vector4d p_local(0.1, 0.2, 0.3, 1);
  const Eigen::Vector4d p_input(c.origin.x() + 0.1, c.origin.y() + 0.2, c.origin.z() + 0.3, 1);
  EXPECT_LT(((in * p_input).head<3>() - (c.origin + (loc * p_local).head<3>())).norm(), 1e-6);
  EXPECT_NE(json.find("\"output_frame\": \"input\""), std::string::npos);
  // Scalars CloudCompare loads (scalar_ prefix), MeshLab's quality, a colour per symmetry.
  ASSERT_EQ(labels->extra_properties.size(), 4u);
  EXPECT_EQ(labels->extra_properties[0].first, "scalar_symmetry");
  EXPECT_EQ(labels->extra_properties[1].first, "scalar_instance");
  EXPECT_EQ(labels->extra_properties[2].first, "quality");
  EXPECT_EQ(labels->extra_properties[3].first, "scalar_input_index");
  ASSERT_TRUE(labels->cloud.has_colors());
  ASSERT_TRUE(labels->cloud.has_normals());
  std::size_t labelled = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const float s = labels->extra_properties[0].second[i];
    labelled += s >= 0 ? 1 : 0;
    EXPECT_EQ(labels->extra_properties[2].second[i], s);
    EXPECT_EQ(labels->extra_properties[3].second[i], static_cast<float>(i));
    EXPECT_EQ(labels->cloud.colors[i], LabelColor(std::lround(s)));
  }
  EXPECT_GT(labelled, c.size() / 10);
  // A record dropped for a NaN coordinate: the input index still points into the file.
  PointCloud holed = c;
  holed.positions[5] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  ASSERT_TRUE(WritePly(dir_.File("holed.ply"), holed).ok());
  ASSERT_EQ(Run("detect " + dir_.File("holed.ply") + " --out " + dir_.File("holed") + " --seed 4 --min-match-score 8"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.File("holed/result.json")));
  auto holed_labels = ReadScan(dir_.File("holed/labels.ply"), ro);
  ASSERT_TRUE(holed_labels.ok()) << holed_labels.status().ToString();
  ASSERT_EQ(holed_labels->cloud.size(), c.size() - 1);
  const auto& index = holed_labels->extra_properties[3].second;
  EXPECT_EQ(index[4], 4.0f);
  EXPECT_EQ(index[5], 6.0f);
  EXPECT_EQ(index.back(), static_cast<float>(c.size() - 1));
  // --output-frame local: float32 relative to the origin, which the comment records.
  ASSERT_EQ(Run("detect " + dir_.File("plate.ply") + " --out " + dir_.File("loc") + " --seed 4 --min-match-score 8 --output-frame local"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  const std::string local_header = testing::ReadFile(dir_.File("loc/labels.ply")).substr(0, 400);
  EXPECT_NE(local_header.find("property float x"), std::string::npos);
  EXPECT_NE(local_header.find("comment origin 300000 5000000 10"), std::string::npos);
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.File("loc/result.json")));
  const std::string local_json = testing::ReadFile(dir_.File("loc/result.json"));
  EXPECT_NE(local_json.find("\"output_frame\": \"local\""), std::string::npos);
  EXPECT_EQ(Run("detect " + dir_.File("plate.ply") + " --out " + dir_.File("x") + " --output-frame utm"), 2);
  EXPECT_EQ(Run("detect " + dir_.File("plate.ply") + " --out " + dir_.File("x") + " --max-outer 0"), 2);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("max_outer"), std::string::npos);
  EXPECT_EQ(Run("detect " + dir_.File("plate.ply") + " --out " + dir_.File("x") + " --trials nope"), 2);
}

}  // namespace
}  // namespace symscan

namespace symscan {
namespace {

// `symscan grammar`, run as a process like the other local commands.
class GrammarCliTest : public FeaturesCliTest {};

TEST_F(GrammarCliTest, WritesTheGrammarOfAMesh) {
  const TriangleMesh wall = testing::BoxWall({.count = 3});
  ASSERT_TRUE(WriteMeshPly(dir_.File("wall.ply"), {.mesh = &wall}).ok());
  ASSERT_EQ(Run("grammar " + dir_.File("wall.ply") + " --out " + dir_.File("g") + " --threads 2 --quiet"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_TRUE(testing::MatchesGrammarSchema(dir_.File("g/grammar.json")));
  for (const char* f : {"grammar.txt", "sites.ply"}) EXPECT_TRUE(std::filesystem::exists(dir_.File(std::string("g/") + f))) << f;
  const auto j = nlohmann::json::parse(testing::ReadFile(dir_.File("g/grammar.json")));
  EXPECT_NEAR(j["input"]["r"].get<double>(), 0.016 * 3, 1e-6);
  EXPECT_FALSE(j["grids"].empty());
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("docking sites"), std::string::npos);
  // One docking site's operation on the exemplar, checked for r-similarity.
  ASSERT_EQ(Run("apply " + dir_.File("g") + " --site 0 --out " + dir_.File("applied.ply") + " --threads 2"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("r-similar on"), std::string::npos);
  auto applied = ReadScan(dir_.File("applied.ply"));
  ASSERT_TRUE(applied.ok()) << applied.status().ToString();
  EXPECT_TRUE(applied->mesh.has_value());
  EXPECT_EQ(Run("apply " + dir_.File("g") + " --site 100000 --out " + dir_.File("x.ply")), 2);
  EXPECT_EQ(Run("apply " + dir_.File("nothing") + " --site 0 --out " + dir_.File("x.ply")), 3);
  // Random variations, each with its JSON record and r-similarity check.
  const int vary = Run("vary " + dir_.File("g") + " --count 3 --seed 2 --out " + dir_.File("v") + " --threads 2");
  EXPECT_EQ(vary, 0) << testing::ReadFile(dir_.File("stderr"));
  for (int k = 0; k < 3; ++k) {
    const std::string base = dir_.File("v/variant_00" + std::to_string(k));
    auto variant = ReadScan(base + ".ply");
    ASSERT_TRUE(variant.ok()) << variant.status().ToString();
    EXPECT_TRUE(variant->mesh.has_value());
    const auto vj = nlohmann::json::parse(testing::ReadFile(base + ".json"));
    EXPECT_EQ(vj["format"], "symscan.variant/1");
    EXPECT_EQ(vj["r_similarity"]["share"].get<double>(), 1.0) << vj.dump();
    for (const auto& op : vj["operations"]) EXPECT_LT(op["site"].get<int>(), static_cast<int>(j["docking_sites"].size()));
  }
  // The grid resized by one bay, and refusals of a missing grid and of counts for a 2-grid.
  const int grid_count = j["grids"][0]["counts"][0].get<int>();
  ASSERT_GE(grid_count, 1);
  EXPECT_EQ(Run("resize " + dir_.File("g") + " --grid 0 --counts " + std::to_string(grid_count + 1) + " --out " +
                dir_.File("four.ply") + " --threads 2"),
            0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("(1 operations"), std::string::npos)
      << testing::ReadFile(dir_.File("stderr"));
  auto four = ReadScan(dir_.File("four.ply"));
  ASSERT_TRUE(four.ok()) << four.status().ToString();
  ASSERT_TRUE(four->mesh.has_value());
  EXPECT_EQ(Run("resize " + dir_.File("g") + " --grid 999 --counts 4 --out " + dir_.File("x.ply")), 2);
  EXPECT_EQ(Run("resize " + dir_.File("g") + " --grid 0 --counts 4,2 --out " + dir_.File("x.ply")), 2);
  EXPECT_EQ(Run("vary " + dir_.File("g") + " --count 0 --out " + dir_.File("v2")), 2);
  EXPECT_EQ(Run("vary " + dir_.File("nothing") + " --out " + dir_.File("v2")), 3);
  // --r is the radius the grammar uses.
  ASSERT_EQ(Run("grammar " + dir_.File("wall.ply") + " --out " + dir_.File("g2") + " --threads 2 --quiet --r 0.1"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  const auto j2 = nlohmann::json::parse(testing::ReadFile(dir_.File("g2/grammar.json")));
  EXPECT_DOUBLE_EQ(j2["input"]["r"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(j2["input"]["epsilon_s"].get<double>(), 0.025);
}

TEST_F(GrammarCliTest, CheckSimilarPassesInsertedBaysAndFailsAtANewNeighbourhood) {
  const TriangleMesh exemplar = testing::WindowWall({});
  const TriangleMesh seven = testing::WindowWall({.count = 7});
  testing::WindowWallSpec slit_spec;
  slit_spec.widths = {0.4, 0.4, 0.05, 0.4, 0.4};
  const TriangleMesh slit = testing::WindowWall(slit_spec);
  ASSERT_TRUE(WriteMeshPly(dir_.File("exemplar.ply"), {.mesh = &exemplar}).ok());
  ASSERT_TRUE(WriteMeshPly(dir_.File("seven.ply"), {.mesh = &seven}).ok());
  ASSERT_TRUE(WriteMeshPly(dir_.File("slit.ply"), {.mesh = &slit}).ok());
  EXPECT_EQ(Run("check-similar " + dir_.File("exemplar.ply") + " " + dir_.File("seven.ply") + " --r 0.08 --threads 2"), 0)
      << testing::ReadFile(dir_.File("stderr"));
  EXPECT_EQ(std::stod(testing::ReadFile(dir_.File("stdout"))), 1.0);
  EXPECT_EQ(Run("check-similar " + dir_.File("exemplar.ply") + " " + dir_.File("slit.ply") + " --r 0.08 --failed " +
                dir_.File("failed.ply")),
            1);
  EXPECT_LT(std::stod(testing::ReadFile(dir_.File("stdout"))), 1.0);
  auto failed = ReadScan(dir_.File("failed.ply"));
  ASSERT_TRUE(failed.ok()) << failed.status().ToString();
  ASSERT_GT(failed->cloud.size(), 0u);
  for (const auto& p : failed->cloud.positions) {
    const double x = failed->cloud.origin.x() + p.x() - slit_spec.offset.x();
    EXPECT_NEAR(x, 2.5, 0.2);  // around the slit
  }
  // A point cloud is not a mesh; a missing file is bad input.
  PointCloud box = testing::SampleBox({0.6, 0.5, 0.4}, {.spacing = 0.02});
  ASSERT_TRUE(WritePly(dir_.File("box.ply"), box).ok());
  EXPECT_EQ(Run("check-similar " + dir_.File("exemplar.ply") + " " + dir_.File("box.ply")), 1);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("point cloud"), std::string::npos);
  EXPECT_EQ(Run("check-similar " + dir_.File("exemplar.ply") + " " + dir_.File("none.ply")), 3);
  EXPECT_EQ(Run("check-similar " + dir_.File("exemplar.ply") + " " + dir_.File("seven.ply") + " --r -2"), 2);
}

TEST_F(GrammarCliTest, RefusesPointCloudsAndBadRadii) {
  PointCloud box = testing::SampleBox({0.6, 0.5, 0.4}, {.spacing = 0.02});
  ASSERT_TRUE(WritePly(dir_.File("box.ply"), box).ok());
  EXPECT_EQ(Run("grammar " + dir_.File("box.ply") + " --out " + dir_.File("g") + " --quiet"), 1);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("point cloud"), std::string::npos)
      << testing::ReadFile(dir_.File("stderr"));
  const TriangleMesh wall = testing::BoxWall({.count = 2});
  ASSERT_TRUE(WriteMeshPly(dir_.File("wall.ply"), {.mesh = &wall}).ok());
  EXPECT_EQ(Run("grammar " + dir_.File("wall.ply") + " --out " + dir_.File("g") + " --r -1"), 2);
  EXPECT_NE(testing::ReadFile(dir_.File("stderr")).find("r must be"), std::string::npos);
  EXPECT_EQ(Run("grammar " + dir_.File("missing.obj") + " --out " + dir_.File("g")), 3);
}

}  // namespace
}  // namespace symscan
