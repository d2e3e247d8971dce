// Tiled detection end to end on a generated facade with ground truth: the tiled run against
// the untiled one on the same scan.
#include "engine/pipeline/run_tiled_job.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <map>
#include <set>

#include "engine/io/ply_writer.h"
#include "tests/support/facade_scene.h"
#include "tests/support/json_schema.h"
#include "tests/support/test_files.h"

namespace symscan {
namespace {

// Share of element points labelled with the instance whose majority element they are on.
double Recall(const DetectResult& r, const std::vector<int>& truth) {
  std::map<std::pair<int, int>, std::map<int, std::size_t>> hist;
  std::size_t relevant = 0;
  for (std::size_t i = 0; i < r.features.cloud.size(); ++i) {
    const int g = truth[r.features.input_index[i]];
    if (g < 0) continue;
    ++relevant;
    if (r.detection.point_symmetry[i] >= 0) ++hist[{r.detection.point_symmetry[i], r.detection.point_instance[i]}][g];
  }
  std::size_t pure = 0;
  for (const auto& [k, h] : hist) {
    std::size_t best = 0;
    for (const auto& [g, c] : h) best = std::max(best, c);
    pure += best;
  }
  return relevant ? static_cast<double>(pure) / static_cast<double>(relevant) : 0.0;
}

class RunTiledJobTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    // Two floors of eight windows, 20 m wide: three tiles along the facade.
    scene_ = new testing::FacadeScene(testing::GenerateFacadeScene(
        {.points = 300'000, .floors = 2, .windows_per_floor = 8, .balcony_fraction = 0, .trees = 0, .stations = 3}));
    ASSERT_TRUE(WritePly(dir_->File("facade.ply"), scene_->cloud).ok());
  }
  static void TearDownTestSuite() {
    delete scene_;
    delete dir_;
  }
  static testing::TempDir* dir_;
  static testing::FacadeScene* scene_;
};
testing::TempDir* RunTiledJobTest::dir_ = nullptr;
testing::FacadeScene* RunTiledJobTest::scene_ = nullptr;

TEST_F(RunTiledJobTest, TilesMergeIntoOneResultAsGoodAsTheUntiledRun) {
  JobSpec spec;
  spec.detect.features.threads = 2;
  auto untiled = RunJob(dir_->File("facade.ply"), spec, dir_->File("untiled"));
  ASSERT_TRUE(untiled.ok()) << untiled.status().ToString();
  spec.tiling.size = 7;
  auto tiled = RunJob(dir_->File("facade.ply"), spec, dir_->File("tiled"));
  ASSERT_TRUE(tiled.ok()) << tiled.status().ToString();
  const DetectResult& t = *tiled->detect;
  ASSERT_EQ(t.features.cloud.size(), scene_->cloud.size());  // labels for every input point

  // The output contract: one result.json for the whole scan, naming its tiles.
  EXPECT_TRUE(testing::MatchesResultSchema(dir_->File("tiled/result.json")));
  const auto j = nlohmann::json::parse(testing::ReadFile(dir_->File("tiled/result.json")));
  ASSERT_TRUE(j.contains("tiles"));
  EXPECT_EQ(j["tiles"]["count"], 3);
  EXPECT_EQ(j["tiles"]["grid"], nlohmann::json::array({3, 1, 1}));
  EXPECT_GT(j["tiles"]["merge"]["duplicates"].get<int>(), 0);  // windows in the overlaps, found twice
  EXPECT_GT(j["tiles"]["merge"]["joins"].get<int>(), 0);
  for (int k = 0; k < 3; ++k) {
    const std::string tile = dir_->File("tiled/tiles/" + std::to_string(k) + "/result.json");
    EXPECT_TRUE(testing::MatchesResultSchema(tile));
    EXPECT_EQ(nlohmann::json::parse(testing::ReadFile(tile))["tile"]["index"], k);
  }

  // Recall within a few points of the untiled run.
  const double ru = Recall(*untiled->detect, scene_->label), rt = Recall(t, scene_->label);
  EXPECT_GT(rt, ru - 0.05) << "untiled " << ru << ", tiled " << rt << " " << j["tiles"].dump();

  // No placement twice in a symmetry.
  const double eps_feat = t.features.epsilon_feat;
  for (const DetectedSymmetry& s : t.detection.symmetries)
    for (std::size_t a = 0; a < s.instances.size(); ++a)
      for (std::size_t b = a + 1; b < s.instances.size(); ++b)
        EXPECT_FALSE(s.instances[a].RotationAngleTo(s.instances[b]) < 0.03 &&
                     (s.instances[a].Apply(s.reference) - s.instances[b].Apply(s.reference)).norm() < eps_feat)
            << "instances " << a << " and " << b << " coincide";

  // The windows are one symmetry across the tiles: the symmetry holding most window points has
  // instances in every tile's core.
  std::map<int, std::size_t> window_points;
  for (std::size_t i = 0; i < t.features.cloud.size(); ++i) {
    const int e = scene_->label[i];
    if (e >= 0 && scene_->elements[e].type == testing::FacadeElementType::kWindow && t.detection.point_symmetry[i] >= 0)
      ++window_points[t.detection.point_symmetry[i]];
  }
  ASSERT_FALSE(window_points.empty());
  int windows = window_points.begin()->first;
  for (const auto& [s, n] : window_points)
    if (n > window_points[windows]) windows = s;
  std::set<int> tiles_reached;
  const double width = ComputeBounds(t.features.cloud.positions).extent().x() / 3;
  const float x0 = ComputeBounds(t.features.cloud.positions).min.x();
  for (std::size_t i = 0; i < t.features.cloud.size(); ++i)
    if (t.detection.point_symmetry[i] == windows)
      tiles_reached.insert(std::min(2, static_cast<int>((t.features.cloud.positions[i].x() - x0) / width)));
  EXPECT_EQ(tiles_reached.size(), 3u);
}

TEST_F(RunTiledJobTest, TilingIsRefusedWhereItCannotApply) {
  JobSpec spec;
  spec.tiling.size = 7;
  spec.kind = JobKind::kFeatures;
  EXPECT_EQ(spec.Validate().code(), StatusCode::kInvalidArgument);
  spec.kind = JobKind::kDetect;
  spec.tile = Tile{};
  EXPECT_EQ(spec.Validate().code(), StatusCode::kInvalidArgument);  // a tile is not tiled again
  spec.tile.reset();
  spec.tiling.size = -3;
  EXPECT_EQ(spec.Validate().code(), StatusCode::kInvalidArgument);
  // A mesh: tiles apply to point scans.
  ScanData mesh;
  mesh.mesh = TriangleMesh{};
  spec.tiling.size = 7;
  EXPECT_EQ(PrepareTiledJob(mesh, spec).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
