#include "engine/grammar/voxel_set_boundary_curves.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/eval/labelled_mesh.h"
#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;
using Segments = std::vector<std::array<Eigen::Vector3d, 2>>;

double Length(const Segments& segments) {
  double length = 0;
  for (const auto& s : segments) length += (s[1] - s[0]).norm();
  return length;
}

struct Halves {
  std::vector<std::uint32_t> below, above;  // voxel centre x below / above `x`
};

Halves SplitAtX(const MeshVoxelGeometry& g, double x) {
  Halves out;
  for (std::uint32_t i = 0; i < g.size(); ++i) (g.Center(i).x() < x ? out.below : out.above).push_back(i);
  return out;
}

TEST(VoxelSetBoundaryCurvesTest, AHalfWallMeetsTheOtherHalfAlongItsHeight) {
  WindowWallSpec spec;  // dyadic: exact in single precision on a grid of 1/32
  spec.widths.assign(spec.count, 0.5);
  spec.window_bottom = 0.375;
  spec.window_top = 1.125;
  spec.offset = Eigen::Vector3d(0, 0, 1.0 / 64);
  const TriangleMesh wall = WindowWall(spec);
  auto g = MeshVoxelGeometry::Build(wall, {.voxel_size = 1.0 / 32});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  const double opening = spec.window_top - spec.window_bottom;
  for (const auto& [x, length] : {std::pair{2.0, spec.height}, std::pair{2.625, spec.height - opening},
                                  std::pair{0.5, spec.height - opening},
                                  // An opening's side on the plane counts for the triangles
                                  // below the plane only (points on it lie above).
                                  std::pair{2.25, spec.height}, std::pair{2.75, spec.height - opening}}) {
    SCOPED_TRACE(x);
    const Halves h = SplitAtX(*g, x);
    auto curves = VoxelSetBoundaryCurves(wall, *g, h.below, h.above);
    auto swapped = VoxelSetBoundaryCurves(wall, *g, h.above, h.below);
    ASSERT_TRUE(curves.ok() && swapped.ok()) << curves.status().ToString();
    EXPECT_NEAR(Length(*curves), length, 1e-12);
    EXPECT_NEAR(Length(*swapped), length, 1e-12);
    for (const auto& s : *curves)
      for (const auto& p : s) EXPECT_EQ(p.x(), x);
  }
}

TEST(VoxelSetBoundaryCurvesTest, OffGridWallAndBoxLoop) {
  const WindowWallSpec spec;  // off the grid, openings 0.7 tall
  const TriangleMesh wall = WindowWall(spec);
  const double h = DefaultSimilarityRadius(wall) / 4;
  auto g = MeshVoxelGeometry::Build(wall, {.voxel_size = h});
  ASSERT_TRUE(g.ok());
  const double plane = std::round((spec.offset.x() + 2.6) / h) * h;  // through the third opening
  const Halves halves = SplitAtX(*g, plane);
  auto curves = VoxelSetBoundaryCurves(wall, *g, halves.below, halves.above);
  ASSERT_TRUE(curves.ok());
  EXPECT_NEAR(Length(*curves), spec.height - (spec.window_top - spec.window_bottom), 1e-6);

  // A tilted box cut by a grid plane: the section is a closed polygon, split over many faces.
  eval::LabelledMesh m;
  const RigidTransform placement = RigidTransform::Orthonormalized(
      Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(0.2, 0.1, 0.3));
  m.AddBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), placement, -1);
  auto gb = MeshVoxelGeometry::Build(m.mesh, {.voxel_size = 0.1});
  ASSERT_TRUE(gb.ok());
  const Halves box_halves = SplitAtX(*gb, 0.6);
  auto section = VoxelSetBoundaryCurves(m.mesh, *gb, box_halves.below, box_halves.above);
  ASSERT_TRUE(section.ok());
  // Rotation about y: the plane x = 0.6 cuts the faces y = 0 and y = 1 along lines of the
  // rotated square's section, and the faces along y in segments of length 1.
  const Eigen::Vector2d c(0.2, 0.3);  // box corner (x, z)
  const Eigen::Vector2d u(std::cos(0.4), -std::sin(0.4)), w(std::sin(0.4), std::cos(0.4));  // box x and z axes
  // The section of the rotated unit square by x = 0.6, as (x, z): the chord through it.
  std::vector<double> zs;
  const Eigen::Vector2d corners[4] = {c, c + u, c + u + w, c + w};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
    if ((a.x() - 0.6) * (b.x() - 0.6) < 0) zs.push_back(a.y() + (0.6 - a.x()) / (b.x() - a.x()) * (b.y() - a.y()));
  }
  ASSERT_EQ(zs.size(), 2u);
  EXPECT_NEAR(Length(*section), 2 * std::fabs(zs[1] - zs[0]) + 2.0, 1e-5);
}

TEST(VoxelSetBoundaryCurvesTest, SetsThatDoNotTouchHaveNoCurve) {
  eval::LabelledMesh m;
  m.AddBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), RigidTransform(), -1);
  auto g = MeshVoxelGeometry::Build(m.mesh, {.voxel_size = 0.125});
  ASSERT_TRUE(g.ok());
  std::vector<std::uint32_t> left, right;
  for (std::uint32_t i = 0; i < g->size(); ++i) {
    if (g->Center(i).x() < 0.25) left.push_back(i);
    if (g->Center(i).x() > 0.5) right.push_back(i);
  }
  auto none = VoxelSetBoundaryCurves(m.mesh, *g, left, right);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  auto empty = VoxelSetBoundaryCurves(m.mesh, *g, {}, right);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  // Whole box split at x = 0.5: the loop around it.
  const Halves h = SplitAtX(*g, 0.5);
  auto loop = VoxelSetBoundaryCurves(m.mesh, *g, h.below, h.above);
  ASSERT_TRUE(loop.ok());
  EXPECT_NEAR(Length(*loop), 4.0, 1e-12);
}

TEST(VoxelSetBoundaryCurvesTest, RefusesBadArguments) {
  eval::LabelledMesh m;
  m.AddBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), RigidTransform(), -1);
  auto g = MeshVoxelGeometry::Build(m.mesh, {.voxel_size = 0.25});
  ASSERT_TRUE(g.ok());
  const auto n = static_cast<std::uint32_t>(g->size());
  EXPECT_EQ(VoxelSetBoundaryCurves(m.mesh, *g, {1, 0}, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(VoxelSetBoundaryCurves(m.mesh, *g, {0}, {n}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(VoxelSetBoundaryCurves(m.mesh, *g, {0, 1}, {1}).status().code(), StatusCode::kInvalidArgument);
  TriangleMesh other = m.mesh;
  other.faces.pop_back();
  EXPECT_EQ(VoxelSetBoundaryCurves(other, *g, {0}, {1}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
