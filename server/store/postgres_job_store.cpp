#include "server/store/postgres_job_store.h"

#include <libpq-fe.h>
#include <poll.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <optional>

#include "server/store/job_transitions.h"

namespace symscan::server {
namespace {

// Schema versions: 1 = jobs with leases, uploads.
constexpr int kSchemaVersion = 1;

constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE symscan_jobs(
  seq bigserial PRIMARY KEY,
  id text NOT NULL UNIQUE,
  state integer NOT NULL,
  priority integer NOT NULL,
  idempotency_key text UNIQUE,
  end_ms bigint NOT NULL DEFAULT 0,
  upload_id text NOT NULL DEFAULT '',
  owner text NOT NULL DEFAULT '',
  lease_until_ms bigint NOT NULL DEFAULT 0,
  attempt integer NOT NULL DEFAULT 0,
  cancel_requested boolean NOT NULL DEFAULT false,
  body bytea NOT NULL);
CREATE INDEX symscan_jobs_queue ON symscan_jobs(priority DESC, seq) WHERE state = 1;
CREATE INDEX symscan_jobs_leases ON symscan_jobs(lease_until_ms) WHERE state = 2;
CREATE INDEX symscan_jobs_by_state ON symscan_jobs(state, seq);
CREATE INDEX symscan_jobs_by_upload ON symscan_jobs(upload_id);
CREATE TABLE symscan_uploads(
  id text PRIMARY KEY,
  file_name text NOT NULL,
  total_size bigint NOT NULL,
  committed bigint NOT NULL,
  complete boolean NOT NULL,
  sha256 text NOT NULL,
  create_ms bigint NOT NULL);
)sql";

constexpr const char* kJobsChannel = "symscan_jobs";
constexpr const char* kCancelChannel = "symscan_cancel";

struct Param {
  std::string value;
  bool binary = false;
  bool null = false;
};
Param P(std::int64_t v) { return {std::to_string(v)}; }
Param P(std::string v) { return {std::move(v)}; }
Param Bytes(std::string v) { return {std::move(v), true}; }
Param NullParam() { return {"", false, true}; }

// An owned PGresult.
class Result {
 public:
  explicit Result(PGresult* r = nullptr) : r_(r) {}
  ~Result() { PQclear(r_); }
  Result(Result&& o) noexcept : r_(o.r_) { o.r_ = nullptr; }
  Result& operator=(Result&& o) noexcept {
    std::swap(r_, o.r_);
    return *this;
  }
  int rows() const { return PQntuples(r_); }
  std::string Text(int row, int col) const {
    return std::string(PQgetvalue(r_, row, col), static_cast<std::size_t>(PQgetlength(r_, row, col)));
  }
  std::int64_t Int(int row, int col) const { return std::strtoll(PQgetvalue(r_, row, col), nullptr, 10); }
  bool Bool(int row, int col) const { return PQgetvalue(r_, row, col)[0] == 't'; }
  // A bytea column in text format ("\x..." hex).
  std::optional<std::string> Bytea(int row, int col) const {
    std::size_t n = 0;
    unsigned char* p = PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(r_, row, col)), &n);
    if (!p) return std::nullopt;
    std::string out(reinterpret_cast<const char*>(p), n);
    PQfreemem(p);
    return out;
  }
  // The job record in (row, col); false when it does not decode (a corrupt row).
  bool Job(int row, int col, v1::Job& job) const {
    const auto bytes = Bytea(row, col);
    return bytes && job.ParseFromString(*bytes) && !job.id().empty();
  }
  std::int64_t affected() const { return std::strtoll(PQcmdTuples(r_), nullptr, 10); }
  const PGresult* raw() const { return r_; }

 private:
  PGresult* r_;
};

Status PgError(PGconn* conn, const PGresult* r, const std::string& what) {
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  std::string detail = r ? PQresultErrorMessage(r) : "";
  if (detail.empty()) detail = PQerrorMessage(conn);
  while (!detail.empty() && (detail.back() == '\n' || detail.back() == ' ')) detail.pop_back();
  const std::string m = "PostgresJobStore: " + what + ": " + detail + (state ? std::string(" (SQLSTATE ") + state + ")" : "");
  if (PQstatus(conn) != CONNECTION_OK) return UnavailableError(m + "; the connection to PostgreSQL was lost");
  if (!state) return InternalError(m);
  const std::string s = state;
  if (s == "40001" || s == "40P01" || s == "23505") return AbortedError(m);  // serialization, deadlock, duplicate
  if (s.rfind("08", 0) == 0 || s.rfind("57P", 0) == 0) return UnavailableError(m);  // connection, shutdown
  if (s.rfind("53", 0) == 0) return ResourceExhaustedError(m);                      // disk full, out of memory
  return InternalError(m);
}

