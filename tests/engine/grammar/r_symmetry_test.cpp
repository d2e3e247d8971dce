#include "engine/grammar/r_symmetry.h"

#include <gtest/gtest.h>

#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

struct Wall {
  WindowWallSpec spec;
  double r = 0;
  MeshVoxelGeometry geometry;
};

Wall MakeWall(const WindowWallSpec& spec) {
  const TriangleMesh mesh = WindowWall(spec);
  const double r = DefaultSimilarityRadius(mesh);
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = r / 4});
  EXPECT_TRUE(g.ok()) << g.status().ToString();
  return {spec, r, std::move(*g)};
}

// Wall x of a voxel (the wall's own frame).
double WallX(const Wall& w, std::size_t i) { return w.geometry.Center(i).x() - w.spec.offset.x(); }

TEST(RSymmetryTest, ARowOfWindowsIsRSymmetricUnderTheBayExceptAtItsEnds) {
  const Wall w = MakeWall({});
  const RigidTransform bay = RigidTransform::Translation(Eigen::Vector3d(w.spec.bay, 0, 0));
  auto sym = ComputeRSymmetry(w.geometry, bay, {.r = w.r});
  ASSERT_TRUE(sym.ok()) << sym.status().ToString();
  const double h = w.geometry.voxel_size();
  const double last = (w.spec.count - 1) * w.spec.bay;  // maps onto the right border
  std::size_t inner = 0, inner_r = 0;
  for (std::size_t i = 0; i < w.geometry.size(); ++i) {
    const double x = WallX(w, i);
    if (x < 0.5 * h || x > last + h) {
      EXPECT_FALSE(sym->symmetric[i]) << "x = " << x;
    }
    if (x < w.r || x > last - w.r) {
      EXPECT_FALSE(sym->r_symmetric[i]) << "x = " << x;
    }
    if (x > w.r + 3 * h && x < last - w.r - 3 * h) {
      ++inner;
      inner_r += sym->r_symmetric[i];
    }
    if (sym->r_symmetric[i]) {
      EXPECT_TRUE(sym->symmetric[i]);
    }
  }
  EXPECT_GT(inner, 1000u);
  EXPECT_EQ(inner_r, inner);  // everything between the ends, windows included
  EXPECT_LT(sym->r_symmetric_count, sym->symmetric_count);
}

TEST(RSymmetryTest, HalfABayMatchesOnlyPlainWall) {
  const Wall w = MakeWall({});
  auto sym = ComputeRSymmetry(w.geometry, RigidTransform::Translation(Eigen::Vector3d(0.5 * w.spec.bay, 0, 0)),
                              {.r = w.r});
  ASSERT_TRUE(sym.ok());
  for (std::size_t i = 0; i < w.geometry.size(); ++i) {
    const Eigen::Vector3d c = w.geometry.Center(i) - w.spec.offset;
    // Near a window's side the window half a bay on is wall: not symmetric.
    const double in_bay = c.x() - std::floor(c.x() / w.spec.bay) * w.spec.bay;
    if (std::fabs(in_bay - 0.3) < 0.01 && c.y() > 0.5 && c.y() < 1.0) {
      EXPECT_FALSE(sym->symmetric[i]) << c.transpose();
    }
  }
  EXPECT_GT(sym->symmetric_count, 0u);  // wall below and above the windows
}

