#include "engine/grammar/resize_grid.h"

#include <gtest/gtest.h>

#include "engine/grammar/check_r_similarity.h"
#include "tests/support/window_wall_grammar.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

double Width(const TriangleMesh& m) { return testing::MeshWidthX(m); }

struct Row {
  WindowWallSpec spec;
  TriangleMesh mesh;
  double r = 0;
  GridResizeOptions options;
  RigidTransform bay;
  explicit Row(int count) {
    spec.count = count;
    mesh = WindowWall(spec);
    r = DefaultSimilarityRadius(mesh);
    options.grammar.symmetry.r = r;
    options.voxel_size = r / 4;
    bay = RigidTransform::Translation(Eigen::Vector3d(spec.bay, 0, 0));
  }
  RSimilarityReport Check(const TriangleMesh& shape) const {
    auto e = MeshVoxelGeometry::Build(mesh, {.voxel_size = r / 4});
    auto s = MeshVoxelGeometry::Build(shape, {.voxel_size = r / 4});
    EXPECT_TRUE(e.ok() && s.ok());
    auto report = CheckRSimilarity(*e, *s, {.r = r, .max_samples = 1500});
    EXPECT_TRUE(report.ok());
    return *report;
  }
};

// A row of 5 windows resized by one bay either way: exactly that many bays, every
// neighbourhood one the exemplar has.
TEST(ResizeGridTest, ARowOfWindowsGrowsAndShrinksByOneAndStaysRSimilar) {
  const Row row(5);
  for (const int wanted : {6, 4}) {
    auto resized = ResizeOneGrid(row.mesh, row.bay, 5, wanted, row.options);
    ASSERT_TRUE(resized.ok()) << resized.status().ToString();
    EXPECT_EQ(resized->steps, 1);
    EXPECT_NEAR(Width(resized->mesh), wanted * row.spec.bay, 0.01) << wanted;
    const RSimilarityReport report = row.Check(resized->mesh);
    EXPECT_EQ(report.passed, report.samples) << wanted << ": " << report.failed_points.size() << " failing";
  }
  auto same = ResizeOneGrid(row.mesh, row.bay, 5, 5, row.options);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->steps, 0);
  EXPECT_EQ(same->mesh.faces.size(), row.mesh.faces.size());
}

// Several steps reach exactly the wanted count. Each step cuts the product of the one before,
// whose seams lie on voxel boundaries, and a few neighbourhoods there do not join as in the
// exemplar (docs/stages/grammar.md, limitations): the share is printed, and most pass.
TEST(ResizeGridTest, SeveralStepsReachTheWantedCount) {
  const Row row(5);
  for (const int wanted : {8, 3}) {
    auto resized = ResizeOneGrid(row.mesh, row.bay, 5, wanted, row.options);
    ASSERT_TRUE(resized.ok()) << resized.status().ToString();
    EXPECT_EQ(resized->steps, std::abs(wanted - 5));
    EXPECT_NEAR(Width(resized->mesh), wanted * row.spec.bay, 0.01) << wanted;
    const RSimilarityReport report = row.Check(resized->mesh);
    std::printf("5 -> %d windows: r-similar on %zu of %zu samples\n", wanted, report.passed, report.samples);
    EXPECT_GT(report.share, 0.9) << wanted;
  }
}

TEST(ResizeGridTest, ArgumentsAndMissingOperationsAreNamed) {
  const Row row(3);
  EXPECT_EQ(ResizeOneGrid(row.mesh, row.bay, 3, 0, row.options).status().message(),
            "ResizeOneGrid: the wanted count must be >= 1");
  EXPECT_EQ(ResizeOneGrid(row.mesh, row.bay, 0, 2, row.options).status().message(),
            "ResizeOneGrid: the grid's count must be >= 1");
  GridResizeOptions few = row.options;
  few.max_steps = 2;
  EXPECT_EQ(ResizeOneGrid(row.mesh, row.bay, 3, 9, few).status().code(), StatusCode::kInvalidArgument);
  GridResizeOptions no_voxel = row.options;
  no_voxel.voxel_size = 0;
  EXPECT_EQ(ResizeOneGrid(row.mesh, row.bay, 3, 4, no_voxel).status().message(),
            "GridResizeOptions.voxel_size must be > 0");
  // A generator that is no symmetry of the row (a bay and a half) gives no operation to apply.
  const RigidTransform wrong = RigidTransform::Translation(Eigen::Vector3d(1.5 * row.spec.bay, 0, 0));
  const Status s = ResizeOneGrid(row.mesh, wrong, 3, 4, row.options).status();
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition) << s.ToString();
  EXPECT_NE(s.message().find("at count 3"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace symscan
