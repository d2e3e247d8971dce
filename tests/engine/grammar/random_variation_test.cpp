#include "engine/grammar/random_variation.h"

#include <gtest/gtest.h>

#include <optional>
#include <set>

#include "engine/grammar/check_r_similarity.h"
#include "tests/support/window_wall_grammar.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

using Exemplar = testing::WindowWallGrammar;

Exemplar Build(const WindowWallSpec& spec) {
  auto e = testing::BuildWindowWallGrammar(spec);
  EXPECT_TRUE(e.ok()) << e.status().ToString();
  return std::move(*e);
}

double Width(const TriangleMesh& m) { return testing::MeshWidthX(m); }

// A row of 7 windows: the inserts and deletes at the two ends are independent, so a variant may
// grow or shrink the row at both ends. Every variant is r-similar to the exemplar, and its width
// is the exemplar's plus one bay per insert and minus one per delete.
TEST(RandomVariationTest, VariantsOfAWindowRowAreRSimilarAndSizedByTheirOperations) {
  WindowWallSpec spec;
  spec.count = 7;
  const Exemplar e = Build(spec);
  ASSERT_FALSE(e.grammar.sites.empty());
  std::size_t two_or_more = 0;
  std::set<std::vector<int>> distinct;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    auto v = RandomVariation(e.exemplar, *e.geometry, e.grammar, {.seed = seed});
    ASSERT_TRUE(v.ok()) << v.status().ToString();
    ASSERT_FALSE(v->sites.empty()) << seed;
    two_or_more += v->sites.size() >= 2;
    distinct.insert(v->sites);
    int delta = 0;
    for (int id : v->sites) {
      const ShapeOperationType type = e.grammar.sites[static_cast<std::size_t>(id)].type;
      delta += type == ShapeOperationType::kInsert ? 1 : type == ShapeOperationType::kDelete ? -1 : 0;
    }
    EXPECT_NEAR(Width(v->mesh), (spec.count + delta) * spec.bay, 0.01) << "seed " << seed;
    auto g = MeshVoxelGeometry::Build(v->mesh, {.voxel_size = e.r / 4});
    ASSERT_TRUE(g.ok());
    auto report = CheckRSimilarity(*e.geometry, *g, {.r = e.r, .max_samples = 1500});
    ASSERT_TRUE(report.ok());
    EXPECT_EQ(report->passed, report->samples) << "seed " << seed << ": " << report->failed_points.size() << " failing";
  }
  EXPECT_GT(two_or_more, 0u);
  EXPECT_GT(distinct.size(), 1u);
}

TEST(RandomVariationTest, TheSameSeedGivesTheSameVariant) {
  const Exemplar e = Build({});
  auto a = RandomVariation(e.exemplar, *e.geometry, e.grammar, {.seed = 4});
  auto b = RandomVariation(e.exemplar, *e.geometry, e.grammar, {.seed = 4});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->sites, b->sites);
  EXPECT_EQ(a->mesh.faces.size(), b->mesh.faces.size());
  // One operation at most: the variant is that site's ApplyShapeOperation product.
  auto one = RandomVariation(e.exemplar, *e.geometry, e.grammar, {.seed = 4, .max_operations = 1});
  ASSERT_TRUE(one.ok());
  ASSERT_EQ(one->sites.size(), 1u);
  const GrammarDockingSite& site = e.grammar.sites[static_cast<std::size_t>(one->sites[0])];
  auto single = ApplyShapeOperation(e.exemplar, *e.geometry, site, e.grammar.transformations[site.transformation]);
  ASSERT_TRUE(single.ok());
  EXPECT_EQ(one->mesh.faces.size(), single->faces.size());
}

TEST(RandomVariationTest, AGrammarWithoutSitesGivesTheExemplar) {
  const Exemplar e = Build({});
  ShapeGrammar empty;
  auto v = RandomVariation(e.exemplar, *e.geometry, empty, {});
  ASSERT_TRUE(v.ok());
  EXPECT_TRUE(v->sites.empty());
  EXPECT_EQ(v->mesh.faces.size(), e.exemplar.faces.size());
}

TEST(RandomVariationTest, BadOptionsAndSitesAreNamed) {
  const Exemplar e = Build({});
  EXPECT_EQ(RandomVariation(e.exemplar, *e.geometry, e.grammar, {.max_operations = 0}).status().message(),
            "VariationOptions.max_operations must be >= 1");
  EXPECT_EQ(RandomVariation(e.exemplar, *e.geometry, e.grammar, {.max_failures = 0}).status().message(),
            "VariationOptions.max_failures must be >= 1");
  ShapeGrammar broken = e.grammar;
  broken.sites[0].transformation = 99;
  EXPECT_EQ(RandomVariation(e.exemplar, *e.geometry, broken, {}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
