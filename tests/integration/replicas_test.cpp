// Several real symscan-server processes sharing one PostgreSQL store and one data directory
// (tests/support/test_postgres.h), driven by the real SDK over loopback: a job submitted to
// one replica runs on another and is watched, fetched, cancelled and deleted from any;
// SIGTERM hands a running job to another replica; a replica stopped (SIGSTOP) past its lease
// is fenced and never publishes over the attempt that replaced it.
#include <signal.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "client/sdk/symscan_client.h"
#include "engine/io/ply_writer.h"
#include "server/objects/s3_object_store.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/server_process.h"
#include "tests/support/test_postgres.h"

namespace symscan {
namespace {
namespace fs = std::filesystem;
using client::Client;
using testing::ServerProcess;
using testing::TempDir;

class ReplicasTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes_ = new TempDir("replica_scenes");
    ASSERT_TRUE(WritePly(scenes_->path() + "/small.ply",
                         testing::GenerateGlyphPlate({.copies_per_type = 3, .spacing = 0.012, .seed = 3}).cloud).ok());
    ASSERT_TRUE(WritePly(scenes_->path() + "/large.ply",
                         testing::GenerateGlyphPlate({.copies_per_type = 4, .spacing = 0.008, .seed = 5}).cloud).ok());
  }
  static void TearDownTestSuite() {
    delete scenes_;
    scenes_ = nullptr;
  }
  void SetUp() override {
    std::string why;
    pg_ = testing::TestPostgres::Create(why);
    if (!pg_) {
      if (testing::PostgresRequired()) FAIL() << why;
      GTEST_SKIP() << why;
    }
  }
  static std::string Small() { return scenes_->path() + "/small.ply"; }
  static std::string Large() { return scenes_->path() + "/large.ply"; }

