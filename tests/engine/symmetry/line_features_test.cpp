// GraphAdjacency: the feature graph's edges as symmetric adjacency lists.
#include "engine/symmetry/line_features.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(GraphAdjacencyTest, EveryEdgeIsListedAtBothEnds) {
  FeatureGraph graph;
  graph.edges = {{0, 1}, {1, 2}, {0, 3}};
  const auto adj = GraphAdjacency(graph, 4);
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_EQ(adj[0], (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(adj[1], (std::vector<std::uint32_t>{0, 2}));
  EXPECT_EQ(adj[2], (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(adj[3], (std::vector<std::uint32_t>{0}));
}

TEST(GraphAdjacencyTest, EdgesBeyondTheSamplesAreIgnored) {
  FeatureGraph graph;
  graph.edges = {{0, 1}, {1, 5}, {0, 7}};
  const auto adj = GraphAdjacency(graph, 2);
  ASSERT_EQ(adj.size(), 2u);
  EXPECT_EQ(adj[0], (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(adj[1], (std::vector<std::uint32_t>{0}));
}

TEST(GraphAdjacencyTest, NoSamplesNoLists) { EXPECT_TRUE(GraphAdjacency(FeatureGraph{}, 0).empty()); }

}  // namespace
}  // namespace symscan
