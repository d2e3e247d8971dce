// JobRunner with real parts: a SQLite job store and upload files in a temporary directory,
// JobEvents, and the engine running generated scans. Covers success (the published result
// directory and the event sequence), failures stored with the job, cancel, shutdown requeue,
// server paths, and the cleanup of half-written results at start.
#include "server/jobs/job_runner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "engine/io/ply_writer.h"
#include "server/convert/status.h"
#include "server/store/sqlite_job_store.h"
#include "server/uploads/sha256.h"
#include "symscan/v1/stored_result.pb.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/json_schema.h"
#include "tests/support/test_files.h"

namespace symscan::server {
namespace {
namespace fs = std::filesystem;

// Every event published for one job, with a wait that has a deadline.
class EventLog {
 public:
  EventLog(JobEvents& events, const std::string& id, std::function<void(const v1::JobEvent&)> also = {})
      : events_(events), also_(std::move(also)) {
    token_ = events_.Subscribe(id, [this](const v1::JobEvent& e) {
      if (also_) also_(e);
      std::lock_guard lock(mu_);
      seen_.push_back(e);
      cv_.notify_all();
    });
  }
  ~EventLog() { events_.Unsubscribe(token_); }
  // Waits up to `seconds` for an event satisfying `pred`; false on timeout.
  bool WaitFor(const std::function<bool(const v1::JobEvent&)>& pred, int seconds = 300) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, std::chrono::seconds(seconds), [&] {
      for (const auto& e : seen_)
        if (pred(e)) return true;
      return false;
    });
  }
  bool WaitFinished() { return WaitFor([](const v1::JobEvent& e) { return e.has_finished(); }); }
  std::vector<v1::JobEvent> seen() {
    std::lock_guard lock(mu_);
    return seen_;
  }

 private:
  JobEvents& events_;
  std::function<void(const v1::JobEvent&)> also_;
  std::uint64_t token_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<v1::JobEvent> seen_;
};

class JobRunnerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes_ = new testing::TempDir();
    // Small: detection takes about a second. Large: long enough to act on a running job.
    WriteScene(scenes_->File("small.ply"), {.copies_per_type = 3, .spacing = 0.012, .seed = 3});
    WriteScene(scenes_->File("large.ply"), {.copies_per_type = 4, .spacing = 0.008, .seed = 5});
  }
  static void TearDownTestSuite() {
    delete scenes_;
    scenes_ = nullptr;
  }
  static void WriteScene(const std::string& path, const testing::GlyphPlateOptions& o) {
    ASSERT_TRUE(WritePly(path, testing::GenerateGlyphPlate(o).cloud).ok());
  }

  void SetUp() override {
    fs::create_directories(tmp_.path() / "data/uploads");
    fs::create_directories(tmp_.path() / "root/scans");
    auto store = SqliteJobStore::Open(tmp_.File("data/jobs.db"));
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    store_ = std::move(store).value();
    uploads_ = std::make_unique<UploadFiles>(tmp_.File("data/uploads"), *store_, 1ull << 30);
  }
  void TearDown() override { runner_.reset(); }

  void StartRunner(int workers = 1) {
    runner_ = std::make_unique<JobRunner>(*store_, events_, *uploads_,
                                          JobRunnerOptions{.data_dir = tmp_.File("data"), .data_root = tmp_.File("root"),
                                                           .workers = workers, .threads_per_job = 2});
    runner_->Start();
  }
  // A completed upload of `bytes` named `name`.
  std::string Upload(const std::string& bytes, const std::string& name) {
    auto s = uploads_->Start("", name, bytes.size(), NowMs());
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    if (!s.ok()) return "";
    EXPECT_TRUE((*s)->Append(0, bytes).ok());
    EXPECT_TRUE((*s)->Finish(*Sha256Hex(bytes)).ok());
    return (*s)->record().id;
  }
  v1::Job Queue(const std::string& id, const std::string& upload_id, const std::string& server_path = "",
                v1::JobKind kind = v1::JOB_KIND_DETECT) {
    v1::Job j;
    j.set_id(id);
    j.set_kind(kind);
    j.mutable_parameters()->set_seed(2);
    if (!upload_id.empty()) j.set_upload_id(upload_id);
    if (!server_path.empty()) j.set_server_path(server_path);
    j.set_create_time_ms(NowMs());
    auto created = store_->CreateJob(j, 100);
    EXPECT_TRUE(created.ok()) << created.status().ToString();
    return created.ok() ? created->job : v1::Job();
  }
  v1::Job Stored(const std::string& id) {
    auto j = store_->GetJob(id);
    EXPECT_TRUE(j.ok()) << j.status().ToString();
    return j.ok() ? *j : v1::Job();
  }

  static testing::TempDir* scenes_;
  testing::TempDir tmp_;
  std::unique_ptr<SqliteJobStore> store_;
  JobEvents events_;
  std::unique_ptr<UploadFiles> uploads_;
  std::unique_ptr<JobRunner> runner_;
};
testing::TempDir* JobRunnerTest::scenes_ = nullptr;

