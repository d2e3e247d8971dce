// A finished engine job (run_job.h) -> the StoredResult the service streams results from.
#pragma once

#include <string>

#include "engine/pipeline/run_job.h"
#include "symscan/v1/stored_result.pb.h"

namespace symscan::server {

// `out_dir` is the engine's output directory of the job (already written); its files are
// listed with size and sha256, JSON documents first.
StatusOr<v1::StoredResult> BuildStoredResult(const JobOutcome& outcome, const v1::Job& job, const std::string& out_dir);

}  // namespace symscan::server
