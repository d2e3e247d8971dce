// JobStore: the durable state of the service (jobs and uploads). Every method is one
// transaction; a successful return means the change is on disk. Implementations must be
// thread-safe. Two implementations: SqliteJobStore (one process, the embedded default) and
// PostgresJobStore (shared by any number of replicas).
//
// Claims are leases. ClaimNextJob moves a job to RUNNING for `owner` until
// now + lease duration and increments `attempts`; that attempt number is the claim's
// fencing token. The worker renews the lease (RenewLease) while it runs; a lease not renewed
// in time expires, and RequeueExpiredLeases (run by every replica) puts the job back in the
// queue. Every call that changes a running job names its attempt and is refused with ABORTED
// when the attempt is no longer the job's current one, so a worker that stalled past its
// lease (a paused VM, a SIGSTOP) can never publish over the attempt that replaced it.
#pragma once

#include <cstdint>
#include <functional>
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

// A claim's lease.
struct LeaseOptions {
  std::string owner;                // the claiming replica (its --replica-id)
  std::int64_t duration_ms = 30000;  // the claim holds this long without a renewal
};

struct LeaseRenewal {
  bool cancel_requested = false;  // CancelJob reached the job (possibly on another replica)
};

// What RequeueExpiredLeases / RecoverInterruptedJobs did.
struct RecoveredJobs {
  std::vector<std::string> requeued;   // back to QUEUED
  std::vector<std::string> cancelled;  // a cancel was requested: CANCELLED instead
};

// Notifications from other replicas, called on a thread of the store's own. A store that
// cannot notify (SQLite: one process, which knows already) never calls them.
struct StoreNotifications {
  std::function<void()> job_queued;                               // wake an idle worker
  std::function<void(const std::string& id)> cancel_requested;    // stop the job if it runs here
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Starts delivering notifications (PostgreSQL: LISTEN on its own connection); a later call
  // replaces the callbacks, and once it returns the old ones are never called again
  // (Subscribe({}) before destroying what they call).
  virtual void Subscribe(StoreNotifications notifications) { (void)notifications; }

  // Inserts `job` (id, input, parameters, priority, create time already set) as QUEUED,
  // unless a job with the same non-empty idempotency key exists (returned instead).
  // RESOURCE_EXHAUSTED when `max_queued` jobs are already queued (across every replica of a
  // shared store); FAILED_PRECONDITION when the job's upload no longer exists.
  virtual StatusOr<CreateJobResult> CreateJob(v1::Job job, std::size_t max_queued) = 0;
  virtual StatusOr<v1::Job> GetJob(const std::string& id) = 0;
  // In submission order; `state` UNSPECIFIED = all. page_size in [1, 1000].
  virtual StatusOr<JobPage> ListJobs(v1::JobState state, int page_size, const std::string& page_token) = 0;
  // Atomically moves the best queued job (highest priority, then oldest) to RUNNING, leased
  // to `lease.owner`; the returned job's attempts() is the claim's fencing token. Concurrent
  // claims from several replicas never return the same job.
  virtual StatusOr<std::optional<v1::Job>> ClaimNextJob(std::int64_t now_ms, const LeaseOptions& lease) = 0;
  // Claims job `id` as ClaimNextJob would, if it is QUEUED (a tiled job running one of its own
  // tiles); nothing when it is not queued (another replica claimed it, or it ended).
  virtual StatusOr<std::optional<v1::Job>> ClaimJob(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease) = 0;
  // Extends the lease of `attempt` to now + duration. ABORTED when the attempt lost the job.
  virtual StatusOr<LeaseRenewal> RenewLease(const std::string& id, int attempt, std::int64_t now_ms,
                                            std::int64_t duration_ms) = 0;
  // ABORTED when `attempt` is not the job's running attempt.
  virtual Status UpdateProgress(const std::string& id, int attempt, const std::string& stage, int percent) = 0;
  // RUNNING -> SUCCEEDED / FAILED / CANCELLED. FAILED_PRECONDITION if the job is not running;
  // ABORTED if `attempt` is not its running attempt (the fencing check of a publish).
  virtual StatusOr<v1::Job> FinishJob(const std::string& id, int attempt, v1::JobState state,
                                      const v1::JobError& error, std::int64_t now_ms) = 0;
  // QUEUED -> CANCELLED at once; RUNNING -> cancel_requested (the worker finishes it).
  // FAILED_PRECONDITION for a finished job.
  virtual StatusOr<v1::Job> CancelJob(const std::string& id, std::int64_t now_ms) = 0;
  // RUNNING -> QUEUED (shutdown before the job could finish), or CANCELLED when a cancel was
  // requested. ABORTED if `attempt` lost it.
  virtual Status RequeueJob(const std::string& id, int attempt) = 0;
  // Every RUNNING job whose lease ended before `now_ms` goes back to QUEUED, or to CANCELLED
  // if a cancel was requested.
  virtual StatusOr<RecoveredJobs> RequeueExpiredLeases(std::int64_t now_ms) = 0;
  // At startup of replica `owner`: its RUNNING jobs (the process that ran them died) and every
  // expired lease are recovered as RequeueExpiredLeases does. A store that is never shared
  // (SQLite) recovers every RUNNING job, whoever claimed it.
  virtual StatusOr<RecoveredJobs> RecoverInterruptedJobs(const std::string& owner, std::int64_t now_ms) = 0;
  // FAILED_PRECONDITION while running (cancel it first).
  virtual Status DeleteJob(const std::string& id) = 0;
  // Finished jobs that ended before `before_ms` (retention).
  virtual StatusOr<std::vector<std::string>> ListFinishedBefore(std::int64_t before_ms) = 0;
  virtual StatusOr<std::size_t> CountJobs(v1::JobState state) = 0;
  // True when several replicas may share this store (results must then be read from a
  // shared data directory, and a job may run on another replica).
  virtual bool shared() const = 0;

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
