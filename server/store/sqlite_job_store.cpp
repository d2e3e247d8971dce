#include "server/store/sqlite_job_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include "server/store/job_transitions.h"

namespace symscan::server {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS jobs(
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  state INTEGER NOT NULL,
  priority INTEGER NOT NULL,
  idempotency_key TEXT UNIQUE,
  end_ms INTEGER NOT NULL DEFAULT 0,
  body BLOB NOT NULL,
  upload_id TEXT,
  owner TEXT NOT NULL DEFAULT '',
  lease_until_ms INTEGER NOT NULL DEFAULT 0);
CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs(state, priority DESC, seq);
CREATE TABLE IF NOT EXISTS uploads(
  id TEXT PRIMARY KEY,
  file_name TEXT NOT NULL,
  total_size INTEGER NOT NULL,
  committed INTEGER NOT NULL,
  complete INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  create_ms INTEGER NOT NULL);
)sql";

// Schema versions: 1 = first release; 2 = jobs.upload_id (upload retention); 3 = claim
// leases (jobs.owner, jobs.lease_until_ms).
constexpr int kSchemaVersion = 3;

// A prepared statement; binds are 1-based as in SQLite.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) { rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr); }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return rc_ == SQLITE_OK; }
  Stmt& Bind(int i, std::int64_t v) { sqlite3_bind_int64(s_, i, v); return *this; }
  Stmt& Bind(int i, const std::string& v) { sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT); return *this; }
  Stmt& BindBlob(int i, const std::string& v) { sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT); return *this; }
  Stmt& BindNull(int i) { sqlite3_bind_null(s_, i); return *this; }
  // SQLITE_ROW or SQLITE_DONE on success.
  int Step() { return rc_ = sqlite3_step(s_); }
  std::int64_t Int(int col) const { return sqlite3_column_int64(s_, col); }
  std::string Text(int col) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(s_, col));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s_, col))) : std::string();
  }
  std::string Blob(int col) const {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(s_, col));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s_, col))) : std::string();
  }
  int rc() const { return rc_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  int rc_ = SQLITE_OK;
};

Status SqlError(sqlite3* db, int rc, const std::string& what) {
  const std::string m = "SqliteJobStore: " + what + ": " + sqlite3_errstr(rc) + " (" + sqlite3_errmsg(db) + ")";
  if (rc == SQLITE_FULL) return ResourceExhaustedError(m);
  if (rc == SQLITE_CORRUPT || rc == SQLITE_NOTADB) return DataLossError(m);
  return InternalError(m);
}

}  // namespace