Status CorruptJob() { return DataLossError("PostgresJobStore: a job record does not parse"); }

}  // namespace

// A pooled connection for one call: Query() runs a statement; the destructor rolls back an
// open transaction and returns the connection to the pool (or drops it if it broke).
class PostgresJobStore::Session {
 public:
  Session(PostgresJobStore* store, PGconn* conn) : store_(store), conn_(conn) {}
  ~Session() {
    if (in_tx_ && PQstatus(conn_) == CONNECTION_OK) PQclear(PQexec(conn_, "ROLLBACK"));
    store_->Release(conn_);
  }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  StatusOr<Result> Query(const char* sql, const std::vector<Param>& params = {}, const std::string& what = "") {
    std::vector<const char*> values;
    std::vector<int> lengths, formats;
    for (const Param& p : params) {
      values.push_back(p.null ? nullptr : p.value.data());
      lengths.push_back(static_cast<int>(p.value.size()));
      formats.push_back(p.binary ? 1 : 0);
    }
    ++store_->round_trips_;
    Result r(PQexecParams(conn_, sql, static_cast<int>(params.size()), nullptr, values.data(), lengths.data(),
                          formats.data(), 0));
    return Check(std::move(r), what.empty() ? sql : what);
  }
  // Several statements without parameters (the schema).
  Status Script(const char* sql, const std::string& what) {
    ++store_->round_trips_;
    return Check(Result(PQexec(conn_, sql)), what).status();
  }
  Status Begin() {
    SYMSCAN_RETURN_IF_ERROR(Query("BEGIN").status());
    in_tx_ = true;
    return Status::Ok();
  }
  Status Commit() {
    SYMSCAN_ASSIGN_OR_RETURN(Result r, Query("COMMIT"));
    in_tx_ = false;
    (void)r;
    return Status::Ok();
  }
  // The job, row-locked until the transaction ends.
  StatusOr<v1::Job> LoadForUpdate(const std::string& id) {
    SYMSCAN_ASSIGN_OR_RETURN(Result r, Query("SELECT body FROM symscan_jobs WHERE id = $1 FOR UPDATE", {P(id)}, "load job " + id));
    if (r.rows() == 0) return NotFoundError("job " + id + " not found");
    v1::Job job;
    if (!r.Job(0, 0, job)) return CorruptJob();
    return job;
  }
  Status Save(const v1::Job& job) {
    return Query("UPDATE symscan_jobs SET state = $1, priority = $2, end_ms = $3, attempt = $4, cancel_requested = $5, "
                 "body = $6 WHERE id = $7",
                 {P(static_cast<std::int64_t>(job.state())), P(job.priority()), P(job.end_time_ms()), P(job.attempts()),
                  P(job.cancel_requested() ? "true" : "false"), Bytes(job.SerializeAsString()), P(job.id())},
                 "save job " + job.id())
        .status();
  }
  Status Notify(const char* channel, const std::string& payload = "") {
    return Query("SELECT pg_notify($1, $2)", {P(channel), P(payload)}, "notify").status();
  }

 private:
  StatusOr<Result> Check(Result r, const std::string& what) {
    const ExecStatusType st = PQresultStatus(r.raw());
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) return PgError(conn_, r.raw(), what);
    return r;
  }

  PostgresJobStore* store_;
  PGconn* conn_;
  bool in_tx_ = false;
};

