// Real third-party scans (Debian packages fetched by `./dev.sh data` into build/data; the
// path comes from $SYMSCAN_TEST_DATA). Skipped, with a message, when the data is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "engine/io/read_scan.h"
#include "engine/matching/iterative_closest_lines.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/features_pipeline.h"

namespace symscan {
namespace {

std::string DataFile(const std::string& rel) {
  const char* d = std::getenv("SYMSCAN_TEST_DATA");
  if (d == nullptr || *d == '\0') return "";
  const std::string p = std::string(d) + "/" + rel;
  return std::filesystem::exists(p) ? p : "";
}

#define REQUIRE_DATA(var, rel)                                               \
  const std::string var = DataFile(rel);                                     \
  if (var.empty()) GTEST_SKIP() << "SYMSCAN_TEST_DATA lacks " << rel << " (run ./dev.sh data)"

TEST(RealDataTest, TableSceneBinaryCompressedPcd) {
  REQUIRE_DATA(path, "pcl-examples/pcldata/tutorials/table_scene_lms400.pcd");
  auto r = ReadScan(path);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->format, "pcd/binary_compressed");
  EXPECT_EQ(r->cloud.size(), 460400u);
}

TEST(RealDataTest, OrganisedKinectPcdDropsNaNs) {
  REQUIRE_DATA(path, "pcl-examples/pcldata/tutorials/correspondence_grouping/milk_cartoon_all_small_clorox.pcd");
  auto r = ReadScan(path);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->cloud.size(), 241407u);
  EXPECT_EQ(r->declared_points, 307200u);
  EXPECT_EQ(r->dropped_non_finite, 307200u - 241407u);
}

TEST(RealDataTest, UrbanLasIsGeoreferenced) {
  REQUIRE_DATA(path, "cgal/examples/Point_set_processing_3/data/urban.las");
  auto r = ReadScan(path);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->format, "las/1.2/fmt3");
  EXPECT_EQ(r->cloud.size(), 13511u);
  EXPECT_GT(r->cloud.origin.x(), 5.0e5);
  // Relative coordinates are small: float keeps millimetres.
  for (const auto& p : r->cloud.positions) EXPECT_LT(p.cwiseAbs().maxCoeff(), 2000.0f);
}

TEST(RealDataTest, TruncatedAssimpPlyIsRefusedByName) {
  REQUIRE_DATA(path, "assimp-models/PLY/pond.0.ply");
  auto r = ReadScan(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("pond.0.ply"), std::string::npos);
}

TEST(RealDataTest, BuildingFacadeGivesLinesAndBases) {
  REQUIRE_DATA(path, "cgal/data/points_3/building.ply");
  auto scan = ReadScan(path);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  ASSERT_EQ(scan->cloud.size(), 100000u);
  ASSERT_TRUE(scan->cloud.has_normals());
  auto r = RunFeatures(std::move(scan).value(), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  // Samples are about eps_feat apart along a line: their count times eps_feat is the length of
  // feature line found (the building is 55 x 16 x 18 m), independent of the chosen scale.
  EXPECT_GT(static_cast<double>(r->lines.size()) * r->epsilon_feat, 150.0) << r->lines.size() << " samples";
  EXPECT_GT(r->bases.size(), 20u);
}

// Thesis Fig. 4.6 on a real scan: two disjoint halves of building.ply (even / odd points),
// lines extracted separately, one half moved; ICL brings it back within 0.6 % of the
// longest bounding-box side.
TEST(RealDataTest, IclAlignsDisjointHalvesOfBuilding) {
  REQUIRE_DATA(path, "cgal/data/points_3/building.ply");
  auto scan = ReadScan(path);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  ScanData halves[2];
  for (std::size_t i = 0; i < scan->cloud.size(); ++i) {
    halves[i % 2].cloud.positions.push_back(scan->cloud.positions[i]);
    halves[i % 2].cloud.normals.push_back(scan->cloud.normals[i]);
  }
  const Bounds b = ComputeBounds(scan->cloud.positions);
  std::vector<LineSample> lines[2];
  for (int h = 0; h < 2; ++h) {
    auto r = RunFeatures(std::move(halves[h]), {.seed = static_cast<std::uint64_t>(h + 1)});
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    lines[h] = r->lines;
  }
  const Eigen::Vector3d c = (0.5f * (b.min + b.max)).cast<double>();
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 0.1, 1).normalized()).toRotationMatrix();
  const RigidTransform truth = *RigidTransform::FromLinearTranslation(rot, c - rot * c + Eigen::Vector3d(0.2, -0.15, 0.05));
  for (auto& s : lines[1]) {
    s.position = truth.Apply(s.position.cast<double>()).cast<float>();
    s.tangent = truth.ApplyToVector(s.tangent.cast<double>()).cast<float>();
    s.normal = truth.ApplyToVector(s.normal.cast<double>()).cast<float>();
  }
  IclSolver solver(lines[0]);
  auto r = solver.Align(lines[1], RigidTransform(), {.sigma = 0.15, .max_distance_sigmas = 6});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const RigidTransform residual = r->transform * truth;
  double err = 0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d p((k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(), (k & 4) ? b.max.z() : b.min.z());
    err = std::max(err, (residual.Apply(p) - p).norm());
  }
  const double rel = err / b.extent().maxCoeff();
  std::printf("building.ply halves: ICL max error %.3f %% of the longest side (%zu / %zu lines, %zu correspondences)\n",
              100 * rel, lines[0].size(), lines[1].size(), r->correspondences);
  EXPECT_LT(rel, 0.006);
}

