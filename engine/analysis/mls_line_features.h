// ExtractMlsLineFeatures: MLS line features (thesis 4.2.1).
//
// Poisson-disc seeds at radius eps_feat are projected, each along s x n (s = translational
// part of the most slippable motion v_1, n = surface normal), to the local maximum of |mean
// curvature| of a Gaussian-windowed (sigma = eps_feat) quadric fit; then the slippage is
// recomputed at the final point, giving the tangent (velocity of v_1) and the line curvature
// (|rotation| / |velocity| of v_1). Rejections (thesis): lambda_1/lambda_2 > 0.5 (slippable
// in more than one direction), moved by more than eps_feat, fewer than 40 neighbours.
// Beyond the thesis: lambda_2/lambda_6 < min_constraint_ratio also rejects (on noisy planes
// lambda_1 and lambda_2 are both noise and their ratio is random), and near-duplicate samples
// from seeds on both sides of an edge are merged.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/analysis/line_sample.h"
#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct MlsLineOptions {
  double epsilon_feat = 0;           // window sigma and seed radius (input units); > 0; 5 x eps_res
  double window_radius_sigmas = 2.0; // neighbourhood truncation, in sigmas; [1, 4]
  std::size_t min_neighbors = 40;    // thesis 4.2.1
  double max_slippage_ratio = 0.5;   // reject if lambda_1/lambda_2 above this (thesis 4.2.1); (0, 1]
  double min_constraint_ratio = 0.005;// reject if lambda_2/lambda_6 below this; [0, 1)
  double max_move = 1.0;             // reject if moved more than this x eps_feat (thesis 4.2.1); > 0
  int max_iterations = 3;            // slippage/line-search rounds per seed; >= 1
  int line_search_steps = 6;         // curvature samples per side of the seed per round; >= 2
  double min_curvature = 0.1;        // reject if |H| at the maximum < this / eps_feat; >= 0
  // Reject arcs tighter than the window can resolve: line curvature above this / eps_feat
  // (on noisy planes the most slippable motion is the in-plane rotation about p, which
  // shows up as a tiny "arc"). Beyond the thesis. > 0.
  double max_line_curvature = 0.5;
  // Arcs flatter than this / eps_feat (radius above eps_feat / this) are reported as straight:
  // a window of radius 2 eps_feat cannot resolve them. Beyond the thesis. >= 0.
  double straight_curvature = 0.1;
  double merge_radius = 0.3;         // samples closer than this x eps_feat are merged; [0, 1]
  double seed_radius = 1.0;          // Poisson-disc seed radius in eps_feat (thesis 4.2.1: 1); (0, 2]
  // A sample's normal averages its neighbours' normals, each flipped when its dot product with
  // the nearest point's normal is below this. 0 flips every one more than 90 deg away; at a
  // 90 deg crease that dot product is about 0 and its sign is noise, so noisy scans use -0.7
  // (FeaturesOptions::noisy). [-1, 0].
  double normal_flip_cos = 0.0;
  // Beyond the thesis: a seed whose window holds no slippable motion at all (it reaches a
  // corner, where two or three edges meet) is projected again with a window this many times
  // the size (sigma, radius and neighbour minimum scaled; the search range stays eps_feat),
  // which sees one edge. Lines then reach to about one (smaller) window radius of the corner,
  // and the short edges of small parts (a letter's stroke ends) keep samples. The sample's
  // surface curvature is still measured at eps_feat, as every other sample's, so base
  // descriptors compare alike. [0.25, 1]; 1 = off, the default: the extra samples near corners
  // add bases that match corners of other elements (docs/stages/feature-lines.md).
  double corner_window_scale = 1.0;
  // Beyond the thesis: lines are traced along their own continuation with that small window,
  // `trace_step` x eps_feat at a time where no sample is yet, for up to `trace_rounds` rounds
  // (each extends every line end by one step), so they run into their corners and across gaps
  // the random seeds left. 0 = off (the default, see corner_window_scale). [0, 100];
  // trace_step in (0, 2].
  int trace_rounds = 0;
  double trace_step = 0.75;
  std::uint64_t seed = 1;            // seed order for the Poisson-disc sampling
  Status Validate() const;
};

struct MlsLineResult {
  std::vector<LineSample> samples;
  std::size_t seeds = 0;
  std::size_t rejected_few_neighbors = 0;
  std::size_t rejected_slippage = 0;
  std::size_t rejected_moved = 0;
  std::size_t rejected_flat = 0;
  std::size_t rejected_tight_arc = 0;
  std::size_t merged = 0;
  std::size_t traced = 0;  // samples added by tracing line ends (MlsLineOptions::trace_rounds)
};

// `cloud` must have (oriented) normals.
StatusOr<MlsLineResult> ExtractMlsLineFeatures(const PointCloud& cloud, const KdTree& tree,
                                               const MlsLineOptions& options, Progress& progress = NullProgress());

}  // namespace symscan
