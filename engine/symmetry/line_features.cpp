#include "engine/symmetry/line_features.h"

namespace symscan {

std::vector<std::vector<std::uint32_t>> GraphAdjacency(const FeatureGraph& graph, std::size_t samples) {
  std::vector<std::vector<std::uint32_t>> adj(samples);
  for (const auto& [a, b] : graph.edges) {
    if (a >= samples || b >= samples) continue;
    adj[a].push_back(b);
    adj[b].push_back(a);
  }
  return adj;
}

}  // namespace symscan