namespace {
// The secrets of a libpq URL: the userinfo's password, password= and sslpassword= (the
// client key's passphrase) query parameters.
std::vector<std::string> Passwords(const std::string& url) {
  std::vector<std::string> out;
  const auto scheme = url.find("://");
  if (scheme != std::string::npos) {
    const auto at = url.find('@', scheme + 3);
    const auto colon = url.find(':', scheme + 3);
    const auto slash = url.find('/', scheme + 3);
    if (at != std::string::npos && colon != std::string::npos && colon < at && (slash == std::string::npos || at < slash))
      out.push_back(url.substr(colon + 1, at - colon - 1));
  }
  for (auto q = url.find_first_of("?&"); q != std::string::npos; q = url.find('&', q + 1)) {
    for (const std::string key : {"password=", "sslpassword="}) {
      if (url.compare(q + 1, key.size(), key) != 0) continue;
      const auto from = q + 1 + key.size();
      const auto end = url.find('&', from);
      out.push_back(url.substr(from, end == std::string::npos ? std::string::npos : end - from));
    }
  }
  out.erase(std::remove(out.begin(), out.end(), std::string()), out.end());
  return out;
}
}  // namespace

std::string ScrubPassword(std::string text, const std::string& url) {
  for (const std::string& pw : Passwords(url))
    for (auto p = text.find(pw); p != std::string::npos; p = text.find(pw, p + 3)) text.replace(p, pw.size(), "***");
  return text;
}

std::string RedactStoreUrl(const std::string& url) {
  if (url.find("://") == std::string::npos) return url.rfind("sqlite:", 0) == 0 ? url : "(not a URL)";
  return ScrubPassword(url, url);
}

StatusOr<std::unique_ptr<PostgresJobStore>> PostgresJobStore::Open(const PostgresStoreOptions& options) {
  if (options.url.rfind("postgresql://", 0) != 0 && options.url.rfind("postgres://", 0) != 0)
    return InvalidArgumentError("store: a PostgreSQL store is a postgresql:// URL, not '" + RedactStoreUrl(options.url) + "'");
  if (options.pool_size < 1 || options.pool_size > 256) return InvalidArgumentError("store pool size must be in [1, 256]");
  std::unique_ptr<PostgresJobStore> store(new PostgresJobStore(options));
  SYMSCAN_RETURN_IF_ERROR(store->Migrate());
  return store;
}

PostgresJobStore::~PostgresJobStore() {
  stopping_ = true;
  if (listener_.joinable()) listener_.join();
  std::lock_guard lock(pool_mu_);
  for (PGconn* c : idle_) PQfinish(c);
}

StatusOr<PGconn*> PostgresJobStore::Connect() {
  const std::string timeout = std::to_string(options_.connect_timeout_s);
  // Earlier keywords are defaults: the URL (expanded from dbname) overrides them.
  // A replica stopped inside a transaction (SIGSTOP, a paused VM) must not hold its row locks
  // past its lease: PostgreSQL ends such a session after idle_in_transaction_timeout_s.
  const std::string session = "-c idle_in_transaction_session_timeout=" + std::to_string(options_.idle_in_transaction_timeout_s * 1000) +
                              " -c statement_timeout=60000";
  // A peer that vanishes (a partition, a dead host) is noticed within about 30 s instead of the
  // kernel's minutes: TCP keepalives and a user timeout on unacknowledged data.
  const char* keys[] = {"connect_timeout", "application_name", "keepalives", "keepalives_idle", "keepalives_interval",
                        "keepalives_count", "tcp_user_timeout", "options", "dbname", nullptr};
  const char* values[] = {timeout.c_str(), "symscan-server", "1", "10", "5", "3", "30000", session.c_str(), options_.url.c_str(),
                          nullptr};
  PGconn* c = PQconnectdbParams(keys, values, 1);
  if (!c) return ResourceExhaustedError("PostgresJobStore: out of memory connecting");
  if (PQstatus(c) != CONNECTION_OK) {
    std::string m = PQerrorMessage(c);
    while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
    PQfinish(c);
    return UnavailableError("PostgresJobStore: cannot connect to " + RedactStoreUrl(options_.url) + ": " +
                            ScrubPassword(m, options_.url));
  }
  // NOTICEs ("relation exists, skipping") are not ours to print.
  PQsetNoticeProcessor(c, [](void*, const char*) {}, nullptr);
  return c;
}

