#include "engine/pipeline/grammar_output.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/io/read_scan.h"
#include "tests/support/json_schema.h"
#include "tests/support/window_wall.h"

namespace symscan {
namespace {

// The grammar of a row of framed windows under its bay, written once for every test here.
class GrammarOutputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One directory per process: ctest runs the tests of this suite in parallel processes.
    dir_ = new std::string(::testing::TempDir() + "/grammar_output_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(*dir_);
    ScanData scan;
    scan.mesh = testing::BoxWall({});
    scan.cloud.positions = scan.mesh->vertices;
    scan.format = "obj";
    GrammarJobOptions o;
    o.detect.features.threads = 2;
    o.max_candidates = 64;  // the bay maps come first; fewer candidates keep the suite fast
    auto run = RunGrammar(std::move(scan), o);
    ASSERT_TRUE(run.ok()) << run.status().ToString();
    result_ = new GrammarRunResult(std::move(*run));
    ASSERT_TRUE(WriteGrammarOutput(*result_, *dir_, {.input_file = "box_wall.obj"}).ok());
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static nlohmann::json Grammar() {
    std::ifstream in(*dir_ + "/grammar.json");
    return nlohmann::json::parse(in);
  }
  static std::string* dir_;
  static GrammarRunResult* result_;
};
std::string* GrammarOutputTest::dir_ = nullptr;
GrammarRunResult* GrammarOutputTest::result_ = nullptr;

TEST_F(GrammarOutputTest, GrammarJsonMatchesItsSchemaAndTheResult) {
  EXPECT_TRUE(testing::MatchesGrammarSchema(*dir_ + "/grammar.json"));
  const nlohmann::json j = Grammar();
  EXPECT_EQ(j["format"], "symscan.grammar/1");
  EXPECT_EQ(j["input"]["file"], "box_wall.obj");
  EXPECT_EQ(j["docking_sites"].size(), result_->grammar.sites.size());
  EXPECT_EQ(j["dockers"].size(), 2 * result_->grammar.sites.size());
  EXPECT_EQ(j["rules"].size(), result_->grammar.rules.size());
  EXPECT_EQ(j["grids"].size(), result_->grammar.grids.size());
  EXPECT_EQ(j["rules"][0]["lhs"], "S");
  EXPECT_TRUE(j["empty_reason"].is_null());
  // Transformations are written in the input's frame: the bay is a translation by (1, 0, 0).
  bool bay = false;
  for (const auto& t : j["transformations"]) {
    const auto& m = t["matrix"];
    if (std::fabs(std::fabs(m[3].get<double>()) - 1) < 1e-6 && std::fabs(m[7].get<double>()) < 1e-6 &&
        std::fabs(m[0].get<double>() - 1) < 1e-9)
      bay = true;
  }
  EXPECT_TRUE(bay);
}

TEST_F(GrammarOutputTest, DockersAndSitesAreMeshesViewersOpen) {
  const nlohmann::json j = Grammar();
  ASSERT_FALSE(j["dockers"].empty());
  for (const auto& d : j["dockers"]) {
    const std::string path = *dir_ + "/" + d["file"].get<std::string>();
    auto docker = ReadScan(path);
    ASSERT_TRUE(docker.ok()) << path << ": " << docker.status().ToString();
    ASSERT_TRUE(docker->mesh.has_value()) << path;
    EXPECT_GT(docker->mesh->faces.size(), 0u) << path;
  }
  auto sites = ReadScan(*dir_ + "/sites.ply");
  ASSERT_TRUE(sites.ok()) << sites.status().ToString();
  EXPECT_GT(sites->cloud.size(), 0u);  // the curves' end points
  // The start rule's terminal geometry, when it has one, is a file of its own.
  for (const auto& rule : j["rules"]) {
    if (!rule["terminal_file"].is_null()) {
      EXPECT_TRUE(std::filesystem::exists(*dir_ + "/" + rule["terminal_file"].get<std::string>()));
    }
  }
}

TEST_F(GrammarOutputTest, TheTextFormHasOneLinePerRule) {
  std::ifstream in(*dir_ + "/grammar.txt");
  std::string line;
  std::size_t rules = 0;
  while (std::getline(in, line))
    if (line.find("[rule ") != std::string::npos) ++rules;
  EXPECT_EQ(rules, result_->grammar.rules.size());
  EXPECT_NE(GrammarText(*result_, {.input_file = "x.obj"}).find("1-grid"), std::string::npos);
}

TEST_F(GrammarOutputTest, AResultWithoutGeometryIsRefused) {
  GrammarRunResult empty;
  EXPECT_EQ(WriteGrammarOutput(empty, *dir_ + "/none", {}).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
