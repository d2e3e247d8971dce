// Proto Parameters <-> the engine's JobSpec (run_job.h). Validation happens here at
// submission (and again when the engine starts: options are validated before any work), and
// a bad field is refused with INVALID_ARGUMENT naming it as the client wrote it:
// "parameters.epsilon_res must be > 0".
#pragma once

#include "engine/pipeline/run_job.h"
#include "symscan/v1/symscan.pb.h"

namespace symscan::server {

// `max_threads` caps parameters.threads (0 or unset = the cap itself); `max_points` is the
// server's limit, which parameters.max_points may lower but not raise.
StatusOr<JobSpec> ToJobSpec(v1::JobKind kind, const v1::Parameters& parameters, int max_threads,
                            std::uint64_t max_points);

}  // namespace symscan::server