TEST(RealDataTest, FandiskMeshGivesExactCreaseLines) {
  REQUIRE_DATA(path, "cgal/data/meshes/fandisk.off");
  auto scan = ReadScan(path);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  ASSERT_TRUE(scan->mesh.has_value());
  auto r = RunFeatures(std::move(scan).value(), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GT(r->mesh_line_stats.crease_edges, 100u);
  EXPECT_GT(r->bases.size(), 10u);
}

// building.ply end to end: its one verified symmetry is a reflection covering more than half
// the scan, so the outer loop defers it (max_global_fraction) and, nothing recurring being
// found below it, keeps it at the end: the decomposition is not empty.
TEST(RealDataTest, BuildingDetectionKeepsItsDeferredReflection) {
  REQUIRE_DATA(path, "cgal/data/points_3/building.ply");
  auto scan = ReadScan(path);
  ASSERT_TRUE(scan.ok()) << scan.status().ToString();
  auto r = RunDetect(std::move(scan).value(), {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_FALSE(r->detection.symmetries.empty());
  const DetectedSymmetry& s = r->detection.symmetries[0];
  std::size_t covered = 0;
  for (auto n : s.instance_points) covered += n;
  std::printf("building.ply: %zu symmetries; the first has %zu instances covering %zu points\n", r->detection.symmetries.size(),
              s.instances.size(), covered);
  EXPECT_GE(covered, 1000u);
  bool reflection = false;
  for (const auto& t : s.instances) reflection = reflection || t.is_reflection();
  EXPECT_TRUE(reflection);
  bool related = false;
  for (const auto& rel : r->detection.relations) {
    if (rel.symmetry != 0) continue;
    related = true;
    // Its support is the best any validated candidate under this mirror reached (the outer
    // loop's deferred global candidates split the facade into near-equal halves), at least the
    // symmetry's own (the smaller half over the larger).
    const double own = static_cast<double>(std::min(s.instance_points[0], s.instance_points[1])) /
                       static_cast<double>(std::max(s.instance_points[0], s.instance_points[1]));
    std::printf("its relation's support %.3f; the symmetry's own %.3f\n", rel.support, own);
    EXPECT_GE(rel.support, own - 1e-9);
    EXPECT_LE(rel.support, 1.0);
  }
  EXPECT_TRUE(related);  // its relation points at it
  // The mirror search's pieces under the same plane (strips of window edges, 1,068 + 561 points
  // and smaller) joined this symmetry instead of standing as three symmetries of their own.
  std::size_t same_mirror = 0;
  for (const DetectedSymmetry& o : r->detection.symmetries)
    same_mirror += o.instances.size() == 2 && o.instances[1].is_reflection() &&
                   o.instances[1].RotationAngleTo(s.instances[1]) < 2.0 * M_PI / 180.0;
  std::printf("symmetries under its mirror: %zu (%zu mirror-search finds merged into it)\n", same_mirror, s.merged_mirror_finds);
  EXPECT_EQ(same_mirror, 1u);
  // The labels agree with the merged instances' point counts.
  std::size_t labelled[2] = {0, 0};
  for (std::size_t p = 0; p < r->detection.point_symmetry.size(); ++p)
    if (r->detection.point_symmetry[p] == 0) ++labelled[r->detection.point_instance[p]];
  EXPECT_EQ(labelled[0], s.instance_points[0]);
  EXPECT_EQ(labelled[1], s.instance_points[1]);
  EXPECT_EQ(s.urshape_points.size(), s.instance_points[0]);
}

}  // namespace
}  // namespace symscan
