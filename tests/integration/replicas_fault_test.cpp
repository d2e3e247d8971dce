// The fault test of the replicated service: three real symscan-server replicas on one
// PostgreSQL store and one data directory; 50 clients submit 200 jobs through whichever
// replica answers, while a chaos thread kills a random replica with SIGKILL and restarts it,
// 100 times. Every job must succeed exactly once: none lost, none finished twice, the store
// consistent (nothing left queued or running, attempts >= 1), and each job's result
// directory holding exactly its recorded attempt. Prints the counts it measured.
#include <libpq-fe.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "client/sdk/symscan_client.h"
#include "engine/io/ply_writer.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/server_process.h"
#include "tests/support/test_postgres.h"

namespace symscan {
namespace {
namespace fs = std::filesystem;
using client::Client;
using testing::ServerProcess;
using testing::TempDir;

constexpr int kReplicas = 3;
constexpr int kClients = 50;
constexpr int kJobsPerClient = 4;
constexpr int kKills = 100;

int FreePort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(s);
  return ntohs(a.sin_port);
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::size_t Count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

class Farm {
 public:
  Farm(std::string store, std::string dir) : store_(std::move(store)), dir_(std::move(dir)) {
    for (int i = 0; i < kReplicas; ++i) ports_.push_back(FreePort());
    replicas_.resize(kReplicas);
  }
  bool Start(int i) {
    auto p = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_ + "/shared",
                                  {"--listen", "127.0.0.1:" + std::to_string(ports_[i]), "--store", store_, "--replica-id",
                                   "r" + std::to_string(i), "--workers", "1", "--threads-per-job", "1", "--lease-seconds", "2",
                                   "--grace-seconds", "0", "--queue-bound", "1000"},
                                  dir_ + "/r" + std::to_string(i));
    std::lock_guard lock(mu_);
    replicas_[i] = std::move(p);
    return replicas_[i] != nullptr;
  }
  void Kill(int i) {
    std::lock_guard lock(mu_);
    if (replicas_[i]) replicas_[i]->Kill();
  }
  std::string Address(int i) const { return "127.0.0.1:" + std::to_string(ports_[i]); }
  std::string Logs() const {
    std::string all;
    for (int i = 0; i < kReplicas; ++i) all += ReadText(dir_ + "/r" + std::to_string(i) + "/server.log");
    return all;
  }
  void StopAll() {
    std::lock_guard lock(mu_);
    for (auto& r : replicas_)
      if (r) r->Terminate(30000);
  }

 private:
  const std::string store_, dir_;
  std::vector<int> ports_;
  std::mutex mu_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
};

// A client of the farm: each call goes to a random replica and moves on to the next one when
// that replica is down.
class FarmClient {
 public:
  FarmClient(const Farm& farm, unsigned seed) : farm_(farm), rng_(seed) {
    for (int i = 0; i < kReplicas; ++i) {
      client::ClientOptions o;
      o.server = farm.Address(i);
      o.rpc_timeout_ms = 5000;
      o.max_retries = 0;
      o.retry_backoff_ms = 20;
      clients_.push_back(std::move(Client::Connect(o)).value());
    }
  }
  template <class F>
  auto Call(F&& f) -> decltype(f(std::declval<Client&>())) {
    decltype(f(std::declval<Client&>())) r = absl::UnavailableError("no replica answered");
    for (int tries = 0; tries < 600; ++tries) {
      r = f(*clients_[rng_() % kReplicas]);
      if (r.ok() || (r.status().code() != absl::StatusCode::kUnavailable &&
                     r.status().code() != absl::StatusCode::kDeadlineExceeded))
        return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return r;
  }

 private:
  const Farm& farm_;
  std::mt19937 rng_;
  std::vector<std::unique_ptr<Client>> clients_;
};

TEST(ReplicasFaultTest, TwoHundredJobsSurviveAHundredKillsOfRandomReplicas) {
  std::string why;
  auto pg = testing::TestPostgres::Create(why);
  if (!pg) {
    if (testing::PostgresRequired()) FAIL() << why;
    GTEST_SKIP() << why;
  }
  TempDir dir("replicas_fault");
  const std::string scene = dir.path() + "/tiny.ply";
  ASSERT_TRUE(WritePly(scene, testing::GenerateGlyphPlate({.copies_per_type = 2, .spacing = 0.02, .seed = 4}).cloud).ok());
  Farm farm(pg->url(), dir.path());
  for (int i = 0; i < kReplicas; ++i) ASSERT_TRUE(farm.Start(i));
  std::string upload_id;
  {
    FarmClient c(farm, 1);
    auto up = c.Call([&](Client& cl) { return cl.Upload(scene); });
    ASSERT_TRUE(up.ok()) << up.status();
    upload_id = up->upload_id();
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<int> kills{0};
  std::thread chaos([&] {
    std::mt19937 rng(7);
    while (kills < kKills) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50 + rng() % 250));
      const int i = static_cast<int>(rng() % kReplicas);
      farm.Kill(i);
      ++kills;
      EXPECT_TRUE(farm.Start(i)) << "replica " << i << " did not restart";
    }
  });
  std::mutex mu;
  std::map<std::string, std::string> job_of_key;  // idempotency key -> job id
  std::atomic<int> client_errors{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      FarmClient fc(farm, 100 + c);
      std::vector<std::string> ids;
      for (int k = 0; k < kJobsPerClient; ++k) {
        v1::SubmitJobRequest r;
        r.set_upload_id(upload_id);
        r.set_kind(v1::JOB_KIND_FEATURES);
        r.set_idempotency_key("client-" + std::to_string(c) + "-job-" + std::to_string(k));
        auto job = fc.Call([&](Client& cl) { return cl.Submit(r); });
        if (!job.ok()) {
          ++client_errors;
          ADD_FAILURE() << "submit: " << job.status();
          continue;
        }
        ids.push_back(job->id());
        std::lock_guard lock(mu);
        job_of_key[r.idempotency_key()] = job->id();
      }
      for (const std::string& id : ids) {
        for (;;) {
          auto j = fc.Call([&](Client& cl) { return cl.GetJob(id); });
          if (!j.ok()) {
            ++client_errors;
            ADD_FAILURE() << "GetJob " << id << ": " << j.status();
            break;
          }
          if (j->state() == v1::JOB_STATE_SUCCEEDED) break;
          if (j->state() == v1::JOB_STATE_FAILED || j->state() == v1::JOB_STATE_CANCELLED) {
            ADD_FAILURE() << id << " ended " << v1::JobState_Name(j->state()) << ": " << j->error().message();
            break;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
      }
    });
  }
  for (auto& t : clients) t.join();
  const int kills_while_jobs_ran = kills.load();
  const double jobs_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  chaos.join();
  EXPECT_EQ(client_errors.load(), 0);
  ASSERT_EQ(job_of_key.size(), static_cast<std::size_t>(kClients * kJobsPerClient));