TEST(RSymmetryTest, IdentityAndTheWallsMirrorAreSymmetricEverywhere) {
  const Wall w = MakeWall({});
  auto identity = ComputeRSymmetry(w.geometry, RigidTransform(), {.r = w.r});
  ASSERT_TRUE(identity.ok());
  EXPECT_EQ(identity->r_symmetric_count, w.geometry.size());
  const double mid = w.spec.offset.x() + 0.5 * w.spec.count * w.spec.bay;
  auto mirror = ComputeRSymmetry(w.geometry, RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), mid), {.r = w.r});
  ASSERT_TRUE(mirror.ok());
  EXPECT_EQ(mirror->symmetric_count, w.geometry.size());
  // A mirror off the middle by a voxel matches plain wall only: not the windows' sides.
  const double h = w.geometry.voxel_size();
  auto off = ComputeRSymmetry(w.geometry, RigidTransform::PlaneReflection(Eigen::Vector3d::UnitX(), mid + h), {.r = w.r});
  ASSERT_TRUE(off.ok());
  std::size_t sides = 0;
  for (std::size_t i = 0; i < w.geometry.size(); ++i) {
    const Eigen::Vector3d c = w.geometry.Center(i) - w.spec.offset;
    if (std::fabs(c.x() - 1.3) < 0.01 && c.y() > 0.5 && c.y() < 1.0) {
      ++sides;
      EXPECT_FALSE(off->symmetric[i]) << c.transpose();
    }
  }
  EXPECT_GT(sides, 10u);
  EXPECT_LT(off->symmetric_count, w.geometry.size());
}

TEST(RSymmetryTest, ErosionRemovesExactlyTheVoxelsWithinTheRadius) {
  const Wall w = MakeWall({});
  // One voxel out of the set: erosion by 2 voxels removes the voxels within graph distance 2h.
  std::vector<std::uint8_t> in(w.geometry.size(), 1);
  // Plain wall below the first window, 7 voxels or more from any border.
  const std::size_t hole = static_cast<std::size_t>(
      w.geometry.Find(w.geometry.IndexOf(w.spec.offset + Eigen::Vector3d(0.15, 0.2, 0))));
  ASSERT_LT(hole, w.geometry.size());
  in[hole] = 0;
  const double h = w.geometry.voxel_size();
  const auto out = ErodeOnVoxelGraph(w.geometry, in, 2 * h);
  std::size_t removed = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    removed += !out[i];
    const Eigen::Vector3i d = (w.geometry.voxel(i) - w.geometry.voxel(hole)).cwiseAbs();
    // On a flat wall the graph distance is the 8-neighbour chamfer distance.
    const int lo = std::min(d.x(), d.y()), hi = std::max(d.x(), d.y());
    const double chamfer = lo * std::sqrt(2.0) + (hi - lo);
    if (d.z() == 0 && chamfer <= 2 + 1e-9) {
      EXPECT_FALSE(out[i]) << d.transpose();
    }
    if (chamfer > 2.5) {
      EXPECT_TRUE(out[i]) << d.transpose();
    }
  }
  EXPECT_GE(removed, 13u);  // the chamfer disc of radius 2
  EXPECT_EQ(ErodeOnVoxelGraph(w.geometry, in, 0)[hole], 0);
}

TEST(RSymmetryTest, SolverGivesTheSameAsOneOffCallsAndIsDeterministic) {
  const Wall w = MakeWall({.count = 3});
  auto solver = RSymmetrySolver::Create(w.geometry, {.r = w.r});
  ASSERT_TRUE(solver.ok());
  const RigidTransform bay = RigidTransform::Translation(Eigen::Vector3d(1, 0, 0));
  auto a = solver->Compute(bay);
  auto b = ComputeRSymmetry(w.geometry, bay, {.r = w.r});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->symmetric, b->symmetric);
  EXPECT_EQ(a->r_symmetric, b->r_symmetric);
}

TEST(RSymmetryTest, BadOptionsAndStopsAreReported) {
  const Wall w = MakeWall({.count = 2});
  EXPECT_EQ(ComputeRSymmetry(w.geometry, RigidTransform(), {.r = 0}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputeRSymmetry(w.geometry, RigidTransform(), {.r = w.r, .hysteresis_voxels = 5}).status().code(),
            StatusCode::kInvalidArgument);
  Progress progress;
  progress.RequestStop();
  EXPECT_EQ(ComputeRSymmetry(w.geometry, RigidTransform(), {.r = w.r}, progress).status().code(),
            StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
