// ReadTileDetection: a tile job's published output (result.json, labels.ply and its
// urshape_<id>.ply files, written by WriteDetectOutput for a tile, see run_job.h) read back
// as the TileDetection MergeTileDetections consumes. Transforms are taken from
// "transform_local" and points are read in the local frame of `origin` (the whole scan's,
// which the tile job shared); the tile's labels.ply must hold exactly `points.size()`
// vertices, in the order of `points` (TilePoints on the same scan).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/status.h"
#include "engine/pipeline/features_pipeline.h"
#include "engine/pipeline/merge_tile_detections.h"

namespace symscan {

struct TileDetectionFile {
  TileDetection detection;
  std::vector<Eigen::Vector3f> normals;  // per tile point (the tile's estimated normals)
  double total_seconds = 0;              // the tile job's timings_s.total
  std::vector<StageTiming> timings;      // its stages (timings_s without read and total)
  std::vector<std::string> warnings;
};

// DATA_LOSS naming the file for a missing, truncated or inconsistent output.
StatusOr<TileDetectionFile> ReadTileDetection(const std::string& dir, const Tile& tile, std::vector<std::uint32_t> points,
                                              const Eigen::Vector3d& origin);

}  // namespace symscan
