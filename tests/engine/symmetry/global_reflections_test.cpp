#include "engine/symmetry/global_reflections.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/pipeline/features_pipeline.h"
#include "tests/eval/labelled_mesh.h"
#include "tests/eval/scanner_simulation.h"
#include "tests/eval/single_objects.h"

namespace symscan {
namespace {

struct Found {
  FeaturesResult features;
  GlobalReflectionResult result;
};

Found Detect(const eval::LabelledMesh& mesh, const eval::ScannerOptions& scanner) {
  Found f;
  ScanData in;
  in.cloud = eval::SimulateScan(mesh, scanner).cloud;
  auto features = RunFeatures(std::move(in), {});
  EXPECT_TRUE(features.ok()) << features.status().ToString();
  if (!features.ok()) return f;
  f.features = std::move(*features);
  const KdTree tree(f.features.cloud.positions);
  auto r = FindGlobalReflections(f.features.cloud, tree, f.features.epsilon_res.value, f.features.sampling.noise, {});
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (r.ok()) f.result = std::move(*r);
  return f;
}

Found RunObject(const std::string& name, bool noisy) {
  const eval::SingleObject obj = eval::BuildSingleObject({.object = name, .pose_seed = 7, .noisy = noisy});
  return Detect(obj.mesh, obj.scanner);
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::fabs(a.dot(b)))) * 180.0 / M_PI;
}

// Every true plane within 0.2 degrees and 0.2 % of the diagonal, and nothing else.
void ExpectPlanes(const std::string& name, bool noisy) {
  const eval::SingleObject obj = eval::BuildSingleObject({.object = name, .pose_seed = 7, .noisy = noisy});
  const Found f = Detect(obj.mesh, obj.scanner);
  ASSERT_EQ(f.result.planes.size(), obj.planes.size()) << name;
  for (const eval::TruePlane& t : obj.planes) {
    bool found = false;
    for (const GlobalReflection& g : f.result.planes) {
      const double offset = g.offset + g.normal.dot(f.features.cloud.origin);
      const double err = std::fabs((t.normal.dot(g.normal) >= 0 ? offset : -offset) - t.offset);
      found = found || (AngleDeg(t.normal, g.normal) < 0.2 && err < 0.002 * obj.diagonal && !g.axial);
    }
    EXPECT_TRUE(found) << name << ": a true plane was not found";
  }
}

TEST(GlobalReflectionsTest, ChairHasOnePlane) { ExpectPlanes("chair", false); }
TEST(GlobalReflectionsTest, NoisyTableHasTwoPlanesAndNoDiagonalOne) { ExpectPlanes("table", true); }
// The body alone (a 48-gon prism) has a mirror plane every 7.5 degrees; the handle pins the
// plane through it, which ranks first.
TEST(GlobalReflectionsTest, MugPlaneIsPinnedByItsHandle) {
  const eval::SingleObject obj = eval::BuildSingleObject({.object = "mug", .pose_seed = 7});
  const Found f = Detect(obj.mesh, obj.scanner);
  ASSERT_FALSE(f.result.planes.empty());
  const GlobalReflection& g = f.result.planes[0];
  EXPECT_FALSE(g.axial);
  EXPECT_LT(AngleDeg(g.normal, obj.planes[0].normal), 0.2);
  for (std::size_t k = 1; k < f.result.planes.size(); ++k) EXPECT_LT(f.result.planes[k].support, g.support - 0.05);
}

TEST(GlobalReflectionsTest, VaseIsAnAxialFamily) {
  const eval::SingleObject obj = eval::BuildSingleObject({.object = "vase", .pose_seed = 7});
  const Found f = Detect(obj.mesh, obj.scanner);
  ASSERT_EQ(f.result.planes.size(), 1u);
  const GlobalReflection& g = f.result.planes[0];
  EXPECT_TRUE(g.axial);
  EXPECT_LT(AngleDeg(g.axis_direction, obj.axis_direction), 0.5);
  EXPECT_LT((g.axis_point + f.features.cloud.origin - obj.axis_point).cross(obj.axis_direction).norm(), 0.005 * obj.diagonal);
}

// Two blocks, the second the mirror image of the first shifted along the mirror plane: a glide
// reflection, which is no mirror symmetry.
TEST(GlobalReflectionsTest, GlideIsNotAMirror) {
  eval::LabelledMesh m;
  const RigidTransform id;
  m.AddBox({0.02, 0, 0}, {0.3, 0.2, 0.15}, id, -1);
  m.AddBox({0.05, 0.02, 0.15}, {0.12, 0.08, 0.25}, id, -1);  // a knob off-centre
  const RigidTransform glide = RigidTransform::Translation({0, 0.06, 0}) * RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), 0);
  m.AddBox({0.02, 0, 0}, {0.3, 0.2, 0.15}, glide, -1);
  m.AddBox({0.05, 0.02, 0.15}, {0.12, 0.08, 0.25}, glide, -1);
  eval::ScannerOptions scanner;
  scanner.stations = {{1.5, -1.2, 1.4}, {-1.5, -1.0, 1.3}, {0.2, 1.8, 1.5}};
  scanner.angular_step = 1.0 / 900;
  const Found f = Detect(m, scanner);
  for (const GlobalReflection& g : f.result.planes)
    EXPECT_GT(AngleDeg(g.normal, Eigen::Vector3d::UnitX()), 1.0) << "the glide plane was accepted, slide " << g.slide;
}

TEST(GlobalReflectionsTest, RejectsBadInput) {
  PointCloud cloud;
  cloud.positions.assign(100, Eigen::Vector3f::Zero());
  const KdTree tree(cloud.positions);
  EXPECT_EQ(FindGlobalReflections(cloud, tree, 0.01, 0, {}).status().code(), StatusCode::kInvalidArgument);  // no normals
  cloud.normals.assign(100, Eigen::Vector3f::UnitZ());
  EXPECT_EQ(FindGlobalReflections(cloud, tree, 0, 0, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(FindGlobalReflections(cloud, tree, 0.01, 0, {.sample_points = 3}).status().code(), StatusCode::kInvalidArgument);
  auto degenerate = FindGlobalReflections(cloud, tree, 0.01, 0, {});  // every point at one place
  ASSERT_TRUE(degenerate.ok());
  EXPECT_TRUE(degenerate->planes.empty());
}

TEST(GlobalReflectionsTest, SameSeedSameResult) {
  const Found a = RunObject("stool", true), b = RunObject("stool", true);
  ASSERT_EQ(a.result.planes.size(), b.result.planes.size());
  for (std::size_t k = 0; k < a.result.planes.size(); ++k) {
    EXPECT_EQ(a.result.planes[k].normal, b.result.planes[k].normal);
    EXPECT_EQ(a.result.planes[k].offset, b.result.planes[k].offset);
  }
}

}  // namespace
}  // namespace symscan