// BEGIN IMMEDIATE ... COMMIT, rolled back unless Commit() succeeded.
class SqliteJobStore::Tx {
 public:
  explicit Tx(sqlite3* db) : db_(db) { rc_ = sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr); }
  ~Tx() {
    if (rc_ == SQLITE_OK && !done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Status status() const { return rc_ == SQLITE_OK ? Status::Ok() : SqlError(db_, rc_, "BEGIN"); }
  Status Commit() {
    const int rc = sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
    if (rc != SQLITE_OK) return SqlError(db_, rc, "COMMIT");
    done_ = true;
    return Status::Ok();
  }

 private:
  sqlite3* db_;
  int rc_;
  bool done_ = false;
};

StatusOr<std::unique_ptr<SqliteJobStore>> SqliteJobStore::Open(const std::string& path) {
  // One process per file: its RUNNING jobs are then known to be its own (recovery at start).
  const std::string lock_path = path + ".lock";
  const int lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd < 0) return InternalError("SqliteJobStore: cannot open " + lock_path + ": " + std::strerror(errno));
  if (::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd);
    return FailedPreconditionError("SqliteJobStore: " + path +
                                   " is in use by another symscan-server process; an SQLite store serves one replica "
                                   "(use --store postgresql://... for several)");
  }
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string m = "SqliteJobStore: cannot open " + path + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
    sqlite3_close(db);
    ::close(lock_fd);
    return InternalError(m);
  }
  std::unique_ptr<SqliteJobStore> store(new SqliteJobStore(db, path, lock_fd));
  sqlite3_busy_timeout(db, 10000);
  for (const char* pragma : {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=FULL", "PRAGMA foreign_keys=ON"})
    SYMSCAN_RETURN_IF_ERROR(store->Exec(pragma));
  SYMSCAN_RETURN_IF_ERROR(store->Exec(kSchema));
  SYMSCAN_RETURN_IF_ERROR(store->Migrate());
  return store;
}

Status SqliteJobStore::Migrate() {
  Stmt v(db_, "PRAGMA user_version");
  if (v.Step() != SQLITE_ROW) return SqlError(db_, v.rc(), "read user_version");
  const int version = static_cast<int>(v.Int(0));
  if (version > kSchemaVersion)
    return FailedPreconditionError("SqliteJobStore: " + path_ + " has schema version " + std::to_string(version) +
                                   ", newer than this server's " + std::to_string(kSchemaVersion));
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  if (version == 1) {
    // Version 1 lacked jobs.upload_id: add it and fill it from the job records.
    SYMSCAN_RETURN_IF_ERROR(Exec("ALTER TABLE jobs ADD COLUMN upload_id TEXT"));
    std::vector<std::pair<std::string, std::string>> ids;
    {
      Stmt s(db_, "SELECT id, body FROM jobs");
      while (s.Step() == SQLITE_ROW) {
        v1::Job j;
        if (j.ParseFromString(s.Blob(1))) ids.emplace_back(s.Text(0), j.upload_id());
      }
    }
    for (const auto& [id, upload] : ids) {
      Stmt u(db_, "UPDATE jobs SET upload_id = ? WHERE id = ?");
      u.Bind(1, upload).Bind(2, id);
      if (u.Step() != SQLITE_DONE) return SqlError(db_, u.rc(), "migrate job " + id);
    }
  }
  if (version == 1 || version == 2) {
    // Before version 3 there were no leases; a RUNNING job of such a file has an expired one.
    SYMSCAN_RETURN_IF_ERROR(Exec("ALTER TABLE jobs ADD COLUMN owner TEXT NOT NULL DEFAULT ''"));
    SYMSCAN_RETURN_IF_ERROR(Exec("ALTER TABLE jobs ADD COLUMN lease_until_ms INTEGER NOT NULL DEFAULT 0"));
  }
  SYMSCAN_RETURN_IF_ERROR(Exec("CREATE INDEX IF NOT EXISTS jobs_by_upload ON jobs(upload_id)"));
  SYMSCAN_RETURN_IF_ERROR(Exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str()));
  return tx.Commit();
}

SqliteJobStore::~SqliteJobStore() {
  sqlite3_close(db_);
  ::close(lock_fd_);  // releases the flock
}

Status SqliteJobStore::Exec(const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    const std::string m = err ? err : "";
    sqlite3_free(err);
    return SqlError(db_, rc, std::string("exec '") + sql + "' " + m + " on " + path_);
  }
  return Status::Ok();
}

