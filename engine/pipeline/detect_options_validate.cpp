#include "engine/pipeline/detect_pipeline.h"

namespace symscan {

// Every bound lives in the Validate() of the option struct that holds the setting; the
// settings a user names (CLI flags, API Parameters, result.json "parameters") are reported
// under those names, with their whole range ("max_outer must be in [1, 100000], got 0"), so a
// refusal reads the same from the CLI and the service. The upper limits keep one request from
// holding a worker for days.
Status DetectOptions::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(symmetry.Validate());
  SYMSCAN_RETURN_IF_ERROR(features.Validate());
  SYMSCAN_RETURN_IF_ERROR(global_reflections.Validate());
  return reflection_snap.Validate();
}

}  // namespace symscan
