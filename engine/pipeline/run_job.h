// RunJob: one whole symscan job from a scan file to its output directory: read (with the
// read options), check that usable points remain, run `features` or `detect`, write the
// output contract (features_output.h / detect_output.h). The CLI's local commands and the
// server's workers both call this, so a job gives the same files either way.
#pragma once

#include <optional>
#include <string>

#include "engine/core/progress.h"
#include "engine/core/status.h"
#include "engine/io/scan_data.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/features_output.h"
#include "engine/pipeline/merge_tile_detections.h"
#include "engine/pipeline/plan_tiles.h"

namespace symscan {

enum class JobKind {
  kDetect,    // symscan detect
  kFeatures,  // symscan features
};

struct JobSpec {
  OutputFrame output_frame = OutputFrame::kInput;  // --output-frame
  JobKind kind = JobKind::kDetect;
  ReadOptions read = {};
  DetectOptions detect = {};   // a features job uses detect.features only
  // Recorded as the input's path in result.json / stats.json, and used for it in error
  // messages; empty = the path given.
  std::string input_name;
  // Tiled detection (run_tiled_job.h): tiling.size > 0 splits the scan into tiles, runs each
  // and merges them. Detect jobs on point scans only.
  TileOptions tiling = {};
  TileMergeOptions merge = {};
  // A tile's job: detection on the scan's points inside this tile's padded box only (the
  // output names the tile). Set by a tiled job for its tiles.
  std::optional<Tile> tile;
  Status Validate() const;
};

struct JobOutcome {
  JobKind kind = JobKind::kDetect;
  FeaturesOutputInfo info;
  std::optional<DetectResult> detect;      // kind == kDetect
  std::optional<FeaturesResult> features;  // kind == kFeatures
};

// With spec.tiling.size > 0 the job is tiled (run_tiled_job.h): out_dir/tiles/<k>/ holds each
// tile's output and out_dir the merged one. With spec.tile, only that tile's points are
// detected.
// Errors: the reader's (NOT_FOUND, INVALID_ARGUMENT, DATA_LOSS, RESOURCE_EXHAUSTED, ...),
// INVALID_ARGUMENT for a scan without usable points, the pipeline's (FAILED_PRECONDITION for
// too few points, CANCELLED when `progress` was stopped), and the writers'. On any error
// `out_dir` may hold a partial output; callers that need all-or-nothing write to a
// temporary directory and rename it.
StatusOr<JobOutcome> RunJob(const std::string& input_path, const JobSpec& spec, const std::string& out_dir,
                            Progress& progress = NullProgress());

// RunJob's first step: the input read with spec.read, checked to hold usable points, and
// what RunJob records about it.
struct JobInput {
  ScanData scan;
  FeaturesOutputInfo info;
};
StatusOr<JobInput> ReadJobInput(const std::string& input_path, const JobSpec& spec);

// RunJob on a scan already read (`info` says what it was read from).
StatusOr<JobOutcome> RunJobOnScan(ScanData scan, const JobSpec& spec, const std::string& out_dir, FeaturesOutputInfo info,
                                  Progress& progress = NullProgress());

// The JSON "tile" object of a tile job's result.json (run_tiled_job.h), in the frame of `info`.
Json TileJson(const Tile& tile, const Eigen::Vector3d& origin, OutputFrame frame);

}  // namespace symscan