StatusOr<PGconn*> PostgresJobStore::Acquire() {
  PGconn* c = nullptr;
  {
    std::unique_lock lock(pool_mu_);
    if (!pool_cv_.wait_for(lock, std::chrono::seconds(60), [this] { return !idle_.empty() || open_ < options_.pool_size; }))
      return UnavailableError("PostgresJobStore: all " + std::to_string(options_.pool_size) +
                              " connections stayed busy for 60 s (raise --store-pool, or check the server)");
    if (!idle_.empty()) {
      c = idle_.back();
      idle_.pop_back();
    } else {
      ++open_;
    }
  }
  if (c) {
    if (PQstatus(c) == CONNECTION_OK) return c;
    PQreset(c);  // the server restarted or the network dropped: reconnect once, outside the lock
    if (PQstatus(c) == CONNECTION_OK) return c;
    PQfinish(c);  // its slot in open_ is reused by the new connection below
  }
  auto fresh = Connect();
  if (!fresh.ok()) {
    std::lock_guard relock(pool_mu_);
    --open_;
    pool_cv_.notify_one();
  }
  return fresh;
}

void PostgresJobStore::Release(PGconn* conn) {
  {
    std::lock_guard lock(pool_mu_);
    if (PQstatus(conn) == CONNECTION_OK && PQtransactionStatus(conn) == PQTRANS_IDLE) {
      idle_.push_back(conn);
    } else {
      PQfinish(conn);
      --open_;
    }
  }
  pool_cv_.notify_one();
}

Status PostgresJobStore::Migrate() {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  // Replicas starting together: the first migrates, the others wait here and find it done.
  SYMSCAN_RETURN_IF_ERROR(s.Query("SELECT pg_advisory_xact_lock(7394125001)").status());
  SYMSCAN_RETURN_IF_ERROR(s.Query("CREATE TABLE IF NOT EXISTS symscan_schema_version(version integer NOT NULL)").status());
  SYMSCAN_ASSIGN_OR_RETURN(Result v, s.Query("SELECT max(version) FROM symscan_schema_version"));
  const int current = v.rows() > 0 && !v.Text(0, 0).empty() ? static_cast<int>(v.Int(0, 0)) : 0;
  if (current > kSchemaVersion)
    return FailedPreconditionError("PostgresJobStore: the database has symscan schema version " + std::to_string(current) +
                                   ", newer than this server's " + std::to_string(kSchemaVersion) + "; upgrade this replica");
  if (current < 1) SYMSCAN_RETURN_IF_ERROR(s.Script(kSchemaV1, "create schema version 1"));
  if (current < kSchemaVersion) {
    SYMSCAN_RETURN_IF_ERROR(s.Query("DELETE FROM symscan_schema_version").status());
    SYMSCAN_RETURN_IF_ERROR(s.Query("INSERT INTO symscan_schema_version(version) VALUES($1)", {P(kSchemaVersion)}).status());
  }
  return s.Commit();
}

StatusOr<std::int64_t> PostgresJobStore::ClockSkewMs(std::int64_t local_before_ms, const std::function<std::int64_t()>& now) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  const std::int64_t before = local_before_ms ? local_before_ms : now();
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT (extract(epoch from clock_timestamp()) * 1000)::bigint", {}, "read the clock"));
  const std::int64_t after = now();
  return r.Int(0, 0) - (before + after) / 2;
}

void PostgresJobStore::Subscribe(StoreNotifications notifications) {
  {
    std::lock_guard lock(listen_mu_);
    notifications_ = std::move(notifications);
    if (!notifications_.job_queued && !notifications_.cancel_requested) return;  // nothing to deliver: no listener
  }
  if (!listener_.joinable()) listener_ = std::thread([this] { ListenLoop(); });
}

void PostgresJobStore::ListenLoop() {
  PGconn* conn = nullptr;
  int backoff_ms = 100;
  auto notify = [this](bool queued, const std::string& cancel_id) {
    // Called under the lock: once Subscribe({}) returns, no callback runs any more.
    std::lock_guard lock(listen_mu_);
    if (queued && notifications_.job_queued) notifications_.job_queued();
    if (!cancel_id.empty() && notifications_.cancel_requested) notifications_.cancel_requested(cancel_id);
  };
  while (!stopping_) {
    if (!conn) {
      auto c = Connect();
      if (c.ok()) {
        PGresult* r = PQexec(*c, "LISTEN symscan_jobs; LISTEN symscan_cancel");
        const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
        PQclear(r);
        if (ok) {
          conn = *c;
          backoff_ms = 100;
          notify(true, "");  // notifications sent while not listening are lost: look once
          continue;
        }
        PQfinish(*c);
      }
      for (int waited = 0; waited < backoff_ms && !stopping_; waited += 50)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      backoff_ms = std::min(backoff_ms * 2, 5000);
      continue;
    }
    pollfd p{PQsocket(conn), POLLIN, 0};
    if (::poll(&p, 1, 200) < 0) continue;
    if (!PQconsumeInput(conn)) {
      PQfinish(conn);
      conn = nullptr;
      continue;
    }
    while (PGnotify* n = PQnotifies(conn)) {
      const std::string channel = n->relname;
      const std::string payload = n->extra ? n->extra : "";
      PQfreemem(n);
      if (channel == kJobsChannel) notify(true, "");
      else if (channel == kCancelChannel) notify(false, payload);
    }
  }
  if (conn) PQfinish(conn);
}