  // Stop every replica, start them once more (a start removes the attempts killed mid-write),
  // then check the store and the data directory.
  farm.StopAll();
  for (int i = 0; i < kReplicas; ++i) ASSERT_TRUE(farm.Start(i));
  farm.StopAll();
  PGconn* conn = PQconnectdb(pg->url().c_str());
  ASSERT_EQ(PQstatus(conn), CONNECTION_OK);
  PGresult* r = PQexec(conn, "SELECT id, state FROM symscan_jobs ORDER BY id");
  ASSERT_EQ(PQresultStatus(r), PGRES_TUPLES_OK);
  std::map<std::string, int> state;
  for (int i = 0; i < PQntuples(r); ++i) state[PQgetvalue(r, i, 0)] = std::atoi(PQgetvalue(r, i, 1));
  PQclear(r);
  PQfinish(conn);
  EXPECT_EQ(state.size(), job_of_key.size());  // one job per key: retried submits were deduplicated
  const std::string logs = farm.Logs();
  int lost = 0, twice = 0, attempts_total = 0, max_attempts = 0, bad_dirs = 0;
  FarmClient check(farm, 9);
  for (int i = 0; i < kReplicas; ++i) ASSERT_TRUE(farm.Start(i));
  for (const auto& [key, id] : job_of_key) {
    if (state[id] != v1::JOB_STATE_SUCCEEDED) ++lost;
    auto j = check.Call([&](Client& cl) { return cl.GetJob(id); });
    ASSERT_TRUE(j.ok()) << j.status();
    // Published once, by the attempt the store records (a stale attempt's publish would show
    // up as a second line or another attempt number; a SIGKILL may also cut the line off).
    const std::size_t lines = Count(logs, "job=" + id + " event=succeeded");
    const std::size_t by_final = Count(logs, "job=" + id + " event=succeeded attempt=" + std::to_string(j->attempts()) + " ");
    if (lines > 1 || lines != by_final) ++twice;
    attempts_total += j->attempts();
    max_attempts = std::max(max_attempts, j->attempts());
    std::vector<std::string> entries;
    for (const auto& e : fs::directory_iterator(dir.path() + "/shared/results/" + id)) entries.push_back(e.path().filename().string());
    if (entries != std::vector<std::string>{std::to_string(j->attempts())}) {
      ++bad_dirs;
      ADD_FAILURE() << id << ": result directory holds " << ::testing::PrintToString(entries) << ", attempts " << j->attempts();
    }
  }
  farm.StopAll();
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(twice, 0);
  EXPECT_EQ(bad_dirs, 0);
  EXPECT_EQ(kills.load(), kKills);
  std::printf("fault test: %d jobs by %d clients on %d replicas, %d SIGKILLs (%d while jobs ran); all jobs done in %.1f s; lost %d, published by a wrong or second attempt %d, "
              "inconsistent result dirs %d; attempts %d (max %d per job); lease requeues %zu, recovered at restart %zu, "
              "fenced publishes %zu\n",
              kClients * kJobsPerClient, kClients, kReplicas, kills.load(), kills_while_jobs_ran, jobs_s, lost, twice, bad_dirs, attempts_total,
              max_attempts, Count(logs, "reason=lease_expired"), Count(logs, "event=recovered"),
              Count(logs, "event=finish_refused") + Count(logs, "event=abandoned"));
}

