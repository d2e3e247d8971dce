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
  Status Validate() const;
};

struct JobOutcome {
  JobKind kind = JobKind::kDetect;
  FeaturesOutputInfo info;
  std::optional<DetectResult> detect;      // kind == kDetect
  std::optional<FeaturesResult> features;  // kind == kFeatures
};

// Errors: the reader's (NOT_FOUND, INVALID_ARGUMENT, DATA_LOSS, RESOURCE_EXHAUSTED, ...),
// INVALID_ARGUMENT for a scan without usable points, the pipeline's (FAILED_PRECONDITION for
// too few points, CANCELLED when `progress` was stopped), and the writers'. On any error
// `out_dir` may hold a partial output; callers that need all-or-nothing write to a
// temporary directory and rename it.
StatusOr<JobOutcome> RunJob(const std::string& input_path, const JobSpec& spec, const std::string& out_dir,
                            Progress& progress = NullProgress());

}  // namespace symscan