StatusOr<CreateJobResult> PostgresJobStore::CreateJob(v1::Job job, std::size_t max_queued) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  auto existing = [&]() -> StatusOr<std::optional<CreateJobResult>> {
    SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT body FROM symscan_jobs WHERE idempotency_key = $1",
                                               {P(job.idempotency_key())}, "look up idempotency key"));
    if (r.rows() == 0) return std::optional<CreateJobResult>();
    CreateJobResult out;
    if (!r.Job(0, 0, out.job)) return CorruptJob();
    return std::optional<CreateJobResult>(std::move(out));
  };
  if (!job.idempotency_key().empty()) {
    SYMSCAN_ASSIGN_OR_RETURN(auto found, existing());
    if (found) return std::move(*found);
  }
  // The queue bound holds across replicas: submissions take turns for the count and insert.
  SYMSCAN_RETURN_IF_ERROR(s.Query("SELECT pg_advisory_xact_lock(7394125002)", {}, "lock the queue bound").status());
  if (!job.upload_id().empty()) {
    // The upload row stays until commit: another replica's retention cannot delete it under us.
    SYMSCAN_ASSIGN_OR_RETURN(Result u, s.Query("SELECT 1 FROM symscan_uploads WHERE id = $1 FOR SHARE", {P(job.upload_id())},
                                               "lock upload " + job.upload_id()));
    if (u.rows() == 0) return FailedPreconditionError("upload " + job.upload_id() + " no longer exists (it expired); upload it again");
  }
  {
    SYMSCAN_ASSIGN_OR_RETURN(Result c, s.Query("SELECT count(*) FROM symscan_jobs WHERE state = 1", {}, "count queued"));
    if (static_cast<std::size_t>(c.Int(0, 0)) >= max_queued)
      return ResourceExhaustedError("the queue is full (" + std::to_string(max_queued) + " jobs queued); retry later");
  }
  job.set_state(v1::JOB_STATE_QUEUED);
  SYMSCAN_ASSIGN_OR_RETURN(
      Result ins,
      s.Query("INSERT INTO symscan_jobs(id, state, priority, idempotency_key, body, upload_id) VALUES($1, $2, $3, $4, $5, $6) "
              "ON CONFLICT (idempotency_key) DO NOTHING",
              {P(job.id()), P(static_cast<std::int64_t>(job.state())), P(job.priority()),
               job.idempotency_key().empty() ? NullParam() : P(job.idempotency_key()), Bytes(job.SerializeAsString()),
               P(job.upload_id())},
              "insert job " + job.id()));
  if (ins.affected() == 0) {
    // Another replica inserted the same key after our look-up: its job is the answer.
    SYMSCAN_ASSIGN_OR_RETURN(auto found, existing());
    if (found) return std::move(*found);
    return AbortedError("PostgresJobStore: idempotency key " + job.idempotency_key() + " conflicted; retry");
  }
  SYMSCAN_RETURN_IF_ERROR(s.Notify(kJobsChannel));
  SYMSCAN_RETURN_IF_ERROR(s.Commit());
  return CreateJobResult{std::move(job), true};
}

StatusOr<v1::Job> PostgresJobStore::GetJob(const std::string& id) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT body FROM symscan_jobs WHERE id = $1", {P(id)}, "load job " + id));
  if (r.rows() == 0) return NotFoundError("job " + id + " not found");
  v1::Job job;
  if (!r.Job(0, 0, job)) return CorruptJob();
  return job;
}

