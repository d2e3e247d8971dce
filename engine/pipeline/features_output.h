// WriteFeaturesOutput: the on-disk contract of `symscan features INPUT --out DIR`:
//   DIR/lines.ply  line samples, binary PLY: x y z (input coordinates minus origin), nx ny nz,
//                  tx ty tz (tangent), line_curvature, surface_curvature, strength, cluster
//   DIR/bases.json the bases (corner, frame, clusters, descriptor)
//   DIR/stats.json counts, origin, spacing, noise, epsilon_res and its derivation, seconds per
//                  stage, peak memory
// The directory is created if missing; every file is written atomically.
#pragma once

#include <memory>
#include <string>

#include "engine/core/status.h"
#include "engine/io/json.h"
#include "engine/pipeline/features_pipeline.h"

namespace symscan {

// The frame output files are written in. kInput: PLY positions as absolute doubles and
// result.json transforms in input coordinates, so outputs overlay the input in any viewer;
// kLocal: float32 positions relative to input.origin (smaller files), transforms in that frame.
enum class OutputFrame { kInput, kLocal };

struct FeaturesOutputInfo {
  std::string input_path;
  std::string format;
  std::size_t input_points = 0;
  std::size_t dropped_non_finite = 0;
  double read_seconds = 0;
  OutputFrame frame = OutputFrame::kInput;
  // Tiled detection (run_tiled_job.h): a tile job's "tile" object, or a merged job's "tiles"
  // object, written into result.json as given.
  std::shared_ptr<const Json> tile;
  std::shared_ptr<const Json> tiles;
};

// stats.json as a Json value (also sent over the service).
Json FeaturesStatsJson(const FeaturesResult& result, const FeaturesOutputInfo& info);

// The line fragmentation probe's counts (FeaturesResult::line_probe), for stats.json and
// result.json.
Json LineProbeJson(const FeaturesResult& result);

Status WriteFeaturesOutput(const std::string& dir, const FeaturesResult& result, const FeaturesOutputInfo& info);

}  // namespace symscan
