#include "engine/grammar/extract_grammar.h"

#include <gtest/gtest.h>

#include "tests/support/window_wall.h"

namespace symscan {
namespace {

using testing::WindowWall;
using testing::WindowWallSpec;

struct Extracted {
  MeshVoxelGeometry geometry;
  ShapeGrammar grammar;
};

Extracted Extract(const WindowWallSpec& spec, const std::vector<RigidTransform>& candidates) {
  const TriangleMesh mesh = WindowWall(spec);
  const double r = DefaultSimilarityRadius(mesh);
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = r / 4});
  EXPECT_TRUE(g.ok()) << g.status().ToString();
  auto grammar = ExtractGrammar(*g, candidates, {.symmetry = {.r = r}});
  EXPECT_TRUE(grammar.ok()) << grammar.status().ToString();
  return {std::move(*g), std::move(*grammar)};
}

RigidTransform Bay(double k = 1) { return RigidTransform::Translation(Eigen::Vector3d(k, 0, 0)); }

TEST(ExtractGrammarTest, ARowOfWindowsIsAOneGridWithItsCount) {
  for (int count : {3, 5, 7}) {
    const Extracted e = Extract({.count = count}, {Bay()});
    const ShapeGrammar& g = e.grammar;
    EXPECT_EQ(g.stats.transformations, 2u);  // the bay and its inverse
    ASSERT_EQ(g.sites.size(), 4u) << count;  // an insert and a delete under each
    EXPECT_EQ(g.stats.colliding, 0u);
    ASSERT_EQ(g.grids.size(), 1u) << count;
    EXPECT_EQ(g.grids[0].k, 1);
    EXPECT_EQ(g.grids[0].counts, std::vector<int>{count});
    const RigidTransform& generator = g.transformations[g.grids[0].generators[0]];
    EXPECT_NEAR(std::fabs(generator.translation().x()), 1.0, 1e-9);
    EXPECT_EQ(g.sites[g.grids[0].insert_site].type, ShapeOperationType::kInsert);
    EXPECT_EQ(g.sites[g.grids[0].delete_site].type, ShapeOperationType::kDelete);
    EXPECT_TRUE(g.empty_reason.empty());
  }
}

TEST(ExtractGrammarTest, GridsThatRepeatASimplerOneAreOne) {
  const WindowWallSpec spec;
  // The wall is mirror-symmetric about its horizontal mid-line, so the glide (mirror after a
  // bay) acts on it as the bay does, and two bays are the bay twice.
  const RigidTransform mirror =
      RigidTransform::PlaneReflection(Eigen::Vector3d::UnitY(), spec.offset.y() + spec.height / 2);
  const Extracted e = Extract(spec, {Bay(), Bay(2), mirror * Bay(), mirror});
  ASSERT_EQ(e.grammar.grids.size(), 1u);
  const RigidTransform& generator = e.grammar.transformations[e.grammar.grids[0].generators[0]];
  EXPECT_FALSE(generator.is_reflection());
  EXPECT_NEAR(std::fabs(generator.translation().x()), spec.bay, 1e-9);
  EXPECT_EQ(e.grammar.grids[0].counts, std::vector<int>{spec.count});
  // Each of the others alone is a grid of its own.
  const Extracted two = Extract(spec, {Bay(2)});
  ASSERT_EQ(two.grammar.grids.size(), 1u);
  EXPECT_EQ(two.grammar.grids[0].counts, std::vector<int>{3});  // windows 0, 2, 4
}