StatusOr<JobPage> PostgresJobStore::ListJobs(v1::JobState state, int page_size, const std::string& page_token) {
  SYMSCAN_ASSIGN_OR_RETURN(const std::int64_t after, PageStart(page_size, page_token));
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  const bool all = state == v1::JOB_STATE_UNSPECIFIED;
  SYMSCAN_ASSIGN_OR_RETURN(
      Result r, all ? s.Query("SELECT seq, body FROM symscan_jobs WHERE seq > $1 ORDER BY seq LIMIT $2", {P(after), P(page_size + 1)},
                              "list jobs")
                    : s.Query("SELECT seq, body FROM symscan_jobs WHERE seq > $1 AND state = $2 ORDER BY seq LIMIT $3",
                              {P(after), P(static_cast<std::int64_t>(state)), P(page_size + 1)}, "list jobs"));
  JobPage page;
  for (int i = 0; i < r.rows(); ++i) {
    if (i == page_size) {
      page.next_page_token = std::to_string(r.Int(i - 1, 0));
      break;
    }
    if (!r.Job(i, 1, page.jobs.emplace_back())) return CorruptJob();
  }
  return page;
}

StatusOr<std::optional<v1::Job>> PostgresJobStore::ClaimNextJob(std::int64_t now_ms, const LeaseOptions& lease) {
  return Claim("", now_ms, lease);
}

StatusOr<std::optional<v1::Job>> PostgresJobStore::ClaimJob(const std::string& id, std::int64_t now_ms,
                                                           const LeaseOptions& lease) {
  return Claim(id, now_ms, lease);
}

StatusOr<std::optional<v1::Job>> PostgresJobStore::Claim(const std::string& id, std::int64_t now_ms, const LeaseOptions& lease) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  // SKIP LOCKED: a row another replica is claiming right now is its; this one does not wait.
  SYMSCAN_ASSIGN_OR_RETURN(
      Result r, id.empty() ? s.Query("SELECT body, seq FROM symscan_jobs WHERE state = 1 ORDER BY priority DESC, seq LIMIT 1 "
                                     "FOR UPDATE SKIP LOCKED",
                                     {}, "claim")
                           : s.Query("SELECT body, seq FROM symscan_jobs WHERE id = $1 AND state = 1 FOR UPDATE SKIP LOCKED",
                                     {P(id)}, "claim job " + id));
  if (r.rows() == 0) return std::optional<v1::Job>();
  v1::Job job;
  if (!r.Job(0, 0, job)) {
    // A row that does not decode would block the queue head for every replica: take it out.
    SYMSCAN_RETURN_IF_ERROR(s.Query("UPDATE symscan_jobs SET state = 4, end_ms = $1 WHERE seq = $2", {P(now_ms), P(r.Text(0, 1))},
                                    "set aside a corrupt job").status());
    SYMSCAN_RETURN_IF_ERROR(s.Commit());
    return DataLossError("PostgresJobStore: queued job row seq " + r.Text(0, 1) + " does not decode; it was marked FAILED");
  }
  ApplyClaim(job, now_ms);
  SYMSCAN_RETURN_IF_ERROR(s.Query("UPDATE symscan_jobs SET state = $1, attempt = $2, body = $3, owner = $4, lease_until_ms = $5 "
                                  "WHERE id = $6",
                                  {P(static_cast<std::int64_t>(job.state())), P(job.attempts()), Bytes(job.SerializeAsString()),
                                   P(lease.owner), P(now_ms + lease.duration_ms), P(job.id())},
                                  "claim job " + job.id())
                              .status());
  SYMSCAN_RETURN_IF_ERROR(s.Commit());
  return std::optional<v1::Job>(std::move(job));
}

StatusOr<LeaseRenewal> PostgresJobStore::RenewLease(const std::string& id, int attempt, std::int64_t now_ms,
                                                    std::int64_t duration_ms) {
  // One statement, no transaction: the most frequent call costs one round trip and holds the
  // row lock only while PostgreSQL executes it.
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("UPDATE symscan_jobs SET lease_until_ms = $1 WHERE id = $2 AND state = 2 AND attempt = $3 "
                                             "RETURNING cancel_requested",
                                             {P(now_ms + duration_ms), P(id), P(attempt)}, "renew lease of job " + id));
  if (r.rows() == 1) return LeaseRenewal{r.Bool(0, 0)};
  // Lost: say how (not found, not running, another attempt).
  SYMSCAN_ASSIGN_OR_RETURN(Result j, s.Query("SELECT body FROM symscan_jobs WHERE id = $1", {P(id)}, "load job " + id));
  if (j.rows() == 0) return NotFoundError("job " + id + " not found");
  v1::Job job;
  if (!j.Job(0, 0, job)) return CorruptJob();
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  return AbortedError("job " + id + ": the lease of attempt " + std::to_string(attempt) + " changed hands; retry");
}

