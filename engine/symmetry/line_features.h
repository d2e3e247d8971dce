// LineFeatures: the read-only view of a features result that the symmetry stages work on
// (line samples, their graph and bases, plus the scales they were extracted at).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "engine/analysis/line_sample.h"
#include "engine/matching/bases.h"
#include "engine/matching/feature_graph.h"

namespace symscan {

struct LineFeatures {
  const std::vector<LineSample>& lines;
  const FeatureGraph& graph;
  const std::vector<Base>& bases;
  double epsilon_res = 0;
  double epsilon_feat = 0;
  double model_size = 0;  // bounding-box diagonal of the scan (input units)
  // The lines are a mesh's exact crease, border and intersection lines (thesis 5.2.1), not MLS
  // estimates: a base's frame and corner are exact, so the analytic alignment of two bases that
  // correspond is already the transformation and the inner loop refines only what matched
  // (RanSaC inner loop, exact path).
  bool exact = false;
  // Meshes: per scan point, the mesh piece it lies on (MeshParts); empty for scans.
  std::span<const std::int32_t> parts = {};
};

// Adjacency lists of the feature graph (symmetric).
std::vector<std::vector<std::uint32_t>> GraphAdjacency(const FeatureGraph& graph, std::size_t samples);

}  // namespace symscan
