// ExtractBases: local coordinate frames from pairs of line clusters (thesis 4.2.2, Fig. 4.5).
//
// For every graph edge joining two clusters that both have at least `min_cluster_segments`
// samples and whose union is non-slippable (their slippable motions differ by more than
// `min_motion_angle_deg`), one base per ordered pair: (A, B) and (B, A), so that mirror
// symmetries map a base onto a swapped one. Each cluster pair is used once, through its
// closest connecting edge. The frame's origin is the implicit corner (closest point of the two
// tangent lines); axis 1 follows line A away from the corner, axis 2 the part of line B's
// direction orthogonal to it, axis 3 = +-(axis1 x axis2) on the side of the surface normal.
// Frames therefore have either handedness; the swapped base has the opposite one.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/analysis/line_sample.h"
#include "engine/matching/feature_graph.h"

namespace symscan {

struct BaseOptions {
  std::size_t min_cluster_segments = 4;  // thesis 4.2.2: "at least 4-8"; >= 1
  double min_motion_angle_deg = 20;      // union non-slippable threshold; (0, 90]
  // Bases are corners of *nearby* lines (thesis 4.2.2): graph edges longer than this (input
  // units) form no base. Unset = no limit; the pipeline sets 6 eps_feat.
  std::optional<double> max_pair_distance = std::nullopt;
  // Beyond the thesis: a cluster with fewer than `far_partners` non-parallel partners within
  // max_pair_distance also pairs with its nearest ones up to `far_pair_distance` (on scans
  // the samples near a window's corners are often missing, which leaves its edges without a
  // nearby partner). Unset or far_partners = 0: off; the pipeline sets 2 x max_pair_distance.
  std::optional<double> far_pair_distance = std::nullopt;
  int far_partners = 2;  // >= 0
  Status Validate() const;
};

struct BaseDescriptor {
  float curvature_a = 0;          // line curvature of cluster A (1/length)
  float curvature_b = 0;
  float surface_curvature = 0;    // mean surface curvature of both clusters' samples
  float angle = 0;                // angle between the two lines in radians, in [0, pi/2]
  bool both_straight = false;     // when true `angle` is part of the descriptor (thesis 4.3.1)
  // Beyond the thesis: the surface normals of line A's and line B's connecting samples in the
  // base's frame (rigid motions and reflections leave them unchanged). Compared only when
  // BaseMatchOptions::normal_tolerance is set (exact mesh lines).
  Eigen::Vector3f normal_a = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal_b = Eigen::Vector3f::Zero();
};

struct Base {
  std::uint32_t cluster_a = 0, cluster_b = 0;
  std::uint32_t sample_a = 0, sample_b = 0;  // the connecting edge's samples
  Eigen::Vector3f corner = Eigen::Vector3f::Zero();
  Eigen::Matrix3f frame = Eigen::Matrix3f::Identity();  // columns: axis 1, 2, 3
  BaseDescriptor descriptor;
};

StatusOr<std::vector<Base>> ExtractBases(const std::vector<LineSample>& samples, const FeatureGraph& graph,
                                         const BaseOptions& options = {});

}  // namespace symscan