Status PostgresJobStore::UpdateProgress(const std::string& id, int attempt, const std::string& stage, int percent) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, s.LoadForUpdate(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  job.set_stage(stage);
  job.set_percent(percent);
  SYMSCAN_RETURN_IF_ERROR(s.Save(job));
  return s.Commit();
}

StatusOr<v1::Job> PostgresJobStore::FinishJob(const std::string& id, int attempt, v1::JobState state,
                                              const v1::JobError& error, std::int64_t now_ms) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, s.LoadForUpdate(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  SYMSCAN_RETURN_IF_ERROR(ApplyFinish(job, state, error, now_ms));
  SYMSCAN_RETURN_IF_ERROR(s.Save(job));
  SYMSCAN_RETURN_IF_ERROR(s.Commit());
  return job;
}

StatusOr<v1::Job> PostgresJobStore::CancelJob(const std::string& id, std::int64_t now_ms) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, s.LoadForUpdate(id));
  SYMSCAN_RETURN_IF_ERROR(ApplyCancel(job, now_ms));
  SYMSCAN_RETURN_IF_ERROR(s.Save(job));
  if (job.state() == v1::JOB_STATE_RUNNING) SYMSCAN_RETURN_IF_ERROR(s.Notify(kCancelChannel, id));
  SYMSCAN_RETURN_IF_ERROR(s.Commit());
  return job;
}

Status PostgresJobStore::RequeueJob(const std::string& id, int attempt) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, s.LoadForUpdate(id));
  SYMSCAN_RETURN_IF_ERROR(CheckAttempt(job, attempt));
  // A requested cancel wins over the requeue.
  if (ApplyRecover(job, NowMsForRequeue(), "the replica running it stopped")) SYMSCAN_RETURN_IF_ERROR(s.Notify(kJobsChannel));
  SYMSCAN_RETURN_IF_ERROR(s.Save(job));
  return s.Commit();
}

StatusOr<RecoveredJobs> PostgresJobStore::Recover(const std::string& where, const std::vector<std::string>& args,
                                                  std::int64_t now_ms, const std::string& why) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  std::vector<Param> params;
  for (const std::string& a : args) params.push_back(P(a));
  // SKIP LOCKED: a job whose row another replica holds (renewing, finishing) is not expired.
  const std::string sql = "SELECT body FROM symscan_jobs WHERE state = 2 AND (" + where + ") ORDER BY seq FOR UPDATE SKIP LOCKED";
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query(sql.c_str(), params, "recover"));
  RecoveredJobs out;
  for (int i = 0; i < r.rows(); ++i) {
    v1::Job job;
    if (!r.Job(i, 0, job)) continue;  // a corrupt row must not stop the recovery of the others
    (ApplyRecover(job, now_ms, why) ? out.requeued : out.cancelled).push_back(job.id());
    SYMSCAN_RETURN_IF_ERROR(s.Save(job));
  }
  if (!out.requeued.empty()) SYMSCAN_RETURN_IF_ERROR(s.Notify(kJobsChannel));
  SYMSCAN_RETURN_IF_ERROR(s.Commit());
  return out;
}

StatusOr<RecoveredJobs> PostgresJobStore::RequeueExpiredLeases(std::int64_t now_ms) {
  return Recover("lease_until_ms < $1::bigint", {std::to_string(now_ms)}, now_ms, "its worker stopped renewing its lease");
}

StatusOr<RecoveredJobs> PostgresJobStore::RecoverInterruptedJobs(const std::string& owner, std::int64_t now_ms) {
  return Recover("owner = $1 OR lease_until_ms < $2::bigint", {owner, std::to_string(now_ms)}, now_ms,
                 "the replica running it stopped");
}