StatusOr<v1::Job> SqliteJobStore::LoadJob(const std::string& id) {
  Stmt s(db_, "SELECT body FROM jobs WHERE id = ?");
  if (!s.ok()) return SqlError(db_, s.rc(), "prepare load");
  s.Bind(1, id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return NotFoundError("job " + id + " not found");
  if (rc != SQLITE_ROW) return SqlError(db_, rc, "load job " + id);
  v1::Job job;
  if (!job.ParseFromString(s.Blob(0))) return DataLossError("SqliteJobStore: job " + id + " has a corrupt record");
  return job;
}

Status SqliteJobStore::SaveJob(const v1::Job& job) {
  Stmt s(db_, "UPDATE jobs SET state = ?, priority = ?, end_ms = ?, body = ? WHERE id = ?");
  if (!s.ok()) return SqlError(db_, s.rc(), "prepare save");
  s.Bind(1, static_cast<std::int64_t>(job.state())).Bind(2, job.priority()).Bind(3, job.end_time_ms());
  s.BindBlob(4, job.SerializeAsString()).Bind(5, job.id());
  const int rc = s.Step();
  if (rc != SQLITE_DONE) return SqlError(db_, rc, "save job " + job.id());
  return Status::Ok();
}

StatusOr<CreateJobResult> SqliteJobStore::CreateJob(v1::Job job, std::size_t max_queued) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  if (!job.idempotency_key().empty()) {
    Stmt s(db_, "SELECT body FROM jobs WHERE idempotency_key = ?");
    s.Bind(1, job.idempotency_key());
    const int rc = s.Step();
    if (rc == SQLITE_ROW) {
      CreateJobResult r;
      if (!r.job.ParseFromString(s.Blob(0))) return DataLossError("SqliteJobStore: corrupt job record");
      return r;
    }
    if (rc != SQLITE_DONE) return SqlError(db_, rc, "look up idempotency key");
  }
  if (!job.upload_id().empty()) {
    Stmt u(db_, "SELECT 1 FROM uploads WHERE id = ?");
    u.Bind(1, job.upload_id());
    const int rc = u.Step();
    if (rc == SQLITE_DONE) return FailedPreconditionError("upload " + job.upload_id() + " no longer exists (it expired); upload it again");
    if (rc != SQLITE_ROW) return SqlError(db_, rc, "look up upload " + job.upload_id());
  }
  {
    Stmt c(db_, "SELECT COUNT(*) FROM jobs WHERE state = ?");
    c.Bind(1, static_cast<std::int64_t>(v1::JOB_STATE_QUEUED));
    if (c.Step() != SQLITE_ROW) return SqlError(db_, c.rc(), "count queued");
    if (static_cast<std::size_t>(c.Int(0)) >= max_queued)
      return ResourceExhaustedError("the queue is full (" + std::to_string(max_queued) + " jobs queued); retry later");
  }
  job.set_state(v1::JOB_STATE_QUEUED);
  Stmt s(db_, "INSERT INTO jobs(id, state, priority, idempotency_key, end_ms, body, upload_id) VALUES(?, ?, ?, ?, 0, ?, ?)");
  s.Bind(1, job.id()).Bind(2, static_cast<std::int64_t>(job.state())).Bind(3, job.priority());
  if (job.idempotency_key().empty()) s.BindNull(4);
  else s.Bind(4, job.idempotency_key());
  s.BindBlob(5, job.SerializeAsString());
  s.Bind(6, job.upload_id());
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "insert job " + job.id());
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return CreateJobResult{std::move(job), true};
}

StatusOr<v1::Job> SqliteJobStore::GetJob(const std::string& id) {
  std::lock_guard lock(mu_);
  return LoadJob(id);
}

StatusOr<JobPage> SqliteJobStore::ListJobs(v1::JobState state, int page_size, const std::string& page_token) {
  SYMSCAN_ASSIGN_OR_RETURN(const std::int64_t after, PageStart(page_size, page_token));
  std::lock_guard lock(mu_);
  const bool all = state == v1::JOB_STATE_UNSPECIFIED;
  Stmt s(db_, all ? "SELECT seq, body FROM jobs WHERE seq > ? ORDER BY seq LIMIT ?"
                  : "SELECT seq, body FROM jobs WHERE seq > ? AND state = ? ORDER BY seq LIMIT ?");
  s.Bind(1, after);
  if (all) s.Bind(2, page_size + 1);
  else s.Bind(2, static_cast<std::int64_t>(state)).Bind(3, page_size + 1);
  JobPage page;
  std::int64_t last = 0;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    if (static_cast<int>(page.jobs.size()) == page_size) {
      page.next_page_token = std::to_string(last);
      break;
    }
    last = s.Int(0);
    if (!page.jobs.emplace_back().ParseFromString(s.Blob(1))) return DataLossError("SqliteJobStore: corrupt job record");
  }
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) return SqlError(db_, rc, "list jobs");
  return page;
}

StatusOr<std::optional<v1::Job>> SqliteJobStore::ClaimNextJob(std::int64_t now_ms, const LeaseOptions& lease) {
  return Claim("", now_ms, lease);
}

StatusOr<std::optional<v1::Job>> SqliteJobStore::ClaimJob(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease) {
  return Claim(id, now_ms, lease);
}

StatusOr<std::optional<v1::Job>> SqliteJobStore::Claim(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  Stmt s(db_, id.empty() ? "SELECT body FROM jobs WHERE state = ? ORDER BY priority DESC, seq LIMIT 1"
                         : "SELECT body FROM jobs WHERE state = ? AND id = ?");
  s.Bind(1, static_cast<std::int64_t>(v1::JOB_STATE_QUEUED));
  if (!id.empty()) s.Bind(2, id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<v1::Job>();
  if (rc != SQLITE_ROW) return SqlError(db_, rc, id.empty() ? std::string("claim") : "claim job " + id);
  v1::Job job;
  if (!job.ParseFromString(s.Blob(0))) return DataLossError("SqliteJobStore: corrupt job record");
  ApplyClaim(job, now_ms);
  SYMSCAN_RETURN_IF_ERROR(SaveJob(job));
  SYMSCAN_RETURN_IF_ERROR(SetLease(job.id(), lease.owner, now_ms + lease.duration_ms));
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return std::optional<v1::Job>(std::move(job));
}

Status SqliteJobStore::SetLease(const std::string& id, const std::string& owner, std::int64_t until_ms) {
  Stmt s(db_, "UPDATE jobs SET owner = ?, lease_until_ms = ? WHERE id = ?");
  s.Bind(1, owner).Bind(2, until_ms).Bind(3, id);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "lease job " + id);
  return Status::Ok();
}

