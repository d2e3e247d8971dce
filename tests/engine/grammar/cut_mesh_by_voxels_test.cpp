#include "engine/grammar/cut_mesh_by_voxels.h"

#include <cmath>
#include <map>
#include <random>
#include <set>
#include <utility>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/eval/labelled_mesh.h"
#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

double Area(const TriangleMesh& mesh) {
  double area = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>();
    area += 0.5 * (mesh.vertices[f[1]].cast<double>() - a).cross(mesh.vertices[f[2]].cast<double>() - a).norm();
  }
  return area;
}

// Total length of the edges used by one face only.
double BorderLength(const TriangleMesh& mesh) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(f[k], f[(k + 1) % 3])];
  double length = 0;
  for (const auto& [e, n] : uses)
    if (n == 1) length += (mesh.vertices[e.first] - mesh.vertices[e.second]).cast<double>().norm();
  return length;
}

// Ids whose voxel centre satisfies `keep`, and the others.
template <typename F>
std::pair<std::vector<std::uint32_t>, std::vector<std::uint32_t>> Split(const MeshVoxelGeometry& g, F&& keep) {
  std::pair<std::vector<std::uint32_t>, std::vector<std::uint32_t>> out;
  for (std::uint32_t i = 0; i < g.size(); ++i) (keep(g.Center(i)) ? out.first : out.second).push_back(i);
  return out;
}

std::vector<std::uint32_t> All(const MeshVoxelGeometry& g) {
  return Split(g, [](const Eigen::Vector3d&) { return true; }).first;
}

TriangleMesh UnitBox(const RigidTransform& placement = RigidTransform()) {
  eval::LabelledMesh m;
  m.AddBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), placement, -1);
  return m.mesh;
}

// A wall whose coordinates and grid planes are exact in single precision (dyadic), so that
// cut areas are exact up to double rounding.
WindowWallSpec DyadicWall() {
  WindowWallSpec spec;
  spec.widths.assign(spec.count, 0.5);  // openings [k + 0.25, k + 0.75]
  spec.window_bottom = 0.375;
  spec.window_top = 1.125;
  spec.offset = Eigen::Vector3d(0, 0, 1.0 / 64);
  return spec;
}

// Area of the wall left of x = `x` (wall coordinates).
double WallAreaLeftOf(const WindowWallSpec& spec, double x) {
  double area = std::clamp(x, 0.0, spec.count * spec.bay) * spec.height;
  for (int k = 0; k < spec.count; ++k) {
    const double w = spec.widths.empty() ? 0.4 : spec.widths[k];
    const double lo = (k + 0.5) * spec.bay - w / 2, hi = lo + w;
    area -= std::clamp(x - lo, 0.0, hi - lo) * (spec.window_top - spec.window_bottom);
  }
  return area;
}

TEST(CutMeshByVoxelsTest, BoxLeftOfAGridPlane) {
  const TriangleMesh box = UnitBox();
  auto g = MeshVoxelGeometry::Build(box, {.voxel_size = 0.125});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  const auto [left, right] = Split(*g, [](const Eigen::Vector3d& c) { return c.x() < 0.5; });
  auto cut_left = CutMeshByVoxels(box, *g, left);
  auto cut_right = CutMeshByVoxels(box, *g, right);
  auto cut_all = CutMeshByVoxels(box, *g, All(*g));
  ASSERT_TRUE(cut_left.ok() && cut_right.ok() && cut_all.ok()) << cut_left.status().ToString();
  // The face x = 0 and half of the four faces along x.
  EXPECT_NEAR(Area(*cut_left), 3.0, 3e-9);
  EXPECT_NEAR(Area(*cut_right), 3.0, 3e-9);
  EXPECT_NEAR(Area(*cut_all), 6.0, 6e-9);
  // A closed surface stays closed: every edge has two faces, across voxels and box edges.
  EXPECT_EQ(BorderLength(*cut_all), 0.0);
  // The left half is open along the square x = 0.5.
  EXPECT_NEAR(BorderLength(*cut_left), 4.0, 4e-9);
}

TEST(CutMeshByVoxelsTest, WallLeftOfGridPlanesIsExact) {
  const WindowWallSpec spec = DyadicWall();
  const TriangleMesh wall = WindowWall(spec);
  const double h = 1.0 / 32;
  auto g = MeshVoxelGeometry::Build(wall, {.voxel_size = h});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  const double total = WallAreaLeftOf(spec, spec.count * spec.bay);
  for (double x : {2.0, 2.625, 1.25, 0.5 + h, 4.90625}) {
    SCOPED_TRACE(x);
    const auto [left, right] = Split(*g, [&](const Eigen::Vector3d& c) { return c.x() < x; });
    auto cut_left = CutMeshByVoxels(wall, *g, left);
    auto cut_right = CutMeshByVoxels(wall, *g, right);
    ASSERT_TRUE(cut_left.ok() && cut_right.ok());
    EXPECT_NEAR(Area(*cut_left), WallAreaLeftOf(spec, x), 1e-9 * total);
    EXPECT_NEAR(Area(*cut_right), total - WallAreaLeftOf(spec, x), 1e-9 * total);
  }
  auto cut_all = CutMeshByVoxels(wall, *g, All(*g));
  ASSERT_TRUE(cut_all.ok());
  EXPECT_NEAR(Area(*cut_all), total, 1e-9 * total);
  // Welded across every voxel face: the border is the wall's outline and the openings'.
  const double outline = 2 * (spec.count * spec.bay + spec.height) +
                         spec.count * 2 * (0.5 + spec.window_top - spec.window_bottom);
  EXPECT_NEAR(BorderLength(*cut_all), outline, 1e-9 * outline);
}

