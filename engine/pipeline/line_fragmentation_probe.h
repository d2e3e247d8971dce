// Line fragmentation probe (beyond the thesis): whether MLS line extraction with given settings
// would leave a noisy scan's feature lines in pieces, decided on a sample of the scan.
//
// The features pipeline extracts lines with the thesis settings and, on a noisy scan whose lines
// came out in pieces (fewer than 2 samples per cluster), extracts them again with the noisy-scan
// settings; the first extraction and its normal smoothing are then thrown away. The probe runs
// the same smoothing, extraction and clustering on the points of a seeded `fraction` of cubic
// blocks `block_feat` x eps_feat wide (plus a margin that holds every neighbourhood the
// extraction reads), keeps the line samples inside those blocks, and reports samples and
// clusters. Lines cut at a block face add a cluster each: at the default block size a small
// share of the clusters, far less than the difference between whole and fragmented lines
// (docs/stages/feature-lines.md).
#pragma once

#include <cstdint>

#include "engine/analysis/mls_line_features.h"
#include "engine/core/point_cloud.h"
#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/matching/feature_graph.h"
#include "engine/spatial/kd_tree.h"

namespace symscan {

struct LineProbeOptions {
  double block_feat = 40;       // block side in eps_feat; >= 5
  double fraction = 0.25;       // share of the blocks probed; (0, 1]
  double smoothing_sigma = 0;   // normal smoothing before extraction (input units); > 0
  int smoothing_neighbors = 32; // [4, 1000]
  double smoothing_max_angle = 90;  // NormalSmoothingOptions::max_angle_deg; (0, 90]
  MlsLineOptions lines = {};    // epsilon_feat set
  FeatureGraphOptions graph = {};
  std::uint64_t seed = 1;       // which blocks
  Status Validate() const;
};

struct LineProbeResult {
  std::size_t probed_points = 0;   // points inside the probed blocks
  std::size_t samples = 0;         // line samples inside the probed blocks
  std::size_t clusters = 0;        // clusters of those samples
};

// `cloud` needs normals (oriented as the pipeline's).
StatusOr<LineProbeResult> ProbeLineFragmentation(const PointCloud& cloud, const LineProbeOptions& options,
                                                 Progress& progress = NullProgress());

}  // namespace symscan