StatusOr<LeaseRenewal> SqliteJobStore::RenewLease(const std::string& id, int attempt, std::int64_t now_ms,
                                                  std::int64_t duration_ms) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, LoadJob(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  Stmt s(db_, "UPDATE jobs SET lease_until_ms = ? WHERE id = ?");
  s.Bind(1, now_ms + duration_ms).Bind(2, id);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "renew lease of job " + id);
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return LeaseRenewal{job.cancel_requested()};
}

Status SqliteJobStore::UpdateProgress(const std::string& id, int attempt, const std::string& stage, int percent) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, LoadJob(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  job.set_stage(stage);
  job.set_percent(percent);
  SYMSCAN_RETURN_IF_ERROR(SaveJob(job));
  return tx.Commit();
}

StatusOr<v1::Job> SqliteJobStore::FinishJob(const std::string& id, int attempt, v1::JobState state,
                                            const v1::JobError& error, std::int64_t now_ms) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, LoadJob(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  SYMSCAN_RETURN_IF_ERROR(ApplyFinish(job, state, error, now_ms));
  SYMSCAN_RETURN_IF_ERROR(SaveJob(job));
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return job;
}

StatusOr<v1::Job> SqliteJobStore::CancelJob(const std::string& id, std::int64_t now_ms) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, LoadJob(id));
  SYMSCAN_RETURN_IF_ERROR(ApplyCancel(job, now_ms));
  SYMSCAN_RETURN_IF_ERROR(SaveJob(job));
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return job;
}

Status SqliteJobStore::RequeueJob(const std::string& id, int attempt) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, LoadJob(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  (void)ApplyRecover(job, NowMsForRequeue(), "the server stopped while it ran");  // a requested cancel wins
  SYMSCAN_RETURN_IF_ERROR(SaveJob(job));
  return tx.Commit();
}

StatusOr<RecoveredJobs> SqliteJobStore::Recover(const char* where, std::int64_t arg, std::int64_t now_ms,
                                                const std::string& why) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  std::vector<v1::Job> running;
  {
    Stmt s(db_, (std::string("SELECT body FROM jobs WHERE state = ? ") + where + " ORDER BY seq").c_str());
    s.Bind(1, static_cast<std::int64_t>(v1::JOB_STATE_RUNNING));
    if (*where) s.Bind(2, arg);
    int rc;
    while ((rc = s.Step()) == SQLITE_ROW)
      if (!running.emplace_back().ParseFromString(s.Blob(0))) return DataLossError("SqliteJobStore: corrupt job record");
    if (rc != SQLITE_DONE) return SqlError(db_, rc, "recover");
  }
  RecoveredJobs out;
  for (v1::Job& job : running) {
    (ApplyRecover(job, now_ms, why) ? out.requeued : out.cancelled).push_back(job.id());
    SYMSCAN_RETURN_IF_ERROR(SaveJob(job));
  }
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return out;
}

StatusOr<RecoveredJobs> SqliteJobStore::RequeueExpiredLeases(std::int64_t now_ms) {
  return Recover("AND lease_until_ms < ?", now_ms, now_ms, "its worker stopped renewing its lease");
}

StatusOr<RecoveredJobs> SqliteJobStore::RecoverInterruptedJobs(const std::string& owner, std::int64_t now_ms) {
  // One process owns the file (Open holds a lock on it): whoever claimed a RUNNING job is gone.
  (void)owner;
  return Recover("", 0, now_ms, "the server stopped while it ran");
}