Status PostgresJobStore::DeleteJob(const std::string& id) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_RETURN_IF_ERROR(s.Begin());
  SYMSCAN_ASSIGN_OR_RETURN(v1::Job job, s.LoadForUpdate(id));
  if (job.state() == v1::JOB_STATE_RUNNING) return FailedPreconditionError("job " + id + " is running; cancel it first");
  SYMSCAN_RETURN_IF_ERROR(s.Query("DELETE FROM symscan_jobs WHERE id = $1", {P(id)}, "delete job " + id).status());
  return s.Commit();
}

StatusOr<std::vector<std::string>> PostgresJobStore::ListFinishedBefore(std::int64_t before_ms) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT id FROM symscan_jobs WHERE state IN (3, 4, 5) AND end_ms < $1 ORDER BY seq",
                                             {P(before_ms)}, "list finished"));
  std::vector<std::string> ids;
  for (int i = 0; i < r.rows(); ++i) ids.push_back(r.Text(i, 0));
  return ids;
}

StatusOr<std::size_t> PostgresJobStore::CountJobs(v1::JobState state) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT count(*) FROM symscan_jobs WHERE state = $1",
                                             {P(static_cast<std::int64_t>(state))}, "count"));
  return static_cast<std::size_t>(r.Int(0, 0));
}

Status PostgresJobStore::CreateUpload(const UploadRecord& u) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  return s.Query("INSERT INTO symscan_uploads(id, file_name, total_size, committed, complete, sha256, create_ms) "
                 "VALUES($1, $2, $3, 0, false, '', $4)",
                 {P(u.id), P(u.file_name), P(static_cast<std::int64_t>(u.total_size)), P(u.create_time_ms)},
                 "insert upload " + u.id)
      .status();
}

StatusOr<UploadRecord> PostgresJobStore::GetUpload(const std::string& id) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT file_name, total_size, committed, complete, sha256, create_ms "
                                             "FROM symscan_uploads WHERE id = $1",
                                             {P(id)}, "load upload " + id));
  if (r.rows() == 0) return NotFoundError("upload " + id + " not found");
  UploadRecord u;
  u.id = id;
  u.file_name = r.Text(0, 0);
  u.total_size = static_cast<std::uint64_t>(r.Int(0, 1));
  u.committed = static_cast<std::uint64_t>(r.Int(0, 2));
  u.complete = r.Bool(0, 3);
  u.sha256 = r.Text(0, 4);
  u.create_time_ms = r.Int(0, 5);
  return u;
}

Status PostgresJobStore::SetUploadCommitted(const std::string& id, std::uint64_t committed) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("UPDATE symscan_uploads SET committed = $1 WHERE id = $2 AND NOT complete",
                                             {P(static_cast<std::int64_t>(committed)), P(id)}, "commit upload " + id));
  if (r.affected() != 1) return FailedPreconditionError("upload " + id + " is complete or gone");
  return Status::Ok();
}

Status PostgresJobStore::CompleteUpload(const std::string& id, const std::string& sha256) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  return s.Query("UPDATE symscan_uploads SET complete = true, sha256 = $1 WHERE id = $2", {P(sha256), P(id)},
                 "complete upload " + id)
      .status();
}

StatusOr<bool> PostgresJobStore::DeleteUploadIfUnused(const std::string& id, std::int64_t before_ms) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("DELETE FROM symscan_uploads WHERE id = $1 AND create_ms < $2 AND NOT EXISTS "
                                             "(SELECT 1 FROM symscan_jobs WHERE symscan_jobs.upload_id = symscan_uploads.id "
                                             "AND symscan_jobs.state IN (1, 2))",
                                             {P(id), P(before_ms)}, "delete upload " + id));
  return r.affected() == 1;
}

StatusOr<std::vector<std::string>> PostgresJobStore::ListUploadsBefore(std::int64_t before_ms) {
  SYMSCAN_ASSIGN_OR_RETURN(PGconn* conn, Acquire());
  Session s(this, conn);
  SYMSCAN_ASSIGN_OR_RETURN(Result r, s.Query("SELECT id FROM symscan_uploads WHERE create_ms < $1 ORDER BY create_ms",
                                             {P(before_ms)}, "list uploads"));
  std::vector<std::string> ids;
  for (int i = 0; i < r.rows(); ++i) ids.push_back(r.Text(i, 0));
  return ids;
}

}  // namespace symscan::server
