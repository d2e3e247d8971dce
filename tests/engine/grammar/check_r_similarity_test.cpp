#include "engine/grammar/check_r_similarity.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

constexpr double kR = 0.08;  // 1.6 % of the 5-bay wall

MeshVoxelGeometry Voxels(const TriangleMesh& mesh) {
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = kR / 4});
  EXPECT_TRUE(g.ok()) << g.status().ToString();
  return std::move(*g);
}

TriangleMesh Moved(TriangleMesh mesh, const RigidTransform& t) {
  for (auto& v : mesh.vertices) v = t.Apply(v.cast<double>()).cast<float>();
  if (t.is_reflection())
    for (auto& f : mesh.faces) std::swap(f[1], f[2]);
  return mesh;
}

RSimilarityReport Check(const TriangleMesh& exemplar, const TriangleMesh& shape, std::size_t samples = 1500) {
  const MeshVoxelGeometry e = Voxels(exemplar), s = Voxels(shape);
  auto report = CheckRSimilarity(e, s, {.r = kR, .max_samples = samples});
  EXPECT_TRUE(report.ok()) << report.status().ToString();
  return *report;
}

TEST(CheckRSimilarityTest, TheExemplarAndItsRigidCopiesPass) {
  const TriangleMesh wall = WindowWall({});
  const RSimilarityReport same = Check(wall, wall);
  EXPECT_GT(same.samples, 1000u);
  EXPECT_EQ(same.passed, same.samples) << same.failed_points.size() << " failed, first at "
                                       << (same.failed_points.empty() ? Eigen::Vector3d::Zero() : same.failed_points[0]).transpose();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const RigidTransform moved = RigidTransform::Orthonormalized(turn, Eigen::Vector3d(3.1, -2.2, 0.7));
  EXPECT_EQ(Check(wall, Moved(wall, moved)).share, 1.0);
  EXPECT_EQ(Check(wall, Moved(wall, RigidTransform::PlaneReflection(Eigen::Vector3d(1, 1, 0).normalized(), 0.4))).share,
            1.0);
}

TEST(CheckRSimilarityTest, NeighbourhoodsOfParallelPlanesPass) {
  // Frames 6 cm proud of the wall: near a frame's middle the r-ball holds the wall and the
  // frame's front, two parallel planes and no line.
  const TriangleMesh framed = testing::BoxWall({});
  EXPECT_EQ(Check(framed, framed).share, 1.0);
  // ... and those are not the plain wall's neighbourhood.
  EXPECT_LT(Check(WindowWall({}), framed, 300).share, 1.0);
}

TEST(CheckRSimilarityTest, MoreBaysOfTheSameKindPass) {
  // Inserting a bay (the grammar's insert operation) keeps every r-neighbourhood one the
  // exemplar has; so does deleting one.
  const TriangleMesh wall = WindowWall({});
  EXPECT_EQ(Check(wall, WindowWall({.count = 7})).share, 1.0);
  EXPECT_EQ(Check(wall, WindowWall({.count = 3})).share, 1.0);
}

TEST(CheckRSimilarityTest, AnAlteredWindowFailsAtThatWindow) {
  const WindowWallSpec spec;
  // r-similarity is local: a wider window, or all windows higher up, still only has corners,
  // edges and plain wall the exemplar has.
  WindowWallSpec wider = spec, higher = spec;
  wider.widths = {0.4, 0.4, 0.55, 0.4, 0.4};
  higher.window_bottom += 0.1;
  higher.window_top += 0.1;
  EXPECT_EQ(Check(WindowWall(spec), WindowWall(wider)).share, 1.0);
  EXPECT_EQ(Check(WindowWall(spec), WindowWall(higher)).share, 1.0);
  // A slit narrower than r puts both its sides in one r-ball: a neighbourhood the exemplar does
  // not have, and the check fails there and only there.
  WindowWallSpec slit = spec;
  slit.widths = {0.4, 0.4, 0.05, 0.4, 0.4};
  const RSimilarityReport report = Check(WindowWall(spec), WindowWall(slit));
  EXPECT_LT(report.share, 1.0);
  ASSERT_FALSE(report.failed_points.empty());
  for (const Eigen::Vector3d& p : report.failed_points) {
    const double x = p.x() - spec.offset.x();
    EXPECT_GT(x, 2.5 - 0.025 - kR - 0.03) << p.transpose();  // within r (and a voxel) of the slit
    EXPECT_LT(x, 2.5 + 0.025 + kR + 0.03) << p.transpose();
  }
  // A window touching the wall's top border is another.
  WindowWallSpec touching = spec;
  touching.window_top = spec.height - 0.03;
  const RSimilarityReport top = Check(WindowWall(spec), WindowWall(touching));
  EXPECT_LT(top.share, 1.0);
  for (const Eigen::Vector3d& p : top.failed_points) EXPECT_GT(p.y() - spec.offset.y(), spec.height - 0.03 - kR - 0.03);
}

TEST(CheckRSimilarityTest, BadArgumentsAreRefused) {
  const MeshVoxelGeometry e = Voxels(WindowWall({.count = 2}));
  auto other = MeshVoxelGeometry::Build(WindowWall({.count = 2}), {.voxel_size = kR / 3});
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(CheckRSimilarity(e, *other, {.r = kR}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CheckRSimilarity(e, e, {.r = 0}).status().code(), StatusCode::kInvalidArgument);
  Progress stopped;
  stopped.RequestStop();
  EXPECT_EQ(CheckRSimilarity(e, e, {.r = kR}, stopped).status().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