Status SqliteJobStore::DeleteJob(const std::string& id) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, LoadJob(id));
  if (job.state() == v1::JOB_STATE_RUNNING) return FailedPreconditionError("job " + id + " is running; cancel it first");
  Stmt s(db_, "DELETE FROM jobs WHERE id = ?");
  s.Bind(1, id);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "delete job " + id);
  return tx.Commit();
}

StatusOr<std::vector<std::string>> SqliteJobStore::ListFinishedBefore(std::int64_t before_ms) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "SELECT id FROM jobs WHERE state IN (3, 4, 5) AND end_ms < ? ORDER BY seq");
  s.Bind(1, before_ms);
  std::vector<std::string> ids;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) ids.push_back(s.Text(0));
  if (rc != SQLITE_DONE) return SqlError(db_, rc, "list finished");
  return ids;
}

StatusOr<std::size_t> SqliteJobStore::CountJobs(v1::JobState state) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "SELECT COUNT(*) FROM jobs WHERE state = ?");
  s.Bind(1, static_cast<std::int64_t>(state));
  if (s.Step() != SQLITE_ROW) return SqlError(db_, s.rc(), "count");
  return static_cast<std::size_t>(s.Int(0));
}

Status SqliteJobStore::CreateUpload(const UploadRecord& u) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "INSERT INTO uploads(id, file_name, total_size, committed, complete, sha256, create_ms) VALUES(?, ?, ?, 0, 0, '', ?)");
  s.Bind(1, u.id).Bind(2, u.file_name).Bind(3, static_cast<std::int64_t>(u.total_size)).Bind(4, u.create_time_ms);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "insert upload " + u.id);
  return Status::Ok();
}

StatusOr<UploadRecord> SqliteJobStore::GetUpload(const std::string& id) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "SELECT file_name, total_size, committed, complete, sha256, create_ms FROM uploads WHERE id = ?");
  s.Bind(1, id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return NotFoundError("upload " + id + " not found");
  if (rc != SQLITE_ROW) return SqlError(db_, rc, "load upload " + id);
  UploadRecord u;
  u.id = id;
  u.file_name = s.Text(0);
  u.total_size = static_cast<std::uint64_t>(s.Int(1));
  u.committed = static_cast<std::uint64_t>(s.Int(2));
  u.complete = s.Int(3) != 0;
  u.sha256 = s.Text(4);
  u.create_time_ms = s.Int(5);
  return u;
}

Status SqliteJobStore::SetUploadCommitted(const std::string& id, std::uint64_t committed) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "UPDATE uploads SET committed = ? WHERE id = ? AND complete = 0");
  s.Bind(1, static_cast<std::int64_t>(committed)).Bind(2, id);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "commit upload " + id);
  if (sqlite3_changes(db_) != 1) return FailedPreconditionError("upload " + id + " is complete or gone");
  return Status::Ok();
}

Status SqliteJobStore::CompleteUpload(const std::string& id, const std::string& sha256) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "UPDATE uploads SET complete = 1, sha256 = ? WHERE id = ?");
  s.Bind(1, sha256).Bind(2, id);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "complete upload " + id);
  return Status::Ok();
}

StatusOr<bool> SqliteJobStore::DeleteUploadIfUnused(const std::string& id, std::int64_t before_ms) {
  std::lock_guard lock(mu_);
  Tx tx(db_);
  SYMSCAN_RETURN_IF_ERROR(tx.status());
  Stmt s(db_,
         "DELETE FROM uploads WHERE id = ? AND create_ms < ? AND NOT EXISTS "
         "(SELECT 1 FROM jobs WHERE jobs.upload_id = uploads.id AND jobs.state IN (1, 2))");
  s.Bind(1, id).Bind(2, before_ms);
  if (const int rc = s.Step(); rc != SQLITE_DONE) return SqlError(db_, rc, "delete upload " + id);
  const bool deleted = sqlite3_changes(db_) == 1;
  SYMSCAN_RETURN_IF_ERROR(tx.Commit());
  return deleted;
}

StatusOr<std::vector<std::string>> SqliteJobStore::ListUploadsBefore(std::int64_t before_ms) {
  std::lock_guard lock(mu_);
  Stmt s(db_, "SELECT id FROM uploads WHERE create_ms < ? ORDER BY create_ms");
  s.Bind(1, before_ms);
  std::vector<std::string> ids;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) ids.push_back(s.Text(0));
  if (rc != SQLITE_DONE) return SqlError(db_, rc, "list uploads");
  return ids;
}

}  // namespace symscan::server