// Runs `command` with popen; its first output line, or empty on failure.
std::string RunCommand(const std::string& command) {
  std::FILE* f = ::popen(command.c_str(), "r");
  if (!f) return "";
  char line[512] = {};
  const bool got = std::fgets(line, sizeof line, f) != nullptr;
  const int rc = ::pclose(f);
  if (!got || rc != 0) return "";
  std::string s(line);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

// The store itself goes away: PostgreSQL of its own (tests/support/postgres_cluster.sh) is
// restarted twice, cutting every connection, while 40 jobs run on the three replicas.
TEST(ReplicasFaultTest, JobsSurviveRestartsOfPostgres) {
  std::string why;
  if (!std::getenv("SYMSCAN_TEST_POSTGRES") && !testing::PostgresRequired())
    GTEST_SKIP() << "SYMSCAN_TEST_POSTGRES is not set (./dev.sh test runs this with a cluster of its own)";
  TempDir dir("pg_restart");
  const std::string script = std::string(SYMSCAN_SOURCE_DIR) + "/tests/support/postgres_cluster.sh";
  const std::string cluster = dir.path() + "/pg";
  const std::string url = RunCommand(script + " start " + cluster);
  ASSERT_FALSE(url.empty()) << "could not start a PostgreSQL cluster with " << script;
  const std::string scene = dir.path() + "/tiny.ply";
  ASSERT_TRUE(WritePly(scene, testing::GenerateGlyphPlate({.copies_per_type = 2, .spacing = 0.02, .seed = 4}).cloud).ok());
  Farm farm(url, dir.path());
  for (int i = 0; i < kReplicas; ++i) ASSERT_TRUE(farm.Start(i));
  FarmClient c(farm, 3);
  auto up = c.Call([&](Client& cl) { return cl.Upload(scene); });
  ASSERT_TRUE(up.ok()) << up.status();
  std::vector<std::string> ids;
  for (int k = 0; k < 40; ++k) {
    v1::SubmitJobRequest r;
    r.set_upload_id(up->upload_id());
    r.set_kind(v1::JOB_KIND_FEATURES);
    r.set_idempotency_key("restart-" + std::to_string(k));
    auto job = c.Call([&](Client& cl) { return cl.Submit(r); });
    ASSERT_TRUE(job.ok()) << job.status();
    ids.push_back(job->id());
  }
  for (int restart = 0; restart < 2; ++restart) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    ASSERT_FALSE(RunCommand(script + " restart " + cluster + " && echo restarted").empty()) << "restart failed";
  }
  int succeeded = 0, wrong_publish = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  for (const std::string& id : ids) {
    for (;;) {
      auto j = c.Call([&](Client& cl) { return cl.GetJob(id); });
      ASSERT_TRUE(j.ok()) << j.status();
      if (j->state() == v1::JOB_STATE_SUCCEEDED) {
        ++succeeded;
        break;
      }
      ASSERT_TRUE(j->state() == v1::JOB_STATE_QUEUED || j->state() == v1::JOB_STATE_RUNNING)
          << id << " ended " << v1::JobState_Name(j->state()) << ": " << j->error().message();
      ASSERT_LT(std::chrono::steady_clock::now(), deadline) << id << " did not finish";
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  const std::string logs = farm.Logs();
  for (const std::string& id : ids) {
    auto j = c.Call([&](Client& cl) { return cl.GetJob(id); });
    ASSERT_TRUE(j.ok());
    const std::size_t lines = Count(logs, "job=" + id + " event=succeeded");
    if (lines != 1 || Count(logs, "job=" + id + " event=succeeded attempt=" + std::to_string(j->attempts()) + " ") != 1) ++wrong_publish;
    EXPECT_TRUE(fs::exists(dir.path() + "/shared/results/" + id + "/" + std::to_string(j->attempts()) + "/stored_result.pb")) << id;
  }
  farm.StopAll();
  RunCommand(script + " stop " + cluster);
  EXPECT_EQ(succeeded, 40);
  EXPECT_EQ(wrong_publish, 0);
  std::printf("PostgreSQL restarted twice under 40 jobs on %d replicas: %d succeeded, %d published by a wrong or second attempt; "
              "store errors logged %zu\n",
              kReplicas, succeeded, wrong_publish, Count(logs, "PostgresJobStore"));
}

}  // namespace
}  // namespace symscan