TEST_F(JobRunnerTest, AnUploadedScanRunsAndItsResultIsPublished) {
  const std::string upload = Upload(testing::ReadFile(scenes_->File("small.ply")), "plate.ply");
  Queue("j-ok", upload);
  EventLog log(events_, "j-ok");
  StartRunner();
  ASSERT_TRUE(log.WaitFinished());
  const std::vector<v1::JobEvent> seen = log.seen();
  ASSERT_GE(seen.size(), 3u);
  EXPECT_TRUE(seen.front().has_started());
  EXPECT_TRUE(seen.back().has_finished());
  EXPECT_EQ(seen.back().finished().state(), v1::JOB_STATE_SUCCEEDED) << seen.back().finished().error().message();
  std::size_t stages = 0;
  for (const auto& e : seen) {
    EXPECT_GT(e.time_ms(), 0);
    stages += e.has_stage() ? 1 : 0;
  }
  EXPECT_GT(stages, 2u);

  const v1::Job job = Stored("j-ok");
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(job.attempts(), 1);
  EXPECT_EQ(job.percent(), 100);  // the last stage, finished
  EXPECT_FALSE(job.stage().empty());
  // All or nothing: the result directory and its stored result, no temporary left.
  const std::string dir = runner_->ResultDir(job);
  EXPECT_EQ(dir, tmp_.File("data/results/j-ok/1"));  // per attempt
  EXPECT_TRUE(fs::exists(dir + "/stored_result.pb"));
  EXPECT_TRUE(fs::exists(dir + "/out/result.json"));
  EXPECT_TRUE(testing::MatchesResultSchema(dir + "/out/result.json"));
  EXPECT_TRUE(fs::exists(dir + "/out/labels.ply"));
  EXPECT_FALSE(fs::exists(dir + ".tmp"));
  v1::StoredResult stored;
  ASSERT_TRUE(stored.ParseFromString(testing::ReadFile(dir + "/stored_result.pb")));
  EXPECT_EQ(stored.manifest().kind(), v1::JOB_KIND_DETECT);
  EXPECT_GE(stored.manifest().symmetries(), 1u);
  for (const v1::ResultFile& f : stored.files()) EXPECT_EQ(f.sha256(), *Sha256File(dir + "/out/" + f.name())) << f.name();

  runner_->RemoveResult("j-ok");
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(fs::exists(tmp_.File("data/results/j-ok")));
}

