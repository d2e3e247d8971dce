// ExtractBorderLineFeatures: line samples along the borders of a scanned surface (beyond the
// thesis, which detects lines at curvature maxima only, 4.2.1).
//
// A scan sees thin parts (a board, a slat, a letter standing proud of a plate) from one side:
// their edges are where the sampled surface ends, and the faces beyond are barely sampled, so
// the MLS window finds no crease there. A point is on a border when its neighbours, projected
// onto its tangent plane, leave an angular gap of at least `min_gap_deg` around it. Border
// points are thinned to one sample every `sample_spacing` eps_feat; each sample fits a line (a
// quadratic in its tangent plane) through the border points around it, which gives its
// position, tangent and line curvature; a fit that leaves a residual (a corner, scattered
// border points of a hole in the data) is dropped. Borders the MLS lines already hold (a
// crease that is also a silhouette) are dropped as well, so each edge is sampled once.
//
// Borders include those that only the scanner's view makes: occlusion shadows and the scan's
// extent. They pair into bases like any line; validation on the points then rejects the
// transforms they propose where the geometry does not recur (docs/stages/feature-lines.md).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/analysis/line_sample.h"
#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct BorderLineOptions {
  double epsilon_res = 0;            // sampling resolution (input units); > 0, filled in by the pipeline
  double epsilon_feat = 0;           // feature scale (input units); > 0, filled in by the pipeline
  double noise = 0;                  // scan noise std. dev. (input units), filled in by the pipeline; >= 0
  double neighborhood_res = 2.5;     // radius of the gap test, in eps_res; [1, 10]
  std::size_t min_neighbors = 6;     // a point with fewer neighbours is isolated, not a border; >= 3
  double min_gap_deg = 120;          // angular gap around a border point; [60, 300]
  // Only neighbours on the point's own sheet take part in the gap test: within
  // max(sheet_offset_res x eps_res, sheet_offset_noise x noise) of its tangent plane and with
  // normals within sheet_angle_deg of its own. A side face below the border (its estimated
  // normals are unreliable where it is one or two rows of points) projects into the gap and
  // would close it. > 0; >= 0; (0, 180].
  double sheet_offset_res = 0.75;
  double sheet_offset_noise = 3.0;
  double sheet_angle_deg = 45;
  double sample_spacing = 0.5;       // one sample per this x eps_feat of border; (0, 2]
  double fit_radius = 1.0;           // border points within this x eps_feat fit a sample's line; [0.25, 4]
  std::size_t min_fit_points = 5;    // fewer border points there: no sample; >= 3
  double max_fit_residual = 0.5;     // RMS off the fitted line, in eps_res; above: a corner, dropped; > 0
  double max_line_curvature = 0.5;   // arcs tighter than this / eps_feat are dropped; > 0
  double straight_curvature = 0.1;   // arcs flatter than this / eps_feat are straight; >= 0
  // Only borders where the surface turns away count: at least `min_beyond_points` points within
  // beyond_radius x eps_feat lie more than beyond_offset_res x eps_res below the tangent plane
  // (against the normal), on the gap's side. 0 = every border (shadows and the scan's extent too).
  std::size_t min_beyond_points = 3;
  double beyond_radius = 1.0;        // (0, 4]
  double beyond_offset_res = 2.0;    // >= 0
  double exclusion = 0.5;            // dropped within this x eps_feat of an MLS sample; >= 0
  double curvature_window = 1.0;     // surface curvature is measured with sigma = this x eps_feat
  std::uint64_t seed = 1;            // order of the thinning
  Status Validate() const;
};

struct BorderLineResult {
  std::vector<LineSample> samples;
  std::size_t kept = 0;              // samples.size() when it was made
  std::size_t border_points = 0;     // points that passed the gap test and turn away
  std::size_t view_border_points = 0;  // passed the gap test only (shadows, the scan's extent)
  std::size_t candidates = 0;        // thinned border points
  std::size_t rejected_few_points = 0;
  std::size_t rejected_residual = 0;
  std::size_t rejected_tight_arc = 0;
  std::size_t rejected_near_line = 0;  // an MLS sample was already there
};

// `cloud` must have normals. `existing` are the MLS samples of the same cloud.
StatusOr<BorderLineResult> ExtractBorderLineFeatures(const PointCloud& cloud, const KdTree& tree,
                                                     const std::vector<LineSample>& existing,
                                                     const BorderLineOptions& options,
                                                     Progress& progress = NullProgress());

}  // namespace symscan
