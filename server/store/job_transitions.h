// The state machine of a job record, shared by every JobStore: each store loads the record
// inside its transaction, applies one of these, and saves it. Keeping the rules here means
// SQLite and PostgreSQL cannot drift apart.
#pragma once

#include <cstdint>
#include <string>

#include "engine/core/status.h"
#include "symscan/v1/symscan.pb.h"

namespace symscan::server {

bool IsFinishedState(v1::JobState state);

// QUEUED -> RUNNING: start time, attempts + 1 (the new fencing token), progress reset.
void ApplyClaim(v1::Job& job, std::int64_t now_ms);

// OK when `attempt` holds the running job; FAILED_PRECONDITION when the job is not running,
// ABORTED when another attempt holds it. Both mean: this worker lost the job.
Status CheckAttempt(const v1::Job& job, int attempt);

// RUNNING -> QUEUED, progress reset.
void ApplyRequeue(v1::Job& job);

// RUNNING -> `state` (final). INVALID_ARGUMENT when `state` is not final.
Status ApplyFinish(v1::Job& job, v1::JobState state, const v1::JobError& error, std::int64_t now_ms);

// QUEUED -> CANCELLED at once; RUNNING -> cancel_requested. FAILED_PRECONDITION when finished.
Status ApplyCancel(v1::Job& job, std::int64_t now_ms);

// A RUNNING job whose worker is gone: CANCELLED if a cancel was requested (returns false),
// else back to QUEUED (returns true). `why` ends the cancel message.
bool ApplyRecover(v1::Job& job, std::int64_t now_ms, const std::string& why);

// ListJobs' arguments checked: page_size in [1, 1000], and the sequence number a page token
// (the last sequence number of the previous page, or empty) continues after.
StatusOr<std::int64_t> PageStart(int page_size, const std::string& page_token);

// Wall-clock milliseconds, for the end time of a job a requeue turns into a cancel.
std::int64_t NowMsForRequeue();

}  // namespace symscan::server