TEST_F(JobRunnerTest, AFailureIsStoredWithTheJobAndLeavesNoResult) {
  // Truncated binary PLY: the reader's DATA_LOSS becomes the job's error.
  const std::string upload = Upload(
      "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\nabc",
      "broken.ply");
  Queue("j-bad", upload);
  Queue("j-gone", "", "scans/missing.ply");
  EventLog bad(events_, "j-bad"), gone(events_, "j-gone");
  StartRunner();
  ASSERT_TRUE(bad.WaitFinished());
  ASSERT_TRUE(gone.WaitFinished());
  const v1::Job b = Stored("j-bad");
  EXPECT_EQ(b.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(b.error().code(), ToRpcCode(StatusCode::kDataLoss)) << b.error().message();
  EXPECT_NE(b.error().message().find("broken.ply"), std::string::npos) << b.error().message();
  EXPECT_EQ(bad.seen().back().finished().error().code(), b.error().code());
  const v1::Job g = Stored("j-gone");
  EXPECT_EQ(g.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(g.error().code(), ToRpcCode(StatusCode::kNotFound)) << g.error().message();
  for (const char* id : {"j-bad", "j-gone"}) {
    EXPECT_FALSE(fs::exists(runner_->ResultDir(Stored(id)))) << id;
    EXPECT_FALSE(fs::exists(runner_->ResultDir(Stored(id)) + ".tmp")) << id;
  }
}

TEST_F(JobRunnerTest, ServerPathsAreReadUnderTheDataRoot) {
  fs::copy_file(scenes_->File("small.ply"), tmp_.path() / "root/scans/plate.ply");
  Queue("j-path", "", "scans/plate.ply", v1::JOB_KIND_FEATURES);
  EventLog log(events_, "j-path");
  StartRunner();
  ASSERT_TRUE(log.WaitFinished());
  EXPECT_EQ(Stored("j-path").state(), v1::JOB_STATE_SUCCEEDED) << Stored("j-path").error().message();
  EXPECT_TRUE(fs::exists(runner_->ResultDir(Stored("j-path")) + "/out/stats.json"));
}

TEST_F(JobRunnerTest, CancelStopsARunningJob) {
  const std::string upload = Upload(testing::ReadFile(scenes_->File("large.ply")), "plate.ply");
  Queue("j-cancel", upload);
  // Cancelled as soon as it starts, as CancelJob does: the store records the request, the
  // runner stops the engine.
  EventLog log(events_, "j-cancel", [this](const v1::JobEvent& e) {
    if (!e.has_started()) return;
    EXPECT_TRUE(store_->CancelJob("j-cancel", NowMs()).ok());
    runner_->Cancel("j-cancel");
  });
  StartRunner();
  ASSERT_TRUE(log.WaitFinished());
  const v1::Job job = Stored("j-cancel");
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(job.error().code(), ToRpcCode(StatusCode::kCancelled));
  EXPECT_FALSE(fs::exists(runner_->ResultDir(job)));
  EXPECT_EQ(runner_->running(), 0);
}

TEST_F(JobRunnerTest, DrainRequeuesAJobStillRunningAtTheDeadline) {
  const std::string upload = Upload(testing::ReadFile(scenes_->File("large.ply")), "plate.ply");
  Queue("j-drain", upload);
  EventLog log(events_, "j-drain");
  StartRunner();
  ASSERT_TRUE(log.WaitFor([](const v1::JobEvent& e) { return e.has_stage(); }));
  EXPECT_EQ(runner_->running(), 1);
  runner_->Drain(0);
  EXPECT_EQ(runner_->running(), 0);
  const v1::Job job = Stored("j-drain");
  EXPECT_EQ(job.state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(job.attempts(), 1);
  EXPECT_FALSE(fs::exists(runner_->ResultDir(job)));
  EXPECT_FALSE(fs::exists(runner_->ResultDir(job) + ".tmp"));
  const std::vector<v1::JobEvent> seen = log.seen();
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(seen.back().has_message());
  EXPECT_NE(seen.back().message().find("requeued"), std::string::npos);
  for (const auto& e : seen) EXPECT_FALSE(e.has_finished());
}

TEST_F(JobRunnerTest, StartRemovesOnlyResultsThatCanNeverBePublished) {
  const fs::path results = tmp_.path() / "data/results";
  // j-live: attempt 1 runs on another replica sharing the data directory, writing 1.tmp.
  Queue("j-live", "");
  ASSERT_TRUE(store_->ClaimNextJob(NowMs(), LeaseOptions{"replica-b", 600000}).ok());
  // j-done: attempt 1 succeeded; 0/ is a stale attempt's directory.
  Queue("j-done", "");
  auto done = store_->ClaimNextJob(NowMs(), LeaseOptions{"replica-b", 600000});
  ASSERT_TRUE(done.ok() && done->has_value());
  ASSERT_TRUE(store_->FinishJob("j-done", 1, v1::JOB_STATE_SUCCEEDED, v1::JobError(), NowMs()).ok());
  for (const char* d : {"j-old.tmp/out", "j-live/1.tmp/out", "j-done/1/out", "j-done/0/out", "j-gone/1/out"})
    fs::create_directories(results / d);
  StartRunner(/*workers=*/0);
  EXPECT_FALSE(fs::exists(results / "j-old.tmp"));   // the single-directory layout's leftover
  EXPECT_TRUE(fs::exists(results / "j-live/1.tmp"));  // still being written elsewhere
  EXPECT_TRUE(fs::exists(results / "j-done/1"));      // the published result
  EXPECT_FALSE(fs::exists(results / "j-done/0"));     // an attempt that lost
  EXPECT_FALSE(fs::exists(results / "j-gone"));       // its job was deleted
  EXPECT_EQ(runner_->ResultDir(Stored("j-done")), (results / "j-done/1").string());
}

TEST_F(JobRunnerTest, AJobWhoseLeaseWasLostStopsAndPublishesNothing) {
  const std::string upload = Upload(testing::ReadFile(scenes_->File("large.ply")), "plate.ply");
  Queue("j-lost", upload);
  EventLog log(events_, "j-lost");
  runner_ = std::make_unique<JobRunner>(*store_, events_, *uploads_,
                                        JobRunnerOptions{.data_dir = tmp_.File("data"), .workers = 1, .threads_per_job = 2,
                                                         .replica_id = "replica-a", .lease_ms = 60000, .heartbeat_ms = 50});
  runner_->Start();
  ASSERT_TRUE(log.WaitFor([](const v1::JobEvent& e) { return e.has_stage(); }));
  // As if this replica had stalled past its lease: another replica's sweep requeues the job
  // and replica-b claims it (attempt 2).
  auto expired = store_->RequeueExpiredLeases(NowMs() + 3'600'000);
  ASSERT_TRUE(expired.ok());
  ASSERT_EQ(expired->requeued, std::vector<std::string>{"j-lost"});
  auto taken = store_->ClaimNextJob(NowMs(), LeaseOptions{"replica-b", 3'600'000});
  ASSERT_TRUE(taken.ok() && taken->has_value());
  ASSERT_EQ((*taken)->attempts(), 2);
  // The heartbeat finds attempt 1 fenced: the engine stops, nothing is published or finished.
  for (int i = 0; i < 3000 && runner_->running() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(runner_->running(), 0);
  const v1::Job job = Stored("j-lost");
  EXPECT_EQ(job.state(), v1::JOB_STATE_RUNNING);  // replica-b's attempt
  EXPECT_EQ(job.attempts(), 2);
  EXPECT_FALSE(fs::exists(tmp_.File("data/results/j-lost/1")));
  EXPECT_FALSE(fs::exists(tmp_.File("data/results/j-lost/1.tmp")));
  for (const auto& e : log.seen()) EXPECT_FALSE(e.has_finished());
  // replica-b's attempt is the one that can finish.
  EXPECT_TRUE(store_->FinishJob("j-lost", 2, v1::JOB_STATE_SUCCEEDED, v1::JobError(), NowMs()).ok());
}

TEST_F(JobRunnerTest, ThreadsPerJobDefaultsToTheHardwareSharedByTheWorkers) {
  JobRunner explicit_threads(*store_, events_, *uploads_, {.data_dir = tmp_.File("data"), .workers = 2, .threads_per_job = 3});
  EXPECT_EQ(explicit_threads.threads_per_job(), 3);
  JobRunner shared(*store_, events_, *uploads_, {.data_dir = tmp_.File("data"), .workers = 1000});
  EXPECT_EQ(shared.threads_per_job(), 1);
}

}  // namespace
}  // namespace symscan::server
