// JobStore: the durable state of the service (jobs and uploads). Every method is one
// transaction; a successful return means the change is on disk. Implementations must be
// thread-safe. Nothing here is SQLite-specific: a shared PostgreSQL store for several
// replicas implements the same interface.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/status.h"
#include "symscan/v1/symscan.pb.h"

namespace symscan::server {

struct UploadRecord {
  std::string id;
  std::string file_name;
  std::uint64_t total_size = 0;
  std::uint64_t committed = 0;   // bytes fsynced to the upload's data file
  bool complete = false;         // sha256 verified
  std::string sha256;            // set when complete
  std::int64_t create_time_ms = 0;
};

struct JobPage {
  std::vector<v1::Job> jobs;
  std::string next_page_token;  // empty = last page
};

struct CreateJobResult {
  v1::Job job;
  bool created = false;  // false: an existing job with the same idempotency key
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Inserts `job` (id, input, parameters, priority, create time already set) as QUEUED,
  // unless a job with the same non-empty idempotency key exists (returned instead).
  // RESOURCE_EXHAUSTED when `max_queued` jobs are already queued.
  virtual StatusOr<CreateJobResult> CreateJob(v1::Job job, std::size_t max_queued) = 0;
  virtual StatusOr<v1::Job> GetJob(const std::string& id) = 0;
  // In submission order; `state` UNSPECIFIED = all. page_size in [1, 1000].
  virtual StatusOr<JobPage> ListJobs(v1::JobState state, int page_size, const std::string& page_token) = 0;
  // Atomically moves the best queued job (highest priority, then oldest) to RUNNING.
  virtual StatusOr<std::optional<v1::Job>> ClaimNextJob(std::int64_t now_ms) = 0;
  virtual Status UpdateProgress(const std::string& id, const std::string& stage, int percent) = 0;
  // RUNNING -> SUCCEEDED / FAILED / CANCELLED. FAILED_PRECONDITION if the job is not running.
  virtual StatusOr<v1::Job> FinishJob(const std::string& id, v1::JobState state, const v1::JobError& error,
                                      std::int64_t now_ms) = 0;
  // QUEUED -> CANCELLED at once; RUNNING -> cancel_requested (the worker finishes it).
  // FAILED_PRECONDITION for a finished job.
  virtual StatusOr<v1::Job> CancelJob(const std::string& id, std::int64_t now_ms) = 0;
  // RUNNING -> QUEUED (shutdown before the job could finish).
  virtual Status RequeueJob(const std::string& id) = 0;
  // At startup: every RUNNING job (its process died) goes back to QUEUED, or to CANCELLED if
  // a cancel was requested. Returns the ids requeued.
  virtual StatusOr<std::vector<std::string>> RecoverInterruptedJobs(std::int64_t now_ms) = 0;
  // FAILED_PRECONDITION while running (cancel it first).
  virtual Status DeleteJob(const std::string& id) = 0;
  // Finished jobs that ended before `before_ms` (retention).
  virtual StatusOr<std::vector<std::string>> ListFinishedBefore(std::int64_t before_ms) = 0;
  virtual StatusOr<std::size_t> CountJobs(v1::JobState state) = 0;

  virtual Status CreateUpload(const UploadRecord& upload) = 0;
  virtual StatusOr<UploadRecord> GetUpload(const std::string& id) = 0;
  virtual Status SetUploadCommitted(const std::string& id, std::uint64_t committed) = 0;
  virtual Status CompleteUpload(const std::string& id, const std::string& sha256) = 0;
  // Atomically deletes the upload's record if it was created before `before_ms` and no
  // QUEUED or RUNNING job uses it; returns whether it did (retention).
  virtual StatusOr<bool> DeleteUploadIfUnused(const std::string& id, std::int64_t before_ms) = 0;
  // Ids of uploads created before `before_ms`.
  virtual StatusOr<std::vector<std::string>> ListUploadsBefore(std::int64_t before_ms) = 0;
};

}  // namespace symscan::server