TEST(ExtractGrammarTest, TheStartRuleHoldsTheTopSitesAndEachDockerItsOwn) {
  const WindowWallSpec spec;
  const Extracted e = Extract(spec, {Bay()});
  const ShapeGrammar& g = e.grammar;
  ASSERT_FALSE(g.rules.empty());
  const GrammarRule& start = g.rules[0];
  EXPECT_EQ(start.nonterminal, -1);
  // The two inserts (one at each end) are the top sites; the deletes lie inside their dockers.
  std::vector<int> top;
  for (const auto& s : g.sites)
    if (s.parent < 0) top.push_back(s.id);
  ASSERT_EQ(top.size(), 2u);
  for (int s : top) EXPECT_EQ(g.sites[s].type, ShapeOperationType::kInsert);
  for (const auto& s : g.sites)
    if (s.type == ShapeOperationType::kDelete) {
      ASSERT_GE(s.parent, 0);
      EXPECT_EQ(g.sites[s.parent].type, ShapeOperationType::kInsert);
    }
  EXPECT_EQ(start.children, top);
  // The start rule's terminal is the model outside the two dockers.
  std::size_t dockers = 0;
  for (int s : top) dockers += g.sites[s].primary_docker.size();
  EXPECT_EQ(start.terminal.size() + dockers, e.geometry.size());
  // Each insert docker's rule holds the delete site inside it.
  for (const auto& rule : g.rules)
    if (rule.site >= 0 && !rule.secondary && g.sites[rule.site].type == ShapeOperationType::kInsert) {
      ASSERT_EQ(rule.children.size(), 1u);
      EXPECT_EQ(g.sites[rule.children[0]].type, ShapeOperationType::kDelete);
    }
  // Every site has a non-terminal, and every non-terminal its sites.
  for (const auto& s : g.sites) {
    ASSERT_GE(s.nonterminal, 0);
    const auto& members = g.nonterminals[s.nonterminal];
    EXPECT_NE(std::find(members.begin(), members.end(), s.id), members.end());
  }
}

TEST(ExtractGrammarTest, ADifferentWindowGivesReplaceSitesAndShortensTheGrid) {
  WindowWallSpec spec;
  spec.widths = {0.4, 0.4, 0.2, 0.4, 0.4};
  const Extracted e = Extract(spec, {Bay()});
  std::size_t replaces = 0;
  for (const auto& s : e.grammar.sites) replaces += s.type == ShapeOperationType::kReplace;
  EXPECT_EQ(replaces, 4u);  // A over B and B over A, under the bay and its inverse
  ASSERT_EQ(e.grammar.grids.size(), 1u);
  EXPECT_EQ(e.grammar.grids[0].counts, std::vector<int>{2});  // two A in a row from either end
}

TEST(ExtractGrammarTest, NoCandidatesOrNoOperationsGiveAnEmptyGrammarWithItsReason) {
  const Extracted none = Extract({.count = 3}, {});
  EXPECT_TRUE(none.grammar.sites.empty());
  EXPECT_NE(none.grammar.empty_reason.find("no candidate"), std::string::npos);
  ASSERT_EQ(none.grammar.rules.size(), 1u);
  EXPECT_EQ(none.grammar.rules[0].terminal.size(), none.geometry.size());
  // The identity is no transformation; a far shift leaves nothing symmetric to dock at.
  const Extracted far = Extract({.count = 3}, {RigidTransform(), Bay(50)});
  EXPECT_EQ(far.grammar.stats.transformations, 2u);
  EXPECT_TRUE(far.grammar.sites.empty());
  EXPECT_FALSE(far.grammar.empty_reason.empty());
  EXPECT_TRUE(far.grammar.grids.empty());
}

TEST(ExtractGrammarTest, SameSeedSameGrammar) {
  WindowWallSpec spec;
  spec.widths = {0.4, 0.4, 0.2, 0.4, 0.4};
  const Extracted a = Extract(spec, {Bay(), Bay(2)});
  const Extracted b = Extract(spec, {Bay(), Bay(2)});
  ASSERT_EQ(a.grammar.rules.size(), b.grammar.rules.size());
  for (std::size_t i = 0; i < a.grammar.rules.size(); ++i) {
    EXPECT_EQ(a.grammar.rules[i].children, b.grammar.rules[i].children);
    EXPECT_EQ(a.grammar.rules[i].terminal, b.grammar.rules[i].terminal);
  }
}

TEST(ExtractGrammarTest, BadOptionsAreRefused) {
  const TriangleMesh mesh = WindowWall({.count = 2});
  auto g = MeshVoxelGeometry::Build(mesh, {.voxel_size = 0.02});
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(ExtractGrammar(*g, {Bay()}, {}).status().code(), StatusCode::kInvalidArgument);  // r unset
  EXPECT_EQ(ExtractGrammar(*g, {Bay()}, {.symmetry = {.r = 0.08}, .rule_trials = 0}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ExtractGrammar(*g, {Bay(), Bay(2)}, {.symmetry = {.r = 0.08}, .max_transformations = 3}).status().code(),
            StatusCode::kResourceExhausted);
  Progress stopped;
  stopped.RequestStop();
  EXPECT_EQ(ExtractGrammar(*g, {Bay()}, {.symmetry = {.r = 0.08}}, stopped).status().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace symscan