TEST(CutMeshByVoxelsTest, OffGridWallSetAndComplementMakeTheWhole) {
  const WindowWallSpec spec;  // offset off the grid, openings 0.4 wide
  const TriangleMesh wall = WindowWall(spec);
  const double h = DefaultSimilarityRadius(wall) / 4;
  auto g = MeshVoxelGeometry::Build(wall, {.voxel_size = h});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  const double total = Area(wall);
  ASSERT_NEAR(total, WallAreaLeftOf(spec, spec.count * spec.bay), 1e-6 * total);
  const double plane = std::round((spec.offset.x() + 2.6) / h) * h;  // through the third opening
  const auto [left, right] = Split(*g, [&](const Eigen::Vector3d& c) { return c.x() < plane; });
  auto cut_left = CutMeshByVoxels(wall, *g, left);
  auto cut_right = CutMeshByVoxels(wall, *g, right);
  auto cut_all = CutMeshByVoxels(wall, *g, All(*g));
  ASSERT_TRUE(cut_left.ok() && cut_right.ok() && cut_all.ok());
  // Single-precision vertices: exact to about 1e-7.
  EXPECT_NEAR(Area(*cut_left), WallAreaLeftOf(spec, plane - spec.offset.x()), 1e-6 * total);
  EXPECT_NEAR(Area(*cut_left) + Area(*cut_right), total, 1e-6 * total);
  EXPECT_NEAR(Area(*cut_all), total, 1e-6 * total);
  EXPECT_EQ(cut_all->origin, wall.origin);
}

TEST(CutMeshByVoxelsTest, RandomSelectionsOfATiltedBoxPartitionItsSurface) {
  const RigidTransform placement = RigidTransform::Orthonormalized(
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
      Eigen::Vector3d(0.31, -0.17, 0.05));
  const TriangleMesh box = UnitBox(placement);
  auto g = MeshVoxelGeometry::Build(box, {.voxel_size = 0.1});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  std::mt19937 rng(7);
  const auto [chosen, rest] = Split(*g, [&](const Eigen::Vector3d&) { return rng() % 2 == 0; });
  auto a = CutMeshByVoxels(box, *g, chosen);
  auto b = CutMeshByVoxels(box, *g, rest);
  auto whole = CutMeshByVoxels(box, *g, All(*g));
  ASSERT_TRUE(a.ok() && b.ok() && whole.ok());
  EXPECT_NEAR(Area(*a) + Area(*b), 6.0, 1e-5);
  EXPECT_NEAR(Area(*whole), 6.0, 1e-5);
  EXPECT_EQ(BorderLength(*whole), 0.0);
  // Every piece lies in a chosen voxel or in a cell the geometry's samples missed (judged by
  // the centroid, up to slivers at voxel faces); only the voxels' own boxes when asked.
  auto area_in = [&](const TriangleMesh& cut, bool count_unoccupied) {
    const std::set<std::uint32_t> in(chosen.begin(), chosen.end());
    double area = 0;
    for (const auto& f : cut.faces) {
      const Eigen::Vector3d p0 = cut.vertices[f[0]].cast<double>();
      const Eigen::Vector3d p1 = cut.vertices[f[1]].cast<double>(), p2 = cut.vertices[f[2]].cast<double>();
      const std::int64_t id = g->Find(g->IndexOf((p0 + p1 + p2) / 3));
      if (id >= 0 ? in.count(static_cast<std::uint32_t>(id)) > 0 : count_unoccupied)
        area += 0.5 * (p1 - p0).cross(p2 - p0).norm();
    }
    return area;
  };
  EXPECT_NEAR(area_in(*a, true), Area(*a), 1e-5 * Area(*a));
  EXPECT_LT(area_in(*a, false), Area(*a));
  auto strict = CutMeshByVoxels(box, *g, chosen, {.assign_unoccupied_cells = false});
  auto strict_whole = CutMeshByVoxels(box, *g, All(*g), {.assign_unoccupied_cells = false});
  ASSERT_TRUE(strict.ok() && strict_whole.ok());
  EXPECT_NEAR(area_in(*strict, false), Area(*strict), 1e-5 * Area(*strict));
  // What the samples missed is a small part of the surface.
  EXPECT_LT(Area(*strict_whole), 6.0 - 1e-4);
  EXPECT_GT(Area(*strict_whole), 6.0 * 0.99);
}

