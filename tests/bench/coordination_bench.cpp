// The job store's coordination cost (part of `symscan-bench service`), for SQLite and
// PostgreSQL with 1, 2 and 4 replicas, against a raw `SELECT 1` round trip of each engine.
//
// A replica is a store instance with one worker thread that does what JobRunner does: it
// sleeps until woken (PostgreSQL: LISTEN/NOTIFY from another replica's SubmitJob; SQLite: the
// submitting thread, as SubmitJob wakes the runner in one process) or a 500 ms poll, claims,
// then makes the store calls a job of the reference length makes (a lease renewal every
// lease/3, a progress write at most every 2 s plus one per stage change), and finishes it.
// SQLite replicas are worker threads of one process (an SQLite file serves one process).
//
// Reported per row: submit-to-claim latency (CreateJob called -> claimed; p50 / p99), store calls
// and PostgreSQL statements per job, the store time of one job, and the overhead: latency +
// store time as a share of a real 1M-point features job, measured in the same run.
#include "tests/bench/coordination_bench.h"

#include <libpq-fe.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

#include "engine/io/ply_writer.h"
#include "engine/pipeline/run_job.h"
#include "server/jobs/job_events.h"
#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "tests/support/glyph_plate.h"

namespace symscan::bench {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using server::JobStore;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

// The median `SELECT 1` round trip, in ms.
double PgSelect1Ms(const std::string& url) {
  PGconn* c = PQconnectdb(url.c_str());
  if (PQstatus(c) != CONNECTION_OK) return -1;
  std::vector<double> t;
  for (int i = 0; i < 2000; ++i) {
    const auto t0 = Clock::now();
    PQclear(PQexec(c, "SELECT 1"));
    t.push_back(Ms(Clock::now() - t0));
  }
  PQfinish(c);
  return Pct(t, 0.5);
}

double SqliteSelect1Ms(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  std::vector<double> t;
  for (int i = 0; i < 2000; ++i) {
    const auto t0 = Clock::now();
    sqlite3_exec(db, "SELECT 1", nullptr, nullptr, nullptr);
    t.push_back(Ms(Clock::now() - t0));
  }
  sqlite3_close(db);
  return Pct(t, 0.5);
}

struct Replica {
  std::unique_ptr<JobStore> owned;
  JobStore* store = nullptr;
  server::PostgresJobStore* pg = nullptr;
  std::mutex mu;
  std::condition_variable cv;
  bool wake = false;
  void Notify() {
    {
      std::lock_guard lock(mu);
      wake = true;
    }
    cv.notify_all();
  }
};

struct Row {
  std::string store;
  int replicas = 0;
  std::vector<double> latency_ms;
  double calls_per_job = 0, statements_per_job = 0, store_ms_per_job = 0, select1_ms = 0;
};

// Runs `jobs` jobs through `replicas` replicas; `open` makes a store instance.
Row Measure(const std::string& name, int replicas, int jobs, double job_seconds,
            const std::function<std::unique_ptr<JobStore>()>& open, double select1_ms) {
  Row row;
  row.store = name;
  row.replicas = replicas;
  row.select1_ms = select1_ms;
  const bool shared = name == "postgresql";
  std::vector<std::unique_ptr<Replica>> rs;
  std::unique_ptr<JobStore> single;  // SQLite: one store, one process
  if (!shared) single = open();
  for (int i = 0; i < replicas; ++i) {
    auto r = std::make_unique<Replica>();
    if (shared) {
      r->owned = open();
      r->store = r->owned.get();
      r->pg = static_cast<server::PostgresJobStore*>(r->store);
      r->store->Subscribe({[p = r.get()] { p->Notify(); }, {}});
    } else {
      r->store = single.get();
    }
    rs.push_back(std::move(r));
  }
  // The submitter is a replica of its own (a front end with no workers).
  std::unique_ptr<JobStore> front_owned = shared ? open() : nullptr;
  JobStore& front = shared ? *front_owned : *single;
  {
    server::UploadRecord u;  // the upload the jobs name
    u.id = "u";
    u.file_name = "scan.ply";
    (void)front.CreateUpload(u);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // listeners connected

  const int heartbeats = static_cast<int>(std::ceil(job_seconds / 10.0));          // lease 30 s, renewed every 10 s
  const int progress = static_cast<int>(std::ceil(job_seconds / 2.0)) + 10;        // every 2 s + stage changes
  std::mutex mu;
  std::map<std::string, Clock::time_point> created;
  std::vector<double> store_ms;
  std::atomic<int> done{0}, calls{0};
  std::atomic<bool> stop{false};
  std::vector<std::thread> workers;
  for (int i = 0; i < replicas; ++i) {
    workers.emplace_back([&, i] {
      Replica& r = *rs[i];
      const server::LeaseOptions lease{"bench-" + std::to_string(i), 30000};
      while (!stop) {
        auto claimed = r.store->ClaimNextJob(server::NowMs(), lease);
        ++calls;
        if (claimed.ok() && claimed->has_value()) {
          const auto t_claim = Clock::now();
          const v1::Job& job = **claimed;
          {
            std::lock_guard lock(mu);
            row.latency_ms.push_back(Ms(t_claim - created[job.id()]));
          }
          for (int h = 0; h < heartbeats; ++h) (void)r.store->RenewLease(job.id(), job.attempts(), server::NowMs(), 30000);
          for (int p = 0; p < progress; ++p) (void)r.store->UpdateProgress(job.id(), job.attempts(), "stage", p % 100);
          (void)r.store->FinishJob(job.id(), job.attempts(), v1::JOB_STATE_SUCCEEDED, v1::JobError(), server::NowMs());
          calls += heartbeats + progress + 1;
          {
            std::lock_guard lock(mu);
            store_ms.push_back(Ms(Clock::now() - t_claim));
          }
          ++done;
          continue;
        }
        std::unique_lock lock(r.mu);
        r.cv.wait_for(lock, std::chrono::milliseconds(500), [&] { return r.wake || stop; });
        r.wake = false;
      }
    });
  }
  std::uint64_t trips0 = 0;
  for (auto& r : rs)
    if (r->pg) trips0 += r->pg->round_trips();
  auto* front_pg = shared ? static_cast<server::PostgresJobStore*>(front_owned.get()) : nullptr;
  if (front_pg) trips0 += front_pg->round_trips();
  for (int j = 0; j < jobs; ++j) {
    v1::Job job;
    job.set_id("b-" + name + "-" + std::to_string(replicas) + "-" + std::to_string(j));
    job.set_upload_id("u");
    {
      std::lock_guard lock(mu);
      created[job.id()] = Clock::now();
    }
    auto c = front.CreateJob(job, 100000);
    ++calls;
    if (!c.ok()) std::fprintf(stderr, "CreateJob: %s\n", c.status().ToString().c_str());
    if (!shared)
      for (auto& r : rs) r->Notify();  // SubmitJob wakes the runner of its own process
    std::this_thread::sleep_for(std::chrono::milliseconds(15));  // idle workers: latency, not queueing
  }
  while (done < jobs) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  stop = true;
  for (auto& r : rs) r->Notify();
  for (auto& t : workers) t.join();
  std::uint64_t trips = 0;
  for (auto& r : rs)
    if (r->pg) trips += r->pg->round_trips();
  if (front_pg) trips += front_pg->round_trips();
  row.calls_per_job = static_cast<double>(calls.load()) / jobs;
  row.statements_per_job = shared ? static_cast<double>(trips - trips0) / jobs : 0;
  row.store_ms_per_job = Pct(store_ms, 0.5);
  for (auto& r : rs)
    if (r->store) r->store->Subscribe({});
  return row;
}

}  // namespace

int RunCoordinationBench(const std::string& postgres_url, const std::string& work_dir, int points, int jobs) {
  // The reference: a real features job on a `points`-point scan, as a worker runs it.
  const double spacing = 0.01 * std::sqrt(190000.0 / points);
  const auto plate = testing::GenerateGlyphPlate({.spacing = spacing, .seed = 3});
  const std::string scan = work_dir + "/coordination_scan.ply";
  if (!WritePly(scan, plate.cloud).ok()) return 1;
  JobSpec spec;
  spec.kind = JobKind::kFeatures;
  const auto t0 = Clock::now();
  auto outcome = RunJob(scan, spec, work_dir + "/coordination_out");
  const double job_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!outcome.ok()) {
    std::fprintf(stderr, "reference job failed: %s\n", outcome.status().ToString().c_str());
    return 1;
  }
  std::printf("job store coordination: %d jobs per row; reference = a features job on %zu points: %.1f s\n", jobs,
              plate.cloud.size(), job_s);
  std::vector<Row> rows;
  const std::string sqlite_path = work_dir + "/coordination.db";
  for (int replicas : {1, 2, 4}) {
    std::error_code ec;
    fs::remove(sqlite_path, ec);
    fs::remove(sqlite_path + "-wal", ec);
    fs::remove(sqlite_path + "-shm", ec);
    const double s1 = SqliteSelect1Ms(work_dir + "/select1.db");
    rows.push_back(Measure("sqlite", replicas, jobs, job_s,
                           [&]() -> std::unique_ptr<JobStore> { return std::move(server::SqliteJobStore::Open(sqlite_path)).value(); },
                           s1));
  }
  if (postgres_url.empty()) {
    std::printf("  postgresql: skipped (give --postgres URL, or set SYMSCAN_TEST_POSTGRES; ./dev.sh bench starts one)\n");
  } else {
    const double s1 = PgSelect1Ms(postgres_url);
    for (int replicas : {1, 2, 4}) {
      // A fresh schema per row: drop the tables of the last one.
      PGconn* c = PQconnectdb(postgres_url.c_str());
      PQsetNoticeProcessor(c, [](void*, const char*) {}, nullptr);
      PQclear(PQexec(c, "DROP TABLE IF EXISTS symscan_jobs, symscan_uploads, symscan_schema_version"));
      PQfinish(c);
      rows.push_back(Measure("postgresql", replicas, jobs, job_s,
                             [&]() -> std::unique_ptr<JobStore> {
                               server::PostgresStoreOptions o;
                               o.url = postgres_url;
                               auto s = server::PostgresJobStore::Open(o);
                               if (!s.ok()) {
                                 std::fprintf(stderr, "%s\n", s.status().ToString().c_str());
                                 std::exit(1);
                               }
                               return std::move(s).value();
                             },
                             s1));
    }
  }
  std::printf("  %-10s %8s %12s %12s %10s %11s %13s %11s %10s\n", "store", "replicas", "claim p50 ms", "claim p99 ms",
              "calls/job", "stmts/job", "store ms/job", "SELECT1 ms", "overhead");
  for (const Row& r : rows) {
    const double overhead = (Pct(r.latency_ms, 0.5) + r.store_ms_per_job) / (job_s * 1000) * 100;
    std::printf("  %-10s %8d %12.2f %12.2f %10.1f %11.1f %13.2f %11.3f %9.3f%%\n", r.store.c_str(), r.replicas,
                Pct(r.latency_ms, 0.5), Pct(r.latency_ms, 0.99), r.calls_per_job, r.statements_per_job, r.store_ms_per_job,
                r.select1_ms, overhead);
  }
  std::printf("  overhead = (claim p50 + store ms/job) / reference job; the target is <= 5%%\n");
  return 0;
}

}  // namespace symscan::bench
