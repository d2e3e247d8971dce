#include "server/store/job_transitions.h"

#include <charconv>
#include <chrono>

namespace symscan::server {

bool IsFinishedState(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED || s == v1::JOB_STATE_CANCELLED;
}

void ApplyClaim(v1::Job& job, std::int64_t now_ms) {
  job.set_state(v1::JOB_STATE_RUNNING);
  job.set_start_time_ms(now_ms);
  job.set_attempts(job.attempts() + 1);
  job.set_stage("");
  job.set_percent(0);
}

Status CheckAttempt(const v1::Job& job, int attempt) {
  if (job.state() != v1::JOB_STATE_RUNNING)
    return FailedPreconditionError("job " + job.id() + " is " + v1::JobState_Name(job.state()) + ", not running (attempt " +
                                   std::to_string(attempt) + " no longer holds it)");
  if (job.attempts() != attempt)
    return AbortedError("job " + job.id() + " is held by attempt " + std::to_string(job.attempts()) + ", not attempt " +
                        std::to_string(attempt) + " (its lease expired and the job was claimed again)");
  return Status::Ok();
}

void ApplyRequeue(v1::Job& job) {
  job.set_state(v1::JOB_STATE_QUEUED);
  job.set_stage("");
  job.set_percent(0);
}

Status ApplyFinish(v1::Job& job, v1::JobState state, const v1::JobError& error, std::int64_t now_ms) {
  if (!IsFinishedState(state)) return InvalidArgumentError("FinishJob: state must be final, not " + v1::JobState_Name(state));
  job.set_state(state);
  job.set_end_time_ms(now_ms);
  if (state == v1::JOB_STATE_SUCCEEDED) {
    job.clear_error();
    job.set_percent(100);
  } else {
    *job.mutable_error() = error;
  }
  return Status::Ok();
}

Status ApplyCancel(v1::Job& job, std::int64_t now_ms) {
  if (IsFinishedState(job.state()))
    return FailedPreconditionError("job " + job.id() + " already finished (" + v1::JobState_Name(job.state()) + ")");
  if (job.state() == v1::JOB_STATE_QUEUED) {
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_end_time_ms(now_ms);
    job.mutable_error()->set_code(static_cast<int>(StatusCode::kCancelled));
    job.mutable_error()->set_message("cancelled while queued");
  } else {
    job.set_cancel_requested(true);
  }
  return Status::Ok();
}

bool ApplyRecover(v1::Job& job, std::int64_t now_ms, const std::string& why) {
  if (job.cancel_requested()) {
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_end_time_ms(now_ms);
    job.mutable_error()->set_code(static_cast<int>(StatusCode::kCancelled));
    job.mutable_error()->set_message("cancelled (" + why + ")");
    return false;
  }
  ApplyRequeue(job);
  return true;
}

StatusOr<std::int64_t> PageStart(int page_size, const std::string& page_token) {
  if (page_size < 1 || page_size > 1000) return InvalidArgumentError("page_size must be in [1, 1000]");
  std::int64_t after = 0;
  if (!page_token.empty()) {
    const auto* end = page_token.data() + page_token.size();
    auto [p, ec] = std::from_chars(page_token.data(), end, after);
    if (ec != std::errc() || p != end || after < 0) return InvalidArgumentError("page_token '" + page_token + "' is not one of ours");
  }
  return after;
}

std::int64_t NowMsForRequeue() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace symscan::server
