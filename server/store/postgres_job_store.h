// PostgresJobStore: JobStore on a PostgreSQL database (15 or newer), shared by any number of
// symscan-server replicas. libpq, a small pool of connections, one transaction per call.
//
// - Claims: SELECT ... FOR UPDATE SKIP LOCKED on the queue index, so concurrent replicas never
//   claim the same job and never wait on each other's claims.
// - Leases and fencing: symscan_jobs.owner and lease_until_ms; every call on a running job
//   names its attempt and locks the row (FOR UPDATE) before CheckAttempt, so a publish by an
//   attempt whose lease was taken over is refused (ABORTED) atomically.
// - LISTEN/NOTIFY: CreateJob and every requeue NOTIFY symscan_jobs, CancelJob of a running job
//   NOTIFY symscan_cancel (payload: the job id), both delivered at commit. Subscribe LISTENs on
//   a connection of its own; workers still poll, so a lost notification only costs latency.
// - Schema: versioned in symscan_schema_version, migrated at Open under an advisory lock, so
//   replicas starting together migrate once.
//
// Lease times are the replicas' wall clocks (the now_ms arguments): keep the hosts' clocks in
// sync (NTP) to well within the lease duration.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/store/job_store.h"

typedef struct pg_conn PGconn;

namespace symscan::server {

struct PostgresStoreOptions {
  std::string url;          // postgresql://user:password@host:port/dbname?sslmode=... (libpq syntax)
  int pool_size = 8;        // connections for store calls; [1, 256]
  int connect_timeout_s = 10;
  // A session idle inside a transaction this long is ended by PostgreSQL, releasing its locks
  // (a replica stopped mid-call must not keep others from taking over its jobs).
  int idle_in_transaction_timeout_s = 5;
};

class PostgresJobStore final : public JobStore {
 public:
  // Connects, then creates or migrates the schema.
  static StatusOr<std::unique_ptr<PostgresJobStore>> Open(const PostgresStoreOptions& options);
  ~PostgresJobStore() override;

  void Subscribe(StoreNotifications notifications) override;

  StatusOr<CreateJobResult> CreateJob(v1::Job job, std::size_t max_queued) override;
  StatusOr<v1::Job> GetJob(const std::string& id) override;
  StatusOr<JobPage> ListJobs(v1::JobState state, int page_size, const std::string& page_token) override;
  StatusOr<std::optional<v1::Job>> ClaimNextJob(std::int64_t now_ms, const LeaseOptions& lease) override;
  StatusOr<std::optional<v1::Job>> ClaimJob(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease) override;
  StatusOr<LeaseRenewal> RenewLease(const std::string& id, int attempt, std::int64_t now_ms,
                                    std::int64_t duration_ms) override;
  Status UpdateProgress(const std::string& id, int attempt, const std::string& stage, int percent) override;
  StatusOr<v1::Job> FinishJob(const std::string& id, int attempt, v1::JobState state, const v1::JobError& error,
                              std::int64_t now_ms) override;
  StatusOr<v1::Job> CancelJob(const std::string& id, std::int64_t now_ms) override;
  Status RequeueJob(const std::string& id, int attempt) override;
  StatusOr<RecoveredJobs> RequeueExpiredLeases(std::int64_t now_ms) override;
  StatusOr<RecoveredJobs> RecoverInterruptedJobs(const std::string& owner, std::int64_t now_ms) override;
  Status DeleteJob(const std::string& id) override;
  StatusOr<std::vector<std::string>> ListFinishedBefore(std::int64_t before_ms) override;
  StatusOr<std::size_t> CountJobs(v1::JobState state) override;
  bool shared() const override { return true; }

  Status CreateUpload(const UploadRecord& upload) override;
  StatusOr<UploadRecord> GetUpload(const std::string& id) override;
  Status SetUploadCommitted(const std::string& id, std::uint64_t committed) override;
  Status CompleteUpload(const std::string& id, const std::string& sha256) override;
  StatusOr<bool> DeleteUploadIfUnused(const std::string& id, std::int64_t before_ms) override;
  StatusOr<std::vector<std::string>> ListUploadsBefore(std::int64_t before_ms) override;

  // PostgreSQL's clock minus this host's (`now`: the host's wall clock in ms), in ms. Leases
  // compare the replicas' clocks, so a replica refuses to start when it is far off.
  StatusOr<std::int64_t> ClockSkewMs(std::int64_t local_before_ms, const std::function<std::int64_t()>& now);

  // Store round trips (statements sent) since Open: the coordination cost per job.
  std::uint64_t round_trips() const { return round_trips_.load(); }

 private:
  // ClaimNextJob (`id` empty: the queue's best) and ClaimJob (that job, if queued).
  StatusOr<std::optional<v1::Job>> Claim(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease);
  class Session;  // a pooled connection checked out for one call
  explicit PostgresJobStore(PostgresStoreOptions options) : options_(std::move(options)) {}
  StatusOr<PGconn*> Connect();
  StatusOr<PGconn*> Acquire();
  void Release(PGconn* conn);
  Status Migrate();
  StatusOr<RecoveredJobs> Recover(const std::string& where, const std::vector<std::string>& args, std::int64_t now_ms,
                                  const std::string& why);
  void ListenLoop();

  const PostgresStoreOptions options_;
  std::mutex pool_mu_;
  std::condition_variable pool_cv_;
  std::vector<PGconn*> idle_;
  int open_ = 0;
  std::atomic<std::uint64_t> round_trips_{0};

  std::mutex listen_mu_;  // guards notifications_
  StoreNotifications notifications_;
  std::atomic<bool> stopping_{false};
  std::thread listener_;
};

// `url` with its password replaced by "***", for logs and errors ("(not a URL)" for text that
// is neither a URL nor sqlite:PATH).
std::string RedactStoreUrl(const std::string& url);
// `text` with every occurrence of `url`'s password replaced by "***".
std::string ScrubPassword(std::string text, const std::string& url);

}  // namespace symscan::server
