#include "engine/grammar/apply_shape_operation.h"

#include <gtest/gtest.h>

#include "engine/grammar/check_r_similarity.h"
#include "tests/support/window_wall_grammar.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

using Applied = testing::WindowWallGrammar;

Applied Grammar(const WindowWallSpec& spec) {
  auto a = testing::BuildWindowWallGrammar(spec);
  EXPECT_TRUE(a.ok()) << a.status().ToString();
  return std::move(*a);
}

double Width(const TriangleMesh& m) { return testing::MeshWidthX(m); }

RSimilarityReport Check(const Applied& a, const TriangleMesh& shape) {
  auto s = MeshVoxelGeometry::Build(shape, {.voxel_size = a.r / 4});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  auto report = CheckRSimilarity(*a.geometry, *s, {.r = a.r, .max_samples = 2000});
  EXPECT_TRUE(report.ok());
  return *report;
}

TEST(ApplyShapeOperationTest, InsertAndDeleteChangeTheRowByOneBayAndStayRSimilar) {
  const WindowWallSpec spec;
  const Applied a = Grammar(spec);
  int inserts = 0, deletes = 0;
  for (const GrammarDockingSite& site : a.grammar.sites) {
    auto result = ApplyShapeOperation(a.exemplar, *a.geometry, site, a.grammar.transformations[site.transformation]);
    ASSERT_TRUE(result.ok()) << result.status().ToString();
    const double width = Width(*result);
    if (site.type == ShapeOperationType::kInsert) {
      ++inserts;
      EXPECT_NEAR(width, (spec.count + 1) * spec.bay, 0.01) << "site " << site.id;
    }
    if (site.type == ShapeOperationType::kDelete) {
      ++deletes;
      EXPECT_NEAR(width, (spec.count - 1) * spec.bay, 0.01) << "site " << site.id;
    }
    const RSimilarityReport report = Check(a, *result);
    EXPECT_EQ(report.passed, report.samples)
        << "site " << site.id << " (" << ShapeOperationTypeName(site.type) << "): " << report.failed_points.size()
        << " failing, first at "
        << (report.failed_points.empty() ? Eigen::Vector3d::Zero() : report.failed_points[0]).transpose();
  }
  EXPECT_EQ(inserts, 2);  // under the bay and its inverse
  EXPECT_EQ(deletes, 2);
  // The same insert moved a little too far leaves a slit narrower than r between the pieces: a
  // neighbourhood the exemplar has nowhere. (A gap wider than 2r would be r-similar: two walls.)
  for (const GrammarDockingSite& site : a.grammar.sites)
    if (site.type == ShapeOperationType::kInsert) {
      const RigidTransform wrong =
          RigidTransform::Translation(Eigen::Vector3d(0.04, 0, 0)) * a.grammar.transformations[site.transformation];
      auto result = ApplyShapeOperation(a.exemplar, *a.geometry, site, wrong);
      ASSERT_TRUE(result.ok());
      EXPECT_LT(Check(a, *result).share, 1.0);
      break;
    }
}

TEST(ApplyShapeOperationTest, AReplaceSwapsTheWindowAndStaysRSimilar) {
  WindowWallSpec spec;
  spec.widths = {0.4, 0.4, 0.2, 0.4, 0.4};
  const Applied a = Grammar(spec);
  int replaces = 0;
  for (const GrammarDockingSite& site : a.grammar.sites) {
    if (site.type != ShapeOperationType::kReplace) continue;
    ++replaces;
    auto result = ApplyShapeOperation(a.exemplar, *a.geometry, site, a.grammar.transformations[site.transformation]);
    ASSERT_TRUE(result.ok());
    EXPECT_NEAR(Width(*result), spec.count * spec.bay, 0.01);
    const RSimilarityReport report = Check(a, *result);
    EXPECT_EQ(report.passed, report.samples) << "site " << site.id;
  }
  EXPECT_EQ(replaces, 4);
}

// Operations that meet are refused by name; the ends of a 7-window row are independent.
TEST(ApplyShapeOperationTest, SeveralOperationsMustBeIndependent) {
  WindowWallSpec spec;
  spec.count = 7;
  const Applied a = Grammar(spec);
  std::vector<const GrammarDockingSite*> inserts;
  for (const GrammarDockingSite& site : a.grammar.sites)
    if (site.type == ShapeOperationType::kInsert) inserts.push_back(&site);
  ASSERT_EQ(inserts.size(), 2u);
  const auto op = [&](const GrammarDockingSite* s) { return SiteOperation{s, a.grammar.transformations[s->transformation]}; };
  auto both = ApplyShapeOperations(a.exemplar, *a.geometry, {op(inserts[0]), op(inserts[1])});
  ASSERT_TRUE(both.ok()) << both.status().ToString();
  EXPECT_NEAR(Width(*both), (spec.count + 2) * spec.bay, 0.01);
  EXPECT_EQ(Check(a, *both).share, 1.0);
  const Status twice = ApplyShapeOperations(a.exemplar, *a.geometry, {op(inserts[0]), op(inserts[0])}).status();
  EXPECT_EQ(twice.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(twice.message().find("not independent"), std::string::npos) << twice.message();
  EXPECT_EQ(ApplyShapeOperations(a.exemplar, *a.geometry, {SiteOperation{}}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
