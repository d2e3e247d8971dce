// result.json as WriteDetectOutput writes it (engine/pipeline/detect_output.cpp), checked
// against its schema, docs/schema/result.schema.json: a detection with symmetries in both
// output frames, a detection that found nothing, and broken copies the schema must refuse.
#include "engine/pipeline/detect_output.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tests/support/glyph_plate.h"
#include "tests/support/json_schema.h"
#include "tests/support/synthetic_shapes.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

using nlohmann::ordered_json;

Eigen::Matrix4d Matrix(const ordered_json& rows) {
  Eigen::Matrix4d m;
  for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = rows.at(k).get<double>();
  return m;
}

class DetectOutputTest : public ::testing::Test {
 protected:
  // One detection on a small glyph plate far from the coordinate origin, shared by the tests.
  static void SetUpTestSuite() {
    ScanData in;
    in.cloud = testing::GenerateGlyphPlate({.copies_per_type = 2, .mirrored_per_type = 1, .holes = 0, .seed = 3}).cloud;
    in.cloud.origin = Eigen::Vector3d(300000.0, 5000000.0, 10.0);
    auto r = RunDetect(std::move(in), Options());
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    plate_ = std::make_unique<DetectResult>(std::move(*r));
  }
  static void TearDownTestSuite() { plate_.reset(); }
  static DetectOptions Options() {
    DetectOptions o;
    o.features.seed = 4;
    o.symmetry.inner.min_match_score = 8;
    return o;
  }

  // Writes the output directory `name` for `r` and returns the path of its result.json.
  std::string Write(const DetectResult& r, OutputFrame frame, const std::string& name) {
    const std::string dir = dir_.File(name);
    const Status s = WriteDetectOutput(dir, r, Options(),
                                       {.input_path = "plate.ply", .format = "ply/binary_little_endian",
                                        .input_points = r.features.cloud.size(), .frame = frame});
    EXPECT_TRUE(s.ok()) << s.ToString();
    return dir + "/result.json";
  }
  static ordered_json Read(const std::string& path) { return ordered_json::parse(testing::ReadFile(path)); }

  static std::unique_ptr<DetectResult> plate_;
  testing::TempDir dir_;
};
std::unique_ptr<DetectResult> DetectOutputTest::plate_;

TEST_F(DetectOutputTest, ResultJsonMatchesTheSchemaInBothFrames) {
  ASSERT_NE(plate_, nullptr);
  ASSERT_FALSE(plate_->detection.symmetries.empty());
  const std::string input_path = Write(*plate_, OutputFrame::kInput, "input");
  const std::string local_path = Write(*plate_, OutputFrame::kLocal, "local");
  EXPECT_TRUE(testing::MatchesResultSchema(input_path));
  EXPECT_TRUE(testing::MatchesResultSchema(local_path));

  const ordered_json in = Read(input_path), local = Read(local_path);
  std::vector<std::string> keys;
  for (const auto& [key, value] : in.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"format", "output_frame", "input", "parameters", "symmetries", "relations",
                                            "timings_s", "peak_memory_mb", "warnings", "global_reflections", "funnel",
                                            "nothing_found"}));
  EXPECT_EQ(in.at("output_frame"), "input");
  EXPECT_EQ(local.at("output_frame"), "local");
  EXPECT_EQ(in.at("input").at("origin"), ordered_json::array({300000, 5000000, 10}));
  EXPECT_TRUE(in.at("nothing_found").is_null());
  // An instance's transform in the input frame is its local one conjugated by the origin
  // shift; in the local frame the two are the same.
  const ordered_json& a = in.at("symmetries").at(0).at("instances").back();
  const ordered_json& b = local.at("symmetries").at(0).at("instances").back();
  const Eigen::Vector3d origin(300000.0, 5000000.0, 10.0), p(0.1, 0.2, 0.3);
  const Eigen::Vector4d image = Matrix(a.at("transform")) * (origin + p).homogeneous();
  const Eigen::Vector4d local_image = Matrix(a.at("transform_local")) * p.homogeneous();
  EXPECT_LT((image.head<3>() - (origin + local_image.head<3>())).norm(), 1e-6);
  EXPECT_EQ(b.at("transform"), b.at("transform_local"));
}

TEST_F(DetectOutputTest, NothingFoundMatchesTheSchema) {
  ScanData in;
  in.cloud = testing::SampleSphere(0.5, {.spacing = 0.01, .seed = 3});
  in.cloud.normals.clear();
  auto r = RunDetect(std::move(in), Options());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const std::string path = Write(*r, OutputFrame::kInput, "sphere");
  EXPECT_TRUE(testing::MatchesResultSchema(path));
  const ordered_json j = Read(path);
  EXPECT_TRUE(j.at("symmetries").empty());
  EXPECT_TRUE(j.at("nothing_found").is_string());
}

// Each broken copy of a valid result.json fails validation, and the validator's message
// points at what is wrong.
TEST_F(DetectOutputTest, TheSchemaRefusesMissingKeysWrongTypesAndUnknownKeys) {
  ASSERT_NE(plate_, nullptr);
  const ordered_json valid = Read(Write(*plate_, OutputFrame::kInput, "valid"));
  struct Breakage {
    std::string name;
    std::function<void(ordered_json&)> apply;
    std::string message;  // part of the validator's output
  };
  const std::vector<Breakage> cases = {
      {"missing_funnel", [](ordered_json& j) { j.erase("funnel"); }, "'funnel' is a required property"},
      {"missing_instance_points", [](ordered_json& j) { j["symmetries"][0]["instances"][0].erase("points"); },
       "/symmetries/0/instances/0: 'points' is a required property"},
      {"points_as_string", [](ordered_json& j) { j["input"]["points"] = "many"; }, "/input/points: 'many' is not of type 'integer'"},
      {"negative_count", [](ordered_json& j) { j["funnel"]["bases"] = -1; }, "/funnel/bases"},
      {"short_transform", [](ordered_json& j) { j["relations"][0]["transform"].erase(15); }, "/relations/0/transform"},
      {"unknown_found_by", [](ordered_json& j) { j["symmetries"][0]["found_by"] = "guess"; }, "/symmetries/0/found_by"},
      {"unknown_frame", [](ordered_json& j) { j["output_frame"] = "utm"; }, "/output_frame"},
      {"unknown_parameter", [](ordered_json& j) { j["parameters"]["epsilon_ress"] = 1; }, "'epsilon_ress' was unexpected"},
      {"unknown_stage", [](ordered_json& j) { j["timings_s"]["warp_drive"] = 1; }, "warp_drive"},
      {"non_finite_memory", [](ordered_json& j) { j["peak_memory_mb"] = nullptr; }, "/peak_memory_mb: None is not of type 'number'"},
      {"reason_with_symmetries", [](ordered_json& j) { j["nothing_found"] = "no reason"; }, "/nothing_found"},
  };
  for (const Breakage& c : cases) {
    ordered_json broken = valid;
    c.apply(broken);
    const std::string path = dir_.File(c.name + ".json");
    testing::WriteFile(path, DumpJson(broken));
    const ::testing::AssertionResult check = testing::MatchesResultSchema(path);
    EXPECT_FALSE(check) << c.name;
    EXPECT_NE(std::string(check.message()).find(c.message), std::string::npos) << c.name << ": " << check.message();
  }
}

}  // namespace
}  // namespace symscan