  // A replica named `name` on the shared store and data directory.
  std::unique_ptr<ServerProcess> StartReplica(const std::string& name, std::vector<std::string> args) {
    std::vector<std::string> all = {"--store", pg_->url(), "--replica-id", name, "--threads-per-job", "1"};
    all.insert(all.end(), args.begin(), args.end());
    auto p = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/shared", all, dir_.path() + "/" + name);
    EXPECT_NE(p, nullptr);
    return p;
  }
  static std::unique_ptr<Client> ClientOf(const ServerProcess& p) {
    client::ClientOptions o;
    o.server = p.address();
    o.retry_backoff_ms = 50;
    auto c = Client::Connect(o);
    EXPECT_TRUE(c.ok()) << c.status();
    return c.ok() ? std::move(c).value() : nullptr;
  }
  static v1::Job Submit(Client& c, const std::string& scene) {
    auto up = c.Upload(scene);
    EXPECT_TRUE(up.ok()) << up.status();
    v1::SubmitJobRequest r;
    r.set_upload_id(up.ok() ? up->upload_id() : "");
    r.set_kind(v1::JOB_KIND_DETECT);
    r.mutable_parameters()->set_seed(2);
    auto job = c.Submit(r);
    EXPECT_TRUE(job.ok()) << job.status();
    return job.ok() ? *job : v1::Job();
  }
  // Polls GetJob on `c` until `pred` holds (at most `seconds`).
  static v1::Job WaitUntil(Client& c, const std::string& id, const std::function<bool(const v1::Job&)>& pred, int seconds = 180) {
    v1::Job last;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      if (auto j = c.GetJob(id); j.ok()) {
        last = *j;
        if (pred(last)) return last;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "job " << id << " never reached the expected state; last " << v1::JobState_Name(last.state());
    return last;
  }
  static std::size_t Count(const std::string& log, const std::string& needle) {
    std::size_t n = 0;
    for (auto p = log.find(needle); p != std::string::npos; p = log.find(needle, p + 1)) ++n;
    return n;
  }

  static TempDir* scenes_;
  TempDir dir_{"replicas"};
  std::unique_ptr<testing::TestPostgres> pg_;
};
TempDir* ReplicasTest::scenes_ = nullptr;

TEST_F(ReplicasTest, AJobSubmittedToOneReplicaRunsOnAnotherAndAnyReplicaServesIt) {
  auto front = StartReplica("front", {"--workers", "0"});  // queues, runs nothing
  auto worker = StartReplica("worker", {"--workers", "1"});
  ASSERT_TRUE(front && worker);
  auto a = ClientOf(*front), b = ClientOf(*worker);
  const v1::Job job = Submit(*a, Small());
  // Watched on the replica that does not run it.
  std::vector<v1::JobEvent> events;
  auto end = a->Watch(job.id(), [&](const v1::JobEvent& e) { events.push_back(e); });
  ASSERT_TRUE(end.ok()) << end.status() << "\n" << worker->Log();
  EXPECT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message();
  ASSERT_FALSE(events.empty());
  EXPECT_TRUE(events.back().has_finished());
  int started = 0, finished = 0, stages = 0;
  for (const auto& e : events) {
    started += e.has_started();
    finished += e.has_finished();
    stages += e.has_stage();
  }
  EXPECT_EQ(started, 1);
  EXPECT_EQ(finished, 1);
  EXPECT_GE(stages, 1);
  EXPECT_EQ(Count(worker->Log(), "job=" + job.id() + " event=succeeded"), 1u);
  EXPECT_EQ(Count(front->Log(), "job=" + job.id() + " event=started"), 0u);
  // Results, job and upload from either replica.
  auto ma = a->FetchResults(job.id(), dir_.path() + "/out-a");
  auto mb = b->FetchResults(job.id(), dir_.path() + "/out-b");
  ASSERT_TRUE(ma.ok()) << ma.status();
  ASSERT_TRUE(mb.ok()) << mb.status();
  EXPECT_EQ(ma->SerializeAsString(), mb->SerializeAsString());
  EXPECT_TRUE(fs::exists(dir_.path() + "/out-a/result.json"));
  EXPECT_EQ(b->GetJob(job.id())->state(), v1::JOB_STATE_SUCCEEDED);
  auto up = b->QueryUpload(job.upload_id());
  ASSERT_TRUE(up.ok()) << up.status();
  EXPECT_TRUE(up->complete());
}

TEST_F(ReplicasTest, CancelAndDeleteOnOneReplicaActOnAJobRunningOnAnother) {
  auto front = StartReplica("front", {"--workers", "0"});
  auto worker = StartReplica("worker", {"--workers", "1"});
  ASSERT_TRUE(front && worker);
  auto a = ClientOf(*front), b = ClientOf(*worker);
  const v1::Job job = Submit(*a, Large());
  WaitUntil(*a, job.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  auto c = a->Cancel(job.id());
  ASSERT_TRUE(c.ok()) << c.status();
  // The worker hears of it (NOTIFY) and stops the engine.
  const v1::Job end = WaitUntil(*a, job.id(), [](const v1::Job& j) { return j.state() != v1::JOB_STATE_RUNNING; }, 120);
  EXPECT_EQ(end.state(), v1::JOB_STATE_CANCELLED) << end.error().message();
  EXPECT_NE(worker->Log().find("job=" + job.id() + " event=cancelled"), std::string::npos) << worker->Log();
  ASSERT_TRUE(b->Delete(job.id()).ok());
  EXPECT_EQ(a->GetJob(job.id()).status().code(), absl::StatusCode::kNotFound);
  EXPECT_FALSE(fs::exists(dir_.path() + "/shared/results/" + job.id()));
}

TEST_F(ReplicasTest, SigtermOnOneReplicaHandsItsRunningJobToAnother) {
  auto first = StartReplica("first", {"--workers", "1", "--grace-seconds", "0.2"});
  ASSERT_TRUE(first);
  auto a = ClientOf(*first);
  const v1::Job job = Submit(*a, Large());
  WaitUntil(*a, job.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  auto second = StartReplica("second", {"--workers", "1"});
  ASSERT_TRUE(second);
  auto b = ClientOf(*second);
  EXPECT_EQ(first->Terminate(60000), 0) << first->Log();
  EXPECT_NE(first->Log().find("job=" + job.id() + " event=requeued"), std::string::npos) << first->Log();
  auto end = b->Watch(job.id());
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message();
  EXPECT_EQ(end->attempts(), 2);
  EXPECT_EQ(Count(second->Log(), "job=" + job.id() + " event=succeeded"), 1u);
  EXPECT_EQ(Count(first->Log(), "job=" + job.id() + " event=succeeded"), 0u);
}

TEST_F(ReplicasTest, AReplicaStoppedPastItsLeaseIsFencedAndNeverPublishes) {
  auto stalled = StartReplica("stalled", {"--workers", "1", "--lease-seconds", "1"});
  ASSERT_TRUE(stalled);
  auto a = ClientOf(*stalled);
  const v1::Job job = Submit(*a, Large());
  WaitUntil(*a, job.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING && !j.stage().empty(); });
  // A paused VM: the process stops renewing its lease.
  ASSERT_EQ(::kill(stalled->pid(), SIGSTOP), 0);
  auto other = StartReplica("other", {"--workers", "1", "--lease-seconds", "10"});
  ASSERT_TRUE(other);
  auto b = ClientOf(*other);
  // The other replica's sweep requeues the expired lease and claims attempt 2.
  WaitUntil(*b, job.id(), [](const v1::Job& j) { return j.attempts() >= 2 && j.state() == v1::JOB_STATE_RUNNING; }, 60);
  ASSERT_EQ(::kill(stalled->pid(), SIGCONT), 0);
  auto end = b->Watch(job.id());
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message();
  EXPECT_EQ(end->attempts(), 2);  // the other replica's 10 s lease does not lapse under load
  // The stalled attempt learnt it lost the job and published nothing.
  for (int i = 0; i < 500 && stalled->Log().find("job=" + job.id() + " event=abandoned") == std::string::npos &&
                  stalled->Log().find("job=" + job.id() + " event=finish_refused") == std::string::npos;
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::string log = stalled->Log();
  EXPECT_TRUE(log.find("job=" + job.id() + " event=abandoned") != std::string::npos ||
              log.find("job=" + job.id() + " event=finish_refused") != std::string::npos)
      << log;
  EXPECT_EQ(Count(log, "job=" + job.id() + " event=succeeded"), 0u);
  EXPECT_EQ(Count(other->Log(), "job=" + job.id() + " event=succeeded attempt=2"), 1u);
  std::vector<std::string> attempts;
  for (const auto& e : fs::directory_iterator(dir_.path() + "/shared/results/" + job.id()))
    attempts.push_back(e.path().filename().string());
  EXPECT_EQ(attempts, std::vector<std::string>{"2"});
  auto m = b->FetchResults(job.id(), dir_.path() + "/out");
  ASSERT_TRUE(m.ok()) << m.status();
}

// Replicas with their own data directories, sharing uploads and results through S3-compatible
// object storage (s3rver; tests/support/s3_server.sh, SYMSCAN_TEST_S3).
TEST_F(ReplicasTest, WithObjectStorageReplicasShareNoDirectory) {
  const char* endpoint = std::getenv("SYMSCAN_TEST_S3");
  if (!endpoint || !*endpoint) {
    const char* required = std::getenv("SYMSCAN_REQUIRE_S3");
    if (required && std::string(required) == "1") FAIL() << "SYMSCAN_TEST_S3 is not set";
    GTEST_SKIP() << "SYMSCAN_TEST_S3 is not set (./dev.sh test starts s3rver and sets it)";
  }
  server::S3Options so;
  so.endpoint = endpoint;
  so.bucket = "symscan-replicas-" + std::to_string(::getpid());
  so.prefix = "farm";
  so.access_key_id = so.secret_access_key = "S3RVER";
  auto objects = server::S3ObjectStore::Open(so);
  ASSERT_TRUE(objects.ok()) << objects.status().ToString();
  ASSERT_TRUE((*objects)->CreateBucket().ok());
  auto start = [&](const std::string& name, const std::string& workers) {
    std::vector<std::string> all = {"--store", pg_->url(), "--replica-id", name, "--threads-per-job", "1", "--workers", workers,
                                    "--object-store", "s3://" + so.bucket + "/farm", "--s3-endpoint", endpoint,
                                    "--s3-access-key-id", "S3RVER", "--s3-secret-access-key", "S3RVER", "--s3-part-mib", "5"};
    auto p = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/" + name + "/data", all, dir_.path() + "/" + name);
    EXPECT_NE(p, nullptr);
    return p;
  };
  auto front = start("front", "0");
  auto worker = start("worker", "1");
  ASSERT_TRUE(front && worker);
  auto a = ClientOf(*front), b = ClientOf(*worker);

  // An upload broken off on one replica is finished on the other: it starts over there.
  std::ifstream in(Small(), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 2u << 20);
  (void)a->UploadBytes("u-moved", "small.ply", bytes, 1 << 20, "");
  auto q = a->QueryUpload("u-moved");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_GT(q->committed_offset(), 0u);
  auto up = b->Upload(Small(), {}, "u-moved");
  ASSERT_TRUE(up.ok()) << up.status() << "\n" << worker->Log();
  EXPECT_NE(worker->Log().find("upload=u-moved event=restart committed=" + std::to_string(q->committed_offset())), std::string::npos)
      << worker->Log();
  auto info = (*objects)->Head("uploads/u-moved.ply");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->size, bytes.size());
  EXPECT_EQ(info->sha256, up->sha256());

  // A job submitted to the front runs on the worker; the front streams its result.
  v1::SubmitJobRequest r;
  r.set_upload_id("u-moved");
  r.set_kind(v1::JOB_KIND_DETECT);
  r.mutable_parameters()->set_seed(2);
  auto job = a->Submit(r);
  ASSERT_TRUE(job.ok()) << job.status();
  auto end = a->Watch(job->id());
  ASSERT_TRUE(end.ok()) << end.status();
  ASSERT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message() << "\n" << worker->Log();
  auto keys = (*objects)->List("results/" + job->id() + "/1/");
  ASSERT_TRUE(keys.ok());
  EXPECT_NE(std::find(keys->begin(), keys->end(), "results/" + job->id() + "/1/stored_result.pb"), keys->end());
  auto ma = a->FetchResults(job->id(), dir_.path() + "/out-a");
  auto mb = b->FetchResults(job->id(), dir_.path() + "/out-b");
  ASSERT_TRUE(ma.ok()) << ma.status() << "\n" << front->Log();
  ASSERT_TRUE(mb.ok()) << mb.status();
  EXPECT_EQ(ma->SerializeAsString(), mb->SerializeAsString());
  EXPECT_TRUE(fs::exists(dir_.path() + "/out-a/result.json"));
  // Each replica holds only its own cache: the front fetched the result, the worker the upload.
  EXPECT_TRUE(fs::exists(dir_.path() + "/front/data/results/" + job->id() + "/1/stored_result.pb"));
  EXPECT_TRUE(fs::exists(dir_.path() + "/worker/data/uploads/u-moved.ply"));
  // Deleting the job on the front removes its objects.
  ASSERT_TRUE(a->Delete(job->id()).ok());
  EXPECT_TRUE((*objects)->List("results/" + job->id() + "/")->empty());
}

}  // namespace
}  // namespace symscan