TEST(CutMeshByVoxelsTest, ALargeTriangleIsCutOnlyWhereSelected) {
  // One triangle over about 8000 voxels; a voxel it covers gets a square, one on its long
  // edge a triangle.
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0.3f}, {8, 0, 0.3f}, {0, 8, 0.3f}};
  mesh.faces = {{0, 1, 2}};
  const double h = 1.0 / 16;
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = h});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  const std::int64_t covered = g->Find(Eigen::Vector3i(40, 3, 4));
  const std::int64_t diagonal = g->Find(Eigen::Vector3i(64, 63, 4));  // x + y = 8 through its corners
  ASSERT_GE(covered, 0);
  ASSERT_GE(diagonal, 0);
  auto square = CutMeshByVoxels(mesh, *g, {static_cast<std::uint32_t>(covered)});
  auto half = CutMeshByVoxels(mesh, *g, {static_cast<std::uint32_t>(diagonal)});
  ASSERT_TRUE(square.ok() && half.ok());
  EXPECT_NEAR(Area(*square), h * h, 1e-12);
  EXPECT_EQ(square->faces.size(), 2u);
  EXPECT_NEAR(Area(*half), h * h / 2, 1e-12);
  EXPECT_EQ(half->faces.size(), 1u);
}

TEST(CutMeshByVoxelsTest, DegenerateAndNonManifoldInputs) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},   // a unit square
                   {1, 0, 1},                                      // a fin on its edge 1-2
                   {0.5f, 0.5f, 0}, {2, 2, 0}, {0.5f, 0.500001f, 0}};  // collinear and sliver corners
  mesh.faces = {{0, 1, 2}, {0, 2, 3}, {2, 1, 4}, {1, 2, 4} /* the fin twice, reversed */,
                {0, 0, 1} /* repeated corner */, {0, 5, 6} /* collinear */, {0, 7, 2} /* sliver */,
                {0, 2, 1} /* the square's first half again, reversed: non-manifold */};
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = 0.1});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  auto cut = CutMeshByVoxels(mesh, *g, All(*g));
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  // The square, its first half again, and the fin twice; zero-area faces are dropped.
  EXPECT_NEAR(Area(*cut), 1.0 + 0.5 + 2 * 0.5, 1e-6);
  for (std::size_t f = 0; f < cut->faces.size(); ++f) EXPECT_GT(cut->FaceNormalScaled(f).norm(), 0.0f);
}

TEST(CutMeshByVoxelsTest, AnEmptySelectionGivesAnEmptyMeshWithTheOrigin) {
  TriangleMesh box = UnitBox();
  box.origin = Eigen::Vector3d(1000, -2000, 30);
  auto g = MeshVoxelGeometry::Build(box, {.voxel_size = 0.25});
  ASSERT_TRUE(g.ok());
  auto cut = CutMeshByVoxels(box, *g, {});
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  EXPECT_TRUE(cut->empty());
  EXPECT_TRUE(cut->vertices.empty());
  EXPECT_EQ(cut->origin, box.origin);
  auto all = CutMeshByVoxels(box, *g, All(*g));
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->origin, box.origin);
}

TEST(CutMeshByVoxelsTest, StopsWhenCancelled) {
  const TriangleMesh box = UnitBox();
  auto g = MeshVoxelGeometry::Build(box, {.voxel_size = 0.25});
  ASSERT_TRUE(g.ok());
  Progress progress;
  progress.RequestStop();
  auto cut = CutMeshByVoxels(box, *g, All(*g), {}, progress);
  EXPECT_EQ(cut.status().code(), StatusCode::kCancelled);
}

TEST(CutMeshByVoxelsTest, RefusesACutAboveTheSizeBound) {
  const TriangleMesh box = UnitBox();
  auto g = MeshVoxelGeometry::Build(box, {.voxel_size = 0.25});
  ASSERT_TRUE(g.ok());
  auto cut = CutMeshByVoxels(box, *g, All(*g), {.max_triangles = 10});
  EXPECT_EQ(cut.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(cut.status().message().find("max_triangles 10"), std::string::npos) << cut.status().ToString();
}

TEST(CutMeshByVoxelsTest, RefusesBadArguments) {
  const TriangleMesh box = UnitBox();
  auto g = MeshVoxelGeometry::Build(box, {.voxel_size = 0.25});
  ASSERT_TRUE(g.ok());
  const auto n = static_cast<std::uint32_t>(g->size());
  EXPECT_EQ(CutMeshByVoxels(box, *g, {2, 1}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CutMeshByVoxels(box, *g, {1, 1}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CutMeshByVoxels(box, *g, {n}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CutMeshByVoxels(box, *g, {0}, {.max_triangles = 0}).status().code(), StatusCode::kInvalidArgument);
  TriangleMesh other = box;
  other.faces.pop_back();
  EXPECT_EQ(CutMeshByVoxels(other, *g, {0}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
