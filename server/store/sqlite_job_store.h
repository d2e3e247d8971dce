// SqliteJobStore: JobStore on one embedded SQLite file (WAL journal, synchronous=FULL, so a
// committed transaction survives power loss). One connection, serialised by a mutex; claims
// use BEGIN IMMEDIATE. Open takes an exclusive lock (PATH.lock), so one process serves a
// database and RecoverInterruptedJobs may requeue every RUNNING job. Never put the database on NFS: SQLite's file locking is unreliable
// there, and WAL mode needs shared memory on the same host.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "server/store/job_store.h"

struct sqlite3;

namespace symscan::server {

class SqliteJobStore final : public JobStore {
 public:
  // Opens (creating if needed) the database at `path` and its schema.
  static StatusOr<std::unique_ptr<SqliteJobStore>> Open(const std::string& path);
  ~SqliteJobStore() override;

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
  bool shared() const override { return false; }

  Status CreateUpload(const UploadRecord& upload) override;
  StatusOr<UploadRecord> GetUpload(const std::string& id) override;
  Status SetUploadCommitted(const std::string& id, std::uint64_t committed) override;
  Status CompleteUpload(const std::string& id, const std::string& sha256) override;
  StatusOr<bool> DeleteUploadIfUnused(const std::string& id, std::int64_t before_ms) override;
  StatusOr<std::vector<std::string>> ListUploadsBefore(std::int64_t before_ms) override;

 private:
  SqliteJobStore(sqlite3* db, std::string path, int lock_fd) : db_(db), path_(std::move(path)), lock_fd_(lock_fd) {}
  class Tx;
  StatusOr<v1::Job> LoadJob(const std::string& id);    // requires mu_
  Status SaveJob(const v1::Job& job);                  // requires mu_
  Status Exec(const char* sql);                        // requires mu_
  Status Migrate();                                    // requires mu_ (called by Open)
  Status SetLease(const std::string& id, const std::string& owner, std::int64_t until_ms);  // requires mu_
  // ClaimNextJob (`id` empty: the queue's best) and ClaimJob (that job, if queued).
  StatusOr<std::optional<v1::Job>> Claim(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease);
  // RUNNING jobs matching `where` (bound to `arg`) recovered as ApplyRecover does.
  StatusOr<RecoveredJobs> Recover(const char* where, std::int64_t arg, std::int64_t now_ms, const std::string& why);

  std::mutex mu_;  // guards db_ (one connection, one transaction at a time)
  sqlite3* db_;
  const std::string path_;
  const int lock_fd_;  // flock'ed PATH.lock: one process per database
};

}  // namespace symscan::server
