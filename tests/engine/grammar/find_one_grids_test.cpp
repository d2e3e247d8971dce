#include "engine/grammar/find_one_grids.h"

#include <gtest/gtest.h>

#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

// The grids of a wall under the bay translation (index 0) and its inverse (index 1).
struct Grids {
  std::vector<GrammarGrid> grids;
  std::size_t inserts = 0, deletes = 0;
};

Grids FindGrids(const WindowWallSpec& spec, const OneGridOptions& options = {}) {
  const TriangleMesh mesh = WindowWall(spec);
  const double r = DefaultSimilarityRadius(mesh);
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = r / 4});
  EXPECT_TRUE(g.ok());
  auto solver = RSymmetrySolver::Create(*g, {.r = r});
  EXPECT_TRUE(solver.ok());
  const std::vector<RigidTransform> transformations = {RigidTransform::Translation(Eigen::Vector3d(spec.bay, 0, 0)),
                                                       RigidTransform::Translation(Eigen::Vector3d(-spec.bay, 0, 0))};
  std::vector<RSymmetry> sym;
  for (const auto& t : transformations) sym.push_back(*solver->Compute(t));
  std::vector<TransformationOperations> ops(2);
  Grids out;
  int site = 0;
  for (int t = 0; t < 2; ++t) {
    ops[t].transformation = t;
    ops[t].inverse = 1 - t;
    auto found = FindElementaryDockingSites(*g, transformations[t], sym[t], sym[1 - t]);
    EXPECT_TRUE(found.ok());
    for (const auto& op : found->operations) {
      if (op.type == ShapeOperationType::kInsert) ops[t].insert_sites.push_back(site), ++out.inserts;
      if (op.type == ShapeOperationType::kDelete) {
        ops[t].delete_sites.push_back(site), ++out.deletes;
        ops[t].delete_secondary_dockers.push_back(op.secondary_docker);
      }
      ++site;
    }
  }
  auto grids = FindOneGrids(*solver, transformations, {&sym[0], &sym[1]}, ops, options);
  EXPECT_TRUE(grids.ok()) << grids.status().ToString();
  out.grids = std::move(*grids);
  return out;
}

TEST(FindOneGridsTest, DualInsertAndDeleteMakeOneGridCountingTheCopies) {
  for (int count : {2, 4, 6}) {
    const Grids g = FindGrids({.count = count});
    EXPECT_EQ(g.inserts, 2u);
    EXPECT_EQ(g.deletes, 2u);
    ASSERT_EQ(g.grids.size(), 1u) << count;  // the grid of the inverse is the same grid
    EXPECT_EQ(g.grids[0].k, 1);
    EXPECT_EQ(g.grids[0].generators, std::vector<int>{0});
    EXPECT_EQ(g.grids[0].counts, std::vector<int>{count});
  }
}

TEST(FindOneGridsTest, TheCountStopsAtTheFirstDifferentCopy) {
  WindowWallSpec spec;
  spec.widths = {0.4, 0.4, 0.4, 0.2, 0.4};  // A A A B A
  const Grids g = FindGrids(spec);
  ASSERT_EQ(g.grids.size(), 1u);
  EXPECT_EQ(g.grids[0].counts, std::vector<int>{3});
  // A bound on the count is honoured.
  const Grids capped = FindGrids({}, {.max_count = 2});
  ASSERT_EQ(capped.grids.size(), 1u);
  EXPECT_EQ(capped.grids[0].counts, std::vector<int>{2});
}

TEST(FindOneGridsTest, NoDualPairNoGridAndBadOptionsAreRefused) {
  const TriangleMesh mesh = WindowWall({.count = 2});
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = 0.01});
  ASSERT_TRUE(g.ok());
  auto solver = RSymmetrySolver::Create(*g, {.r = 0.04});
  ASSERT_TRUE(solver.ok());
  std::vector<TransformationOperations> only_inserts(1);
  only_inserts[0].insert_sites = {0};
  auto none = FindOneGrids(*solver, {RigidTransform()}, {nullptr}, only_inserts, {});
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  EXPECT_EQ(FindOneGrids(*solver, {}, {}, {}, {.feature_fraction = 0}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(FindOneGrids(*solver, {}, {}, {}, {.max_count = 1}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
