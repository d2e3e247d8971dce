// BuildFeatureGraph: the neighbourhood graph of line samples and its line clusters
// (thesis 4.2.2).
//
// Every sample connects to its k nearest samples (k = 100), but to at most one sample per
// circular arc (on its own arc: `own_arc_links` on each side), so different lines connect even when
// farther away while samples of one line form a chain. Line clusters are the connected runs of
// samples lying on the same circular arc (straight lines are arcs of curvature 0); "same arc"
// uses eps_res as the distance tolerance (thesis 4.7.5).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/analysis/line_sample.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"

namespace symscan {

struct FeatureGraphOptions {
  int k_neighbors = 100;          // thesis 4.2.2; [2, 1000]
  double distance_tolerance = 0;  // same-arc distance tolerance (input units); > 0; eps_res
  double angle_tolerance_deg = 20;// same-arc tangent tolerance; (0, 90)
  // Connections to samples on a sample's own arc, per side. The thesis' chain (1) breaks a
  // line into pieces at every sample whose normal or curvature is off (on scans, common at
  // creases); 2 lets the chain step over a single such sample. [1, 10].
  int own_arc_links = 2;
  double curvature_tolerance = 0; // same-arc |kappa_a - kappa_b| tolerance (1/length); > 0; 0.1/eps_feat
  // Samples both flatter than this (1/length) are compared as straight lines: on scans, noise
  // gives straight edges small spurious curvatures that would otherwise split them into
  // one-sample clusters. 0 = off (default: it also merges polygon edges meeting at shallow
  // corners, which costs more on objects than it gains on facades). >= 0.
  double straight_model_curvature = 0;
  // Line clusters are *runs*: samples further apart than this (input units) are not joined even
  // when collinear (the sills of a row of windows stay separate clusters). 0 = unlimited
  // (default). >= 0.
  double max_cluster_gap = 0;
  Status Validate() const;
};

struct LineCluster {
  std::vector<std::uint32_t> members;  // sample indices, ascending
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f tangent = Eigen::Vector3f::UnitX();  // mean tangent (unit)
  float line_curvature = 0;     // mean
  float surface_curvature = 0;  // mean
};

struct FeatureGraph {
  // Undirected edges (a < b), sorted.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::uint32_t> cluster_of;  // per sample
  std::vector<LineCluster> clusters;
};

// True when b lies on the circular arc (or line) through a, within the tolerances.
bool OnSameArc(const LineSample& a, const LineSample& b, const FeatureGraphOptions& options);

StatusOr<FeatureGraph> BuildFeatureGraph(const std::vector<LineSample>& samples, const FeatureGraphOptions& options,
                                         Progress& progress = NullProgress());

}  // namespace symscan
