#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "engine/pipeline/detect_pipeline.h"

namespace symscan {
namespace {

Status CheckRange(const char* name, std::int64_t value, std::int64_t min, std::int64_t max) {
  if (value >= min && value <= max) return Status::Ok();
  return InvalidArgumentError(std::string(name) + " must be in [" + std::to_string(min) + ", " + std::to_string(max) +
                              "], got " + std::to_string(value));
}

}  // namespace

// The settings a user names (CLI flags, API Parameters, result.json "parameters") are checked
// first, each with its whole range, so that a refusal reads the same from the CLI and the
// service. The upper limits keep one request from holding a worker for days; the option
// structs' own Validate() then check everything else.
Status DetectOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(CheckRange("max_outer", symmetry.max_outer, 1, 100000));
  if (symmetry.min_points < 1) return InvalidArgumentError("min_points must be >= 1, got 0");
  SYMSCAN_RETURN_IF_ERROR(CheckRange("max_failed_rounds", symmetry.max_failed_rounds, 1, 1000));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("inner_trials", symmetry.inner.trials, 1, 100000));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("candidates", symmetry.candidates.candidates, 1, 1000));
  SYMSCAN_RETURN_IF_ERROR(CheckRange("lattice_rounds", symmetry.lattice.rounds, 0, 1000));
  if (const double score = symmetry.inner.min_match_score; !(score >= 0) || !std::isfinite(score)) {
    std::ostringstream got;
    got << score;
    return InvalidArgumentError("min_match_score must be a finite value >= 0, got " + got.str());
  }
  SYMSCAN_RETURN_IF_ERROR(features.Validate());
  SYMSCAN_RETURN_IF_ERROR(global_reflections.Validate());
  return symmetry.Validate();
}

}  // namespace symscan
