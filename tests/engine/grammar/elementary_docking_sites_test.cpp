#include "engine/grammar/elementary_docking_sites.h"

#include <gtest/gtest.h>

#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

struct Operations {
  MeshVoxelGeometry geometry;
  DockingSiteResult result;
};

// The elementary operations of a wall under a translation along it by `dx`.
Operations OperationsUnderShift(const WindowWallSpec& spec, double dx) {
  const TriangleMesh mesh = WindowWall(spec);
  const double r = DefaultSimilarityRadius(mesh);
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = r / 4});
  EXPECT_TRUE(g.ok()) << g.status().ToString();
  auto solver = RSymmetrySolver::Create(*g, {.r = r});
  EXPECT_TRUE(solver.ok());
  const RigidTransform T = RigidTransform::Translation(Eigen::Vector3d(dx, 0, 0));
  auto forward = solver->Compute(T);
  auto backward = solver->Compute(T.Inverse());
  EXPECT_TRUE(forward.ok() && backward.ok());
  auto result = FindElementaryDockingSites(*g, T, *forward, *backward);
  EXPECT_TRUE(result.ok()) << result.status().ToString();
  return {std::move(*g), std::move(*result)};
}

// Range of wall x covered by a voxel list.
std::pair<double, double> XRange(const Operations& ops, const std::vector<std::uint32_t>& voxels, double offset) {
  double lo = 1e300, hi = -1e300;
  for (std::uint32_t i : voxels) {
    const double x = ops.geometry.Center(i).x() - offset;
    lo = std::min(lo, x), hi = std::max(hi, x);
  }
  return {lo, hi};
}

TEST(ElementaryDockingSitesTest, ARowOfWindowsGivesOneInsertAndOneDelete) {
  const WindowWallSpec spec;
  const Operations ops = OperationsUnderShift(spec, spec.bay);
  ASSERT_EQ(ops.result.operations.size(), 2u);
  const ElementaryOperation* insert = nullptr;
  const ElementaryOperation* remove = nullptr;
  for (const auto& op : ops.result.operations) {
    if (op.type == ShapeOperationType::kInsert) insert = &op;
    if (op.type == ShapeOperationType::kDelete) remove = &op;
    EXPECT_FALSE(op.is_colliding()) << op.collisions;
    EXPECT_FALSE(op.primary_site.empty());
    EXPECT_FALSE(op.secondary_site.empty());
  }
  ASSERT_NE(insert, nullptr);
  ASSERT_NE(remove, nullptr);
  const double last = (spec.count - 1) * spec.bay;
  // Insert: the primary docker is the last bay, window included, the secondary the strip at
  // the right border that T(last bay) grows out of.
  const auto [ip_lo, ip_hi] = XRange(ops, insert->primary_docker, spec.offset.x());
  EXPECT_LT(ip_lo, last);
  EXPECT_GT(ip_lo, last - 0.2);
  EXPECT_GT(ip_hi, spec.count * spec.bay - 0.02);
  const auto [is_lo, is_hi] = XRange(ops, insert->secondary_docker, spec.offset.x());
  EXPECT_GT(is_lo, spec.count * spec.bay - 0.2);
  // Delete: the strip at the left border, inside the secondary docker: the first bay.
  const auto [dp_lo, dp_hi] = XRange(ops, remove->primary_docker, spec.offset.x());
  EXPECT_LT(dp_lo, 0.02);
  EXPECT_LT(dp_hi, 0.2);
  const auto [ds_lo, ds_hi] = XRange(ops, remove->secondary_docker, spec.offset.x());
  EXPECT_GT(ds_hi, spec.bay);
  EXPECT_LT(ds_hi, spec.bay + 0.2);
  EXPECT_EQ(ops.result.not_cutting, 0u);
}

TEST(ElementaryDockingSitesTest, ADifferentWindowGivesReplaceOperations) {
  WindowWallSpec spec;
  spec.widths = {0.4, 0.4, 0.2, 0.4, 0.4};  // A A B A A
  const Operations ops = OperationsUnderShift(spec, spec.bay);
  const ElementaryOperation* a_over_b = nullptr;
  for (const auto& op : ops.result.operations) {
    if (op.type != ShapeOperationType::kReplace) continue;
    const auto [p_lo, p_hi] = XRange(ops, op.primary_docker, spec.offset.x());
    const auto [s_lo, s_hi] = XRange(ops, op.secondary_docker, spec.offset.x());
    if (p_lo > 1.0 && p_hi < 2.0 && s_lo > 2.0 && s_hi < 3.0) a_over_b = &op;
  }
  // The second window (A) can replace the third (B): T(docker around window 1) lands on the
  // docker around window 2.
  ASSERT_NE(a_over_b, nullptr);
  EXPECT_FALSE(a_over_b->is_colliding());
  std::size_t replaces = 0, inserts = 0, deletes = 0;
  for (const auto& op : ops.result.operations) {
    replaces += op.type == ShapeOperationType::kReplace;
    inserts += op.type == ShapeOperationType::kInsert;
    deletes += op.type == ShapeOperationType::kDelete;
  }
  EXPECT_EQ(replaces, 2u);  // A over B, and B over the A after it
  EXPECT_EQ(inserts, 1u);
  EXPECT_EQ(deletes, 1u);
}

TEST(ElementaryDockingSitesTest, TheInverseSwapsInsertAndDelete) {
  const WindowWallSpec spec;
  const Operations ops = OperationsUnderShift(spec, -spec.bay);
  ASSERT_EQ(ops.result.operations.size(), 2u);
  std::size_t inserts = 0, deletes = 0;
  for (const auto& op : ops.result.operations) {
    inserts += op.type == ShapeOperationType::kInsert;
    deletes += op.type == ShapeOperationType::kDelete;
    const auto [lo, hi] = XRange(ops, op.primary_docker, spec.offset.x());
    // Under -bay the first bay is inserted (its docker reaches the left border) and the right
    // border strip deleted.
    if (op.type == ShapeOperationType::kInsert) {
      EXPECT_LT(hi, spec.bay + 0.2);
    }
    if (op.type == ShapeOperationType::kDelete) {
      EXPECT_GT(lo, spec.count * spec.bay - 0.2);
    }
  }
  EXPECT_EQ(inserts, 1u);
  EXPECT_EQ(deletes, 1u);
}

TEST(ElementaryDockingSitesTest, MismatchedSymmetriesAndOptionsAreRefused) {
  const WindowWallSpec spec{.count = 2};
  const TriangleMesh mesh = WindowWall(spec);
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = 0.01});
  ASSERT_TRUE(g.ok());
  RSymmetry empty;
  EXPECT_EQ(FindElementaryDockingSites(*g, RigidTransform(), empty, empty).status().code(),
            StatusCode::kInvalidArgument);
  RSymmetry all;
  all.r_symmetric.assign(g->size(), 1);
  EXPECT_EQ(FindElementaryDockingSites(*g, RigidTransform(), all, all, {.containment_tolerance = 0.7}).status().code(),
            StatusCode::kInvalidArgument);
  // Everything symmetric: nothing to dock.
  auto none = FindElementaryDockingSites(*g, RigidTransform(), all, all);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->operations.empty());
  EXPECT_EQ(none->primary_regions, 0u);
}

}  // namespace
}  // namespace symscan
