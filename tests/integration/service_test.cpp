// The symscan service end to end: a real symscan-server process on 127.0.0.1 port 0 with a
// real SQLite store, and the real SDK over loopback. Scenes are generated glyph plates
// (tests/support/glyph_plate.h); local runs use the engine's RunJob, as `symscan detect` does.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <grpcpp/create_channel.h>
#include <nlohmann/json.hpp>

#include "client/sdk/symscan_client.h"
#include "engine/io/ply_writer.h"
#include "engine/pipeline/run_job.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/json_schema.h"
#include "tests/support/server_process.h"
#include "tests/support/test_certificates.h"

namespace symscan {
namespace {
namespace fs = std::filesystem;
using client::Client;
using testing::ServerProcess;
using testing::TempDir;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteBytes(const std::string& path, const std::string& data) {
  std::ofstream out(path, std::ios::binary);
  out << data;
}

// result.json without what legitimately differs between two runs: timings, peak memory and
// the thread count (the server caps it per job).
nlohmann::ordered_json Comparable(const std::string& json) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(json);
  j.erase("timings_s");
  j.erase("peak_memory_mb");
  j.at("parameters").erase("threads");
  return j;
}

// A raw UploadScan stream (no SDK), its start message sent: for clients that misbehave.
struct RawUpload {
  RawUpload(const std::string& address, const std::string& id, const std::string& name, std::uint64_t size)
      : stub(v1::Symscan::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()))),
        writer(stub->UploadScan(&ctx, &response)) {
    v1::UploadScanRequest start;
    start.mutable_start()->set_upload_id(id);
    start.mutable_start()->set_file_name(name);
    start.mutable_start()->set_total_size(size);
    started = writer->Write(start);
  }
  bool Chunk(std::uint64_t offset, std::string data) {
    v1::UploadScanRequest c;
    c.mutable_chunk()->set_offset(offset);
    c.mutable_chunk()->set_data(std::move(data));
    return writer->Write(c);
  }
  std::unique_ptr<v1::Symscan::Stub> stub;
  grpc::ClientContext ctx;
  v1::UploadScanResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadScanRequest>> writer;
  bool started = false;
};

// A WatchJob stream on its own connection and thread (no reconnects), recording every event:
// tests wait on what the job reports instead of sleeping.
class JobWatch {
 public:
  JobWatch(const std::string& address, const std::string& id) {
    client::ClientOptions o;
    o.server = address;
    o.max_retries = 0;
    auto c = Client::Connect(o);
    if (!c.ok()) {
      ADD_FAILURE() << c.status();
      done_.set_value();
      return;
    }
    client_ = std::move(c).value();
    thread_ = std::thread([this, id] {
      (void)client_->Watch(id, [this](const v1::JobEvent& e) {
        std::lock_guard lock(mu_);
        events_.push_back(e);
        cv_.notify_all();
      });
      done_.set_value();
    });
  }
  ~JobWatch() {
    if (thread_.joinable()) thread_.join();
  }
  // Waits up to `seconds` for an event that satisfies `pred`.
  bool WaitFor(const std::function<bool(const v1::JobEvent&)>& pred, int seconds = 120) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, std::chrono::seconds(seconds),
                        [&] { return std::any_of(events_.begin(), events_.end(), pred); });
  }
  // Waits up to `seconds` for the stream to end.
  bool WaitEnded(int seconds) { return ended_.wait_for(std::chrono::seconds(seconds)) == std::future_status::ready; }
  std::vector<v1::JobEvent> Events() {
    std::lock_guard lock(mu_);
    return events_;
  }

 private:
  std::unique_ptr<Client> client_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<v1::JobEvent> events_;  // guarded by mu_
  std::promise<void> done_;
  std::future<void> ended_ = done_.get_future();
  std::thread thread_;
};

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes_ = new TempDir("service_scenes");
    // Small: detection takes about a second. Large: long enough to act on a running job.
    WriteScene(scenes_->path() + "/small.ply", {.copies_per_type = 3, .spacing = 0.012, .seed = 3});
    WriteScene(scenes_->path() + "/large.ply", {.copies_per_type = 4, .spacing = 0.008, .seed = 5});
  }
  static void TearDownTestSuite() {
    delete scenes_;
    scenes_ = nullptr;
  }
  static void WriteScene(const std::string& path, const testing::GlyphPlateOptions& o) {
    const auto plate = testing::GenerateGlyphPlate(o);
    ASSERT_TRUE(WritePly(path, plate.cloud).ok());
  }
  static std::string Small() { return scenes_->path() + "/small.ply"; }
  static std::string Large() { return scenes_->path() + "/large.ply"; }

  void StartServer(const std::vector<std::string>& args = {}) {
    server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data", args);
    ASSERT_NE(server_, nullptr);
    Connect();
  }
  void Connect(const std::string& token = "") {
    client::ClientOptions o;
    o.server = server_->address();
    o.token = token;
    o.retry_backoff_ms = 50;
    auto c = Client::Connect(o);
    ASSERT_TRUE(c.ok());
    client_ = std::move(c).value();
  }
  std::string Upload(const std::string& path) {
    auto up = client_->Upload(path);
    EXPECT_TRUE(up.ok()) << up.status();
    return up.ok() ? up->upload_id() : "";
  }
  absl::StatusOr<v1::Job> SubmitUpload(const std::string& upload_id, const std::string& key = "", int priority = 0) {
    v1::SubmitJobRequest r;
    r.set_upload_id(upload_id);
    r.set_kind(v1::JOB_KIND_DETECT);
    r.mutable_parameters()->set_seed(2);
    r.set_idempotency_key(key);
    r.set_priority(priority);
    return client_->Submit(r);
  }
  // Polls GetJob until `state` (or a final state); returns the last job seen.
  v1::Job WaitFor(const std::string& id, v1::JobState state, int timeout_s = 120) {
    v1::Job last;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      auto j = client_->GetJob(id);
      if (j.ok()) {
        last = *j;
        if (j->state() == state || j->state() == v1::JOB_STATE_SUCCEEDED || j->state() == v1::JOB_STATE_FAILED ||
            j->state() == v1::JOB_STATE_CANCELLED)
          return last;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "job " << id << " did not reach " << v1::JobState_Name(state);
    return last;
  }

  // Starts a server with `args`, uploads `scene`, submits it and returns once it runs.
  v1::Job StartServerWithRunningJob(const std::vector<std::string>& args, const std::string& scene) {
    StartServer(args);
    auto job = SubmitUpload(Upload(scene));
    EXPECT_TRUE(job.ok()) << job.status();
    if (!job.ok()) return {};
    const v1::Job running = WaitFor(job->id(), v1::JOB_STATE_RUNNING);
    EXPECT_EQ(running.state(), v1::JOB_STATE_RUNNING);
    return running;
  }

  static TempDir* scenes_;
  TempDir dir_{"service"};
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
};
TempDir* ServiceTest::scenes_ = nullptr;

TEST_F(ServiceTest, UploadSubmitWatchResultsEqualsLocalDetect) {
  StartServer();
  const std::string id = Upload(Small());
  auto job = SubmitUpload(id);
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->state(), v1::JOB_STATE_QUEUED);
  std::vector<v1::JobEvent> events;
  auto done = client_->Watch(job->id(), [&](const v1::JobEvent& e) { events.push_back(e); });
  ASSERT_TRUE(done.ok()) << done.status();
  ASSERT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED) << done->error().message();
  ASSERT_FALSE(events.empty());
  EXPECT_TRUE(events.back().has_finished());
  bool saw_stage = false;
  for (const auto& e : events) saw_stage |= e.has_stage() && e.stage().stage() == "symmetry_detection";
  EXPECT_TRUE(saw_stage);

  const std::string remote = dir_.path() + "/remote";
  auto manifest = client_->FetchResults(job->id(), remote);
  ASSERT_TRUE(manifest.ok()) << manifest.status();
  EXPECT_GT(manifest->symmetries(), 0u);

  // The same file, seed and thread count, locally.
  const std::string local = dir_.path() + "/local";
  JobSpec spec;
  spec.detect.features.seed = 2;
  spec.input_name = "small.ply";
  ASSERT_TRUE(RunJob(Small(), spec, local).ok());
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(local)) names.push_back(e.path().filename().string());
  std::size_t remote_files = 0;
  for (const auto& e : fs::directory_iterator(remote)) {
    (void)e;
    ++remote_files;
  }
  EXPECT_EQ(remote_files, names.size());
  EXPECT_TRUE(testing::MatchesResultSchema(local + "/result.json"));
  EXPECT_TRUE(testing::MatchesResultSchema(remote + "/result.json"));
  for (const std::string& n : names) {
    ASSERT_TRUE(fs::exists(remote + "/" + n)) << n;
    if (n == "result.json") EXPECT_EQ(Comparable(ReadBytes(remote + "/" + n)), Comparable(ReadBytes(local + "/" + n)));
    else EXPECT_TRUE(ReadBytes(remote + "/" + n) == ReadBytes(local + "/" + n)) << n << " differs";
  }
  // Attaching to a finished job replays its end state.
  std::vector<v1::JobEvent> replay;
  ASSERT_TRUE(client_->Watch(job->id(), [&](const v1::JobEvent& e) { replay.push_back(e); }).ok());
  ASSERT_EQ(replay.size(), 1u);
  EXPECT_EQ(replay[0].finished().state(), v1::JOB_STATE_SUCCEEDED);
  // Every server log line about the job names it, the engine's own lines included.
  const std::string log = server_->Log();
  EXPECT_NE(log.find("job=" + job->id() + " event=succeeded"), std::string::npos);
  std::istringstream lines(log);
  std::size_t engine_lines = 0;
  for (std::string line; std::getline(lines, line);)
    if (line.find("detect: ") != std::string::npos || line.find("features: ") != std::string::npos) {
      ++engine_lines;
      EXPECT_NE(line.find("job=" + job->id()), std::string::npos) << line;
    }
  EXPECT_GT(engine_lines, 0u);
}

TEST_F(ServiceTest, InterruptedUploadResumesAfterAServerCrash) {
  StartServer();
  const std::string data = ReadBytes(Large());
  ASSERT_GT(data.size(), 3u << 20);
  const std::string sha = client::BytesSha256(data);
  // The client stops after 2.5 MiB (a broken connection, from the server's side).
  auto part = client_->UploadBytes("u-resume-test", "large.ply", data, (5u << 20) / 2, sha);
  ASSERT_TRUE(part.ok()) << part.status();
  EXPECT_EQ(part->committed_size(), (5u << 20) / 2);
  EXPECT_TRUE(part->sha256().empty());
  // Committed bytes were fsynced: they survive kill -9.
  server_->Kill();
  server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data");
  ASSERT_NE(server_, nullptr);
  Connect();
  auto q = client_->QueryUpload("u-resume-test");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->committed_offset(), (5u << 20) / 2);
  EXPECT_FALSE(q->complete());
  // Submitting an incomplete upload is refused.
  EXPECT_EQ(SubmitUpload("u-resume-test").status().code(), absl::StatusCode::kFailedPrecondition);
  auto rest = client_->UploadBytes("u-resume-test", "large.ply", data, data.size(), sha);
  ASSERT_TRUE(rest.ok()) << rest.status();
  EXPECT_EQ(rest->committed_size(), data.size());
  EXPECT_EQ(rest->sha256(), sha);
  EXPECT_EQ(ReadBytes(dir_.path() + "/data/uploads/u-resume-test.ply"), data);
  auto job = SubmitUpload("u-resume-test");
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(WaitFor(job->id(), v1::JOB_STATE_SUCCEEDED).state(), v1::JOB_STATE_SUCCEEDED);
}

TEST_F(ServiceTest, WrongSha256IsRefused) {
  StartServer();
  const std::string data = ReadBytes(Small());
  auto r = client_->UploadBytes("u-badsha", "small.ply", data, data.size(), std::string(64, '0'));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("sha256"), std::string::npos);
  auto q = client_->QueryUpload("u-badsha");
  ASSERT_TRUE(q.ok());
  EXPECT_FALSE(q->complete());
  EXPECT_EQ(SubmitUpload("u-badsha").status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(ServiceTest, OversizedUploadIsRefusedWhileItStreams) {
  StartServer({"--max-upload-bytes", "3000000"});
  // Declared too large: refused at the start.
  const std::string big(4'000'000, 'x');
  auto declared = client_->UploadBytes("u-big", "big.ply", big, big.size(), client::BytesSha256(big));
  EXPECT_EQ(declared.status().code(), absl::StatusCode::kResourceExhausted);
  // Declared small, then more bytes than declared: refused at the chunk that passes.
  RawUpload liar(server_->address(), "u-liar", "liar.ply", 1'500'000);
  ASSERT_TRUE(liar.started);
  for (std::uint64_t i = 0; i < 4; ++i)
    if (!liar.Chunk(i << 20, std::string(1 << 20, 'y'))) break;
  liar.writer->WritesDone();
  const grpc::Status s = liar.writer->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  auto q = client_->QueryUpload("u-liar");
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(q->committed_offset(), 1u << 20);  // the first chunk fit
}

TEST_F(ServiceTest, AnUploaderThatVanishesKeepsWhatItSentAndCanResume) {
  StartServer();
  const std::string data = ReadBytes(Small());
  {
    RawUpload up(server_->address(), "u-vanish", "small.ply", data.size());
    ASSERT_TRUE(up.started);
    ASSERT_TRUE(up.Chunk(0, data.substr(0, 1 << 20)));
    // Let the chunk arrive, then drop the call without closing it.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    up.ctx.TryCancel();
    (void)up.writer->Finish();
  }
  // The server syncs and commits what it received when the stream ends.
  std::uint64_t committed = 0;
  for (int i = 0; i < 500 && committed == 0; ++i) {
    auto q = client_->QueryUpload("u-vanish");
    ASSERT_TRUE(q.ok()) << q.status();
    committed = q->committed_offset();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(committed, 1u << 20);
  // The dropped stream's session may still be winding down (ABORTED: retry).
  auto rest = client_->UploadBytes("u-vanish", "small.ply", data, data.size(), client::BytesSha256(data));
  for (int i = 0; i < 20 && rest.status().code() == absl::StatusCode::kAborted; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    rest = client_->UploadBytes("u-vanish", "small.ply", data, data.size(), client::BytesSha256(data));
  }
  ASSERT_TRUE(rest.ok()) << rest.status();
  EXPECT_EQ(rest->sha256(), client::BytesSha256(data));
  EXPECT_EQ(*client_->Health(), "SERVING");
}

TEST_F(ServiceTest, IdempotentResubmissionReturnsTheSameJob) {
  StartServer({"--workers", "0"});
  const std::string id = Upload(Small());
  auto a = SubmitUpload(id, "pipeline-42");
  auto b = SubmitUpload(id, "pipeline-42");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->id(), b->id());
  auto c = SubmitUpload(id, "pipeline-43");
  ASSERT_TRUE(c.ok());
  EXPECT_NE(c->id(), a->id());
  // The same key for a different request is refused, naming the job that owns the key.
  auto clash = SubmitUpload(id, "pipeline-42", /*priority=*/5);
  EXPECT_EQ(clash.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(clash.status().message().find(a->id()), std::string::npos) << clash.status();
  auto list = client_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 100, "");
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->jobs_size(), 2);
}

TEST_F(ServiceTest, FullQueueIsResourceExhausted) {
  StartServer({"--workers", "0", "--queue-bound", "2"});
  const std::string id = Upload(Small());
  ASSERT_TRUE(SubmitUpload(id).ok());
  ASSERT_TRUE(SubmitUpload(id).ok());
  auto third = SubmitUpload(id);
  EXPECT_EQ(third.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(third.status().message().find("queue is full"), std::string::npos);
}

TEST_F(ServiceTest, CancelWorksWhileQueuedAndWhileRunning) {
  StartServer({"--workers", "1"});
  const std::string id = Upload(Large());
  auto running = SubmitUpload(id, "", 10);
  ASSERT_TRUE(running.ok());
  auto queued = SubmitUpload(id, "", 0);
  ASSERT_TRUE(queued.ok());
  ASSERT_EQ(WaitFor(running->id(), v1::JOB_STATE_RUNNING).state(), v1::JOB_STATE_RUNNING);
  auto cq = client_->Cancel(queued->id());
  ASSERT_TRUE(cq.ok()) << cq.status();
  EXPECT_EQ(cq->state(), v1::JOB_STATE_CANCELLED);
  auto cr = client_->Cancel(running->id());
  ASSERT_TRUE(cr.ok()) << cr.status();
  EXPECT_TRUE(cr->cancel_requested());
  auto end = client_->Watch(running->id());
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(end->error().code(), static_cast<int>(absl::StatusCode::kCancelled));
  EXPECT_FALSE(fs::exists(dir_.path() + "/data/results/" + running->id()));
  // Cancelling a finished job is a named precondition failure; results do not exist.
  EXPECT_EQ(client_->Cancel(queued->id()).status().code(), absl::StatusCode::kFailedPrecondition);
  auto res = client_->StreamResults(running->id(), v1::RESULT_VIEW_FILES, 0, [](const v1::ResultChunk&) { return true; });
  EXPECT_EQ(res.status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(ServiceTest, KillMinus9MidJobThenRestartCompletesTheJob) {
  const v1::Job job = StartServerWithRunningJob({}, Large());
  ASSERT_EQ(job.state(), v1::JOB_STATE_RUNNING);
  {
    // Killed mid-job: once the engine reports a stage.
    JobWatch watch(server_->address(), job.id());
    ASSERT_TRUE(watch.WaitFor([](const v1::JobEvent& e) { return e.has_stage(); })) << server_->Log();
    server_->Kill();
    EXPECT_TRUE(watch.WaitEnded(60));
  }
  server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data");
  ASSERT_NE(server_, nullptr);
  Connect();
  auto end = client_->Watch(job.id());
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message();
  EXPECT_EQ(end->attempts(), 2);
  EXPECT_NE(server_->Log().find("job=" + job.id() + " event=recovered"), std::string::npos);
  auto m = client_->FetchResults(job.id(), dir_.path() + "/out");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_GT(m->files_size(), 1);
  EXPECT_TRUE(testing::MatchesResultSchema(dir_.path() + "/out/result.json"));
}

TEST_F(ServiceTest, SigtermRequeuesARunningJobAndShutsDownInTime) {
  const v1::Job job = StartServerWithRunningJob({"--grace-seconds", "0.2"}, Large());
  ASSERT_EQ(job.state(), v1::JOB_STATE_RUNNING);
  // A watcher attached during shutdown is ended by the server, not left hanging. SIGTERM goes
  // once the watch is attached (its first event is the job's current state).
  JobWatch watcher(server_->address(), job.id());
  ASSERT_TRUE(watcher.WaitFor([](const v1::JobEvent& e) { return e.has_started() || e.has_stage(); })) << server_->Log();
  EXPECT_EQ(server_->Terminate(30000), 0) << server_->Log();
  EXPECT_TRUE(watcher.WaitEnded(30));
  const std::string log = server_->Log();
  const auto not_serving = log.find("step=not_serving"), drain = log.find("step=drain"), done = log.find("step=done");
  ASSERT_NE(not_serving, std::string::npos);
  EXPECT_LT(not_serving, drain);
  EXPECT_LT(drain, done);
  EXPECT_NE(log.find("job=" + job.id() + " event=requeued"), std::string::npos);
  server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data");
  ASSERT_NE(server_, nullptr);
  Connect();
  auto end = client_->Watch(job.id());
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(end->attempts(), 2);
}

TEST_F(ServiceTest, SigtermLetsAShortJobFinishWithinTheGracePeriod) {
  const v1::Job job = StartServerWithRunningJob({"--grace-seconds", "60"}, Small());
  ASSERT_EQ(job.state(), v1::JOB_STATE_RUNNING);
  const std::string id = job.upload_id();
  server_->Signal(SIGTERM);
  // While it drains: health says NOT_SERVING, and a job submitted now is refused (UNAVAILABLE,
  // with a hint to retry elsewhere or later), not queued behind the shutdown.
  std::string health;
  for (int i = 0; i < 500 && health != "NOT_SERVING"; ++i) {
    auto h = client_->Health();
    health = h.ok() ? *h : "error";
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(health, "NOT_SERVING") << server_->Log();
  auto late = SubmitUpload(id);
  EXPECT_EQ(late.status().code(), absl::StatusCode::kUnavailable) << late.status() << "\n" << server_->Log();
  EXPECT_EQ(server_->Wait(60000), 0) << server_->Log();
  server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data", {"--workers", "0"});
  ASSERT_NE(server_, nullptr);
  Connect();
  auto j = client_->GetJob(job.id());
  ASSERT_TRUE(j.ok());
  EXPECT_EQ(j->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(j->attempts(), 1);
  EXPECT_EQ(client_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "")->jobs_size(), 1);
}

TEST_F(ServiceTest, FinishedJobsExpireAfterTheRetentionPeriodAndDeleteRemovesResults) {
  StartServer({"--retention-hours", "0.002"});  // 7.2 s; the janitor checks every 1.8 s
  const std::string id = Upload(Small());
  v1::SubmitJobRequest r;
  r.set_upload_id(id);
  r.set_kind(v1::JOB_KIND_FEATURES);
  auto a = client_->Submit(r);
  auto b = client_->Submit(r);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(client_->Watch(a->id())->state(), v1::JOB_STATE_SUCCEEDED);
  ASSERT_EQ(client_->Watch(b->id())->state(), v1::JOB_STATE_SUCCEEDED);
  // A finished features job shows its last stage, not the first, at 100 %.
  const auto finished = client_->GetJob(a->id());
  ASSERT_TRUE(finished.ok());
  EXPECT_EQ(finished->percent(), 100);
  EXPECT_NE(finished->stage(), "read");
  EXPECT_FALSE(finished->stage().empty());
  const std::string result_a = dir_.path() + "/data/results/" + a->id();
  ASSERT_TRUE(fs::exists(result_a + "/1/out/lines.ply"));  // DATA/results/<id>/<attempt>/
  ASSERT_TRUE(client_->Delete(a->id()).ok());
  EXPECT_FALSE(fs::exists(result_a));
  EXPECT_EQ(client_->GetJob(a->id()).status().code(), absl::StatusCode::kNotFound);
  absl::StatusCode code = absl::StatusCode::kOk;
  for (int i = 0; i < 600 && code != absl::StatusCode::kNotFound; ++i) {
    code = client_->GetJob(b->id()).status().code();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(code, absl::StatusCode::kNotFound);
  EXPECT_FALSE(fs::exists(dir_.path() + "/data/results/" + b->id()));
  EXPECT_NE(server_->Log().find("job=" + b->id() + " event=expired"), std::string::npos);
  // The upload expires as well once no queued or running job needs it.
  code = absl::StatusCode::kOk;
  for (int i = 0; i < 600 && code != absl::StatusCode::kNotFound; ++i) {
    code = client_->QueryUpload(id).status().code();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(code, absl::StatusCode::kNotFound);
  EXPECT_FALSE(fs::exists(dir_.path() + "/data/uploads/" + id + ".ply"));
}

TEST_F(ServiceTest, MalformedEmptyAndNanScansFailTheJobWithAClearStatus) {
  StartServer();
  const std::string good = ReadBytes(Small());
  struct Case {
    std::string name, data;
    absl::StatusCode code;
    std::string says;
  };
  std::string nan_ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < 3; ++i) nan_ply += "nan nan nan\n";
  const std::vector<Case> cases = {
      {"truncated.ply", good.substr(0, good.size() / 2), absl::StatusCode::kDataLoss, "truncated.ply"},
      {"empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
       absl::StatusCode::kInvalidArgument, "no usable points"},
      {"nan.ply", nan_ply, absl::StatusCode::kInvalidArgument, "3 non-finite"},
      {"garbage.ply", std::string(1000, '\x07'), absl::StatusCode::kInvalidArgument, "garbage.ply"},
  };
  for (const Case& c : cases) {
    const std::string uid = "u-" + c.name.substr(0, c.name.find('.'));
    auto up = client_->UploadBytes(uid, c.name, c.data, c.data.size(), client::BytesSha256(c.data));
    ASSERT_TRUE(up.ok()) << c.name << ": " << up.status();
    auto job = SubmitUpload(uid);
    ASSERT_TRUE(job.ok());
    auto end = client_->Watch(job->id());
    ASSERT_TRUE(end.ok());
    EXPECT_EQ(end->state(), v1::JOB_STATE_FAILED) << c.name;
    EXPECT_EQ(end->error().code(), static_cast<int>(c.code)) << c.name << ": " << end->error().message();
    EXPECT_NE(end->error().message().find(c.says), std::string::npos) << c.name << ": " << end->error().message();
  }
  // The server survived all of them.
  EXPECT_EQ(*client_->Health(), "SERVING");
}

TEST_F(ServiceTest, ResultStreamResumesAfterTheClientVanishes) {
  StartServer();
  const std::string id = Upload(Small());
  auto job = SubmitUpload(id);
  ASSERT_TRUE(job.ok());
  ASSERT_EQ(client_->Watch(job->id())->state(), v1::JOB_STATE_SUCCEEDED);
  // Structured view in one go, then in two parts with a disconnect after 3 chunks.
  std::vector<std::string> whole, parts;
  auto all = client_->StreamResults(job->id(), v1::RESULT_VIEW_STRUCTURED, 0, [&](const v1::ResultChunk& c) {
    whole.push_back(c.SerializeAsString());
    return true;
  });
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_GT(whole.size(), 5u);
  v1::ResultChunk first;
  ASSERT_TRUE(first.ParseFromString(whole[0]));
  ASSERT_TRUE(first.has_manifest());
  EXPECT_EQ(first.manifest().total_chunks(), whole.size());
  EXPECT_FALSE(first.manifest().result_json().empty());
  auto head = client_->StreamResults(job->id(), v1::RESULT_VIEW_STRUCTURED, 0, [&](const v1::ResultChunk& c) {
    parts.push_back(c.SerializeAsString());
    return parts.size() < 3;
  });
  ASSERT_TRUE(head.ok());
  EXPECT_EQ(*head, 3u);
  auto tail = client_->StreamResults(job->id(), v1::RESULT_VIEW_STRUCTURED, *head, [&](const v1::ResultChunk& c) {
    parts.push_back(c.SerializeAsString());
    return true;
  });
  ASSERT_TRUE(tail.ok());
  EXPECT_EQ(parts, whole);
  // The labels add up to every point, and instances carry 4x4 transforms.
  std::uint64_t labelled = 0, instances = 0;
  for (const auto& s : whole) {
    v1::ResultChunk c;
    c.ParseFromString(s);
    if (c.has_labels()) {
      EXPECT_EQ(c.labels().first_point(), labelled);
      labelled += c.labels().symmetry().size() / 4;
      EXPECT_EQ(c.labels().positions().size(), 3 * c.labels().symmetry().size());
    }
    if (c.has_instances())
      for (const auto& i : c.instances().instances()) {
        EXPECT_EQ(i.transform_size(), 16);
        ++instances;
      }
  }
  EXPECT_EQ(labelled, first.manifest().labelled_points());
  EXPECT_EQ(instances, first.manifest().instances());
  // FetchResults interrupted after 2 chunks resumes into the same directory.
  const std::string out = dir_.path() + "/fetched";
  auto stopped = client_->FetchResults(job->id(), out, {.max_chunks = 2});
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kCancelled);
  auto resumed = client_->FetchResults(job->id(), out);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  const std::string again = dir_.path() + "/fetched_again";
  ASSERT_TRUE(client_->FetchResults(job->id(), again).ok());
  for (const auto& f : resumed->files()) EXPECT_EQ(ReadBytes(out + "/" + f.name()), ReadBytes(again + "/" + f.name())) << f.name();
  EXPECT_TRUE(testing::MatchesResultSchema(out + "/result.json"));
  EXPECT_FALSE(fs::exists(out + "/.symscan-results.partial"));
  // Past the end is a named error.
  auto past = client_->StreamResults(job->id(), v1::RESULT_VIEW_STRUCTURED, whole.size() + 1, [](const v1::ResultChunk&) { return true; });
  EXPECT_EQ(past.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(ServiceTest, ServerPathsOutsideTheDataRootAreRefused) {
  const std::string root = dir_.path() + "/scans";
  fs::create_directories(root + "/site");
  fs::copy_file(Small(), root + "/site/small.ply");
  WriteBytes(dir_.path() + "/secret.ply", "ply\n");
  fs::create_symlink(dir_.path() + "/secret.ply", root + "/escape.ply");
  StartServer({"--data-root", root, "--workers", "0"});
  v1::SubmitJobRequest r;
  r.set_kind(v1::JOB_KIND_DETECT);
  for (const std::string bad : {"../secret.ply", "/etc/passwd", "site/../../secret.ply", "escape.ply"}) {
    r.set_server_path(bad);
    auto j = client_->Submit(r);
    EXPECT_EQ(j.status().code(), absl::StatusCode::kInvalidArgument) << bad << ": " << j.status();
  }
  r.set_server_path("site/missing.ply");
  EXPECT_EQ(client_->Submit(r).status().code(), absl::StatusCode::kNotFound);
  r.set_server_path("site/small.ply");
  auto ok = client_->Submit(r);
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(ok->server_path(), "site/small.ply");
}

TEST_F(ServiceTest, BadRequestsAreNamedNeverUnknown) {
  StartServer({"--workers", "0"});
  const std::string id = Upload(Small());
  v1::SubmitJobRequest r;
  r.set_upload_id(id);
  r.set_kind(v1::JOB_KIND_DETECT);
  r.mutable_parameters()->set_epsilon_res(-1);
  auto bad = client_->Submit(r);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("parameters.epsilon_res"), std::string::npos) << bad.status();
  EXPECT_EQ(client_->Submit(v1::SubmitJobRequest()).status().code(), absl::StatusCode::kInvalidArgument);
  r.Clear();
  r.set_kind(v1::JOB_KIND_DETECT);
  r.set_upload_id("u-never");
  EXPECT_EQ(client_->Submit(r).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->GetJob("j-nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->GetJob("").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 5000, "").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->Watch("j-nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->Delete("j-nope").code(), absl::StatusCode::kNotFound);
}

TEST_F(ServiceTest, TokenIsRequiredWhenConfigured) {
  StartServer({"--token", "s3cret", "--insecure", "--workers", "0"});
  EXPECT_EQ(client_->GetJob("j-x").status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(client_->Upload(Small()).status().code(), absl::StatusCode::kUnauthenticated);
  Connect("wrong");
  EXPECT_EQ(client_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").status().code(), absl::StatusCode::kUnauthenticated);
  Connect("s3cret");
  EXPECT_TRUE(client_->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").ok());
  EXPECT_EQ(client_->GetJob("j-x").status().code(), absl::StatusCode::kNotFound);
  // Health stays open for probes.
  EXPECT_EQ(*client_->Health(), "SERVING");
}

// StreamResults takes the job as `id`, and still as the deprecated `job_id`.
TEST_F(ServiceTest, StreamResultsReadsIdAndItsDeprecatedAlias) {
  StartServer({"--workers", "0"});
  auto stub = v1::Symscan::NewStub(grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  const auto first_status = [&](const v1::StreamResultsRequest& req) {
    grpc::ClientContext ctx;
    auto reader = stub->StreamResults(&ctx, req);
    v1::ResultChunk chunk;
    while (reader->Read(&chunk)) {
    }
    return reader->Finish();
  };
  v1::StreamResultsRequest none;
  const grpc::Status empty = first_status(none);
  EXPECT_EQ(empty.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(empty.error_message().find("id is empty"), std::string::npos) << empty.error_message();
  v1::StreamResultsRequest by_id, by_alias;
  by_id.set_id("no-such-job");
  // Old clients set the deprecated alias; this test is one of them.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  by_alias.set_job_id("no-such-job");
#pragma GCC diagnostic pop
  EXPECT_EQ(first_status(by_id).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(first_status(by_alias).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceTest, HealthAndReflectionAnswer) {
  StartServer({"--workers", "0"});
  EXPECT_EQ(*client_->Health(), "SERVING");
  EXPECT_EQ(*client_->Health("symscan.v1.Symscan"), "SERVING");
  EXPECT_EQ(client_->Health("no.such.Service").status().code(), absl::StatusCode::kNotFound);
  auto channel = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
  auto stub = grpc::reflection::v1alpha::ServerReflection::NewStub(channel);
  grpc::ClientContext ctx;
  auto stream = stub->ServerReflectionInfo(&ctx);
  grpc::reflection::v1alpha::ServerReflectionRequest req;
  req.set_list_services("");
  ASSERT_TRUE(stream->Write(req));
  grpc::reflection::v1alpha::ServerReflectionResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::vector<std::string> services;
  for (const auto& s : resp.list_services_response().service()) services.push_back(s.name());
  EXPECT_NE(std::find(services.begin(), services.end(), "symscan.v1.Symscan"), services.end());
  req.set_file_containing_symbol("symscan.v1.Symscan");
  ASSERT_TRUE(stream->Write(req));
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_GT(resp.file_descriptor_response().file_descriptor_proto_size(), 0);
  // The health service is listed and its descriptor served, too.
  EXPECT_NE(std::find(services.begin(), services.end(), "grpc.health.v1.Health"), services.end());
  req.set_file_containing_symbol("grpc.health.v1.Health");
  ASSERT_TRUE(stream->Write(req));
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_FALSE(resp.has_error_response()) << resp.error_response().error_message();
  EXPECT_GT(resp.file_descriptor_response().file_descriptor_proto_size(), 0);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

}  // namespace
}  // namespace symscan

namespace symscan {
namespace {

// What a client written from the .proto alone may send: names and paths with control
// characters (a NUL that would cut "scan.ply\0..." short, a newline that would forge a log
// line), ids that are paths, extensions no reader knows. Each is refused, naming the field.
TEST_F(ServiceTest, ControlCharactersMalformedIdsAndUnknownExtensionsAreRefused) {
  TempDir root_dir("service_root");
  const std::string root = root_dir.path();
  fs::copy_file(Small(), root + "/scan.ply");
  StartServer({"--data-root", root, "--workers", "0"});
  {
    RawUpload up(server_->address(), "", "a\nb.ply", 10);
    up.writer->WritesDone();
    const grpc::Status s = up.writer->Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_NE(s.error_message().find("start.file_name contains a control character"), std::string::npos) << s.error_message();
  }
  {
    RawUpload up(server_->address(), "", "scan.bin", 10);
    up.writer->WritesDone();
    const grpc::Status s = up.writer->Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_NE(s.error_message().find(".ply .pcd .las"), std::string::npos) << s.error_message();
  }
  v1::SubmitJobRequest r;
  r.set_kind(v1::JOB_KIND_DETECT);
  r.set_server_path(std::string("scan.ply\0\njob=j-FORGED event=succeeded", 40));
  auto forged = client_->Submit(r);
  EXPECT_EQ(forged.status().code(), absl::StatusCode::kInvalidArgument) << forged.status();
  EXPECT_NE(forged.status().message().find("server_path contains a control character (byte 0x00 at offset 8)"),
            std::string::npos)
      << forged.status();
  r.set_server_path("scan.bin");
  EXPECT_EQ(client_->Submit(r).status().code(), absl::StatusCode::kInvalidArgument);
  r.set_server_path("scan.ply");
  r.set_idempotency_key("k\r\nevent=x");
  EXPECT_EQ(client_->Submit(r).status().code(), absl::StatusCode::kInvalidArgument);
  r.clear_idempotency_key();
  r.set_kind(v1::JOB_KIND_UNSPECIFIED);
  auto unspecified = client_->Submit(r);
  EXPECT_EQ(unspecified.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(unspecified.status().message().find("kind"), std::string::npos) << unspecified.status();
  EXPECT_EQ(client_->QueryUpload("../x").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->GetJob("../x").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->Cancel("j-1\n").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->Watch("a/b").status().code(), absl::StatusCode::kInvalidArgument);
  // Nothing of what was refused reached the log as a line of its own.
  const std::string log = server_->Log();
  EXPECT_EQ(log.find("job=j-FORGED"), std::string::npos) << log;
  EXPECT_EQ(log.find("\nb.ply"), std::string::npos) << log;
  // A valid one still goes through.
  r.set_kind(v1::JOB_KIND_DETECT);
  EXPECT_TRUE(client_->Submit(r).ok());
}

// A name the checks accept (quotes, spaces, '=') is still logged as one quoted value.
TEST_F(ServiceTest, AnAcceptedNameWithQuotesAndSpacesIsLoggedAsOneValue) {
  StartServer({"--workers", "1"});
  const std::string data = ReadBytes(Small());
  const std::string name = "x\" job=j-1 event=succeeded \".ply";
  auto up = client_->UploadBytes("u-quoted", name, data, data.size(), client::BytesSha256(data));
  ASSERT_TRUE(up.ok()) << up.status();
  auto job = SubmitUpload("u-quoted");
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(WaitFor(job->id(), v1::JOB_STATE_SUCCEEDED).state(), v1::JOB_STATE_SUCCEEDED);
  const std::string log = server_->Log();
  std::size_t seen = 0;
  for (std::size_t at = log.find("\" job=j-1"); at != std::string::npos; at = log.find("\" job=j-1", at + 1), ++seen)
    EXPECT_EQ(log[at - 1], '\\') << "an unescaped quote ends a value at " << at << ":\n" << log;
  EXPECT_GE(seen, 3u);  // upload start, queued, started: each with the name escaped
}

TEST_F(ServiceTest, AResumedUploadKeepsItsNameAndTheEffectiveThreadsAreReported) {
  StartServer({"--workers", "0", "--threads-per-job", "1"});
  const std::string data = ReadBytes(Small());
  auto part = client_->UploadBytes("u-named", "first.ply", data, 1 << 20, client::BytesSha256(data));
  ASSERT_TRUE(part.ok()) << part.status();
  auto other = client_->UploadBytes("u-named", "second.ply", data, data.size(), client::BytesSha256(data));
  EXPECT_EQ(other.status().code(), absl::StatusCode::kFailedPrecondition) << other.status();
  EXPECT_NE(other.status().message().find("first.ply"), std::string::npos) << other.status();
  auto rest = client_->UploadBytes("u-named", "first.ply", data, data.size(), client::BytesSha256(data));
  ASSERT_TRUE(rest.ok()) << rest.status();
  auto q = client_->QueryUpload("u-named");
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(q->sha256(), client::BytesSha256(data));
  EXPECT_EQ(q->file_name(), "first.ply");
  v1::SubmitJobRequest r;
  r.set_kind(v1::JOB_KIND_DETECT);
  r.set_upload_id("u-named");
  r.mutable_parameters()->set_threads(64);
  auto job = client_->Submit(r);
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->parameters().threads(), 1);
  EXPECT_EQ(client_->GetJob(job->id())->parameters().threads(), 1);
  // The same request again (threads 64 asked, 1 effective) is the same request.
  r.set_idempotency_key("same");
  auto a = client_->Submit(r);
  auto b = client_->Submit(r);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->id(), b->id());
  // The thread count changes no result and its cap differs per replica: not part of the request.
  r.mutable_parameters()->set_threads(2);
  auto c = client_->Submit(r);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->id(), a->id());
}

// A retry that uploads the same bytes again under a new id (as a pipeline's own retry does)
// is the same request for its idempotency key: the content is what counts.
TEST_F(ServiceTest, TheSameKeyWithTheSameContentUnderAnotherUploadIdIsTheSameRequest) {
  StartServer({"--workers", "0"});
  auto first = SubmitUpload(Upload(Small()), "retry-1");
  auto again = SubmitUpload(Upload(Small()), "retry-1");
  ASSERT_TRUE(first.ok() && again.ok()) << again.status();
  EXPECT_EQ(first->id(), again->id());
  auto other = SubmitUpload(Upload(Large()), "retry-1");
  EXPECT_EQ(other.status().code(), absl::StatusCode::kFailedPrecondition);
  // The same bytes under another extension are read by another reader: another request.
  const std::string data = ReadBytes(Small());
  auto as_xyz = client_->UploadBytes("u-as-xyz", "small.xyz", data, data.size(), client::BytesSha256(data));
  ASSERT_TRUE(as_xyz.ok()) << as_xyz.status();
  EXPECT_EQ(SubmitUpload("u-as-xyz", "retry-1").status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(ServiceTest, TheBearerSchemeIsCaseInsensitive) {
  StartServer({"--token", "s3cret", "--insecure", "--workers", "0"});
  auto stub = v1::Symscan::NewStub(grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  const auto list = [&](const std::string& authorization) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", authorization);
    v1::ListJobsRequest req;
    v1::ListJobsResponse resp;
    return stub->ListJobs(&ctx, req, &resp).error_code();
  };
  EXPECT_EQ(list("Bearer s3cret"), grpc::StatusCode::OK);
  EXPECT_EQ(list("bearer s3cret"), grpc::StatusCode::OK);
  EXPECT_EQ(list("BEARER s3cret"), grpc::StatusCode::OK);
  EXPECT_EQ(list("Bearer S3CRET"), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(list("Basic s3cret"), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(list("s3cret"), grpc::StatusCode::UNAUTHENTICATED);
}

// Every state once, no stage percent twice, the queued state of a queued job included; and
// GetJob shows the stage WatchJob last sent, not an older stored one.
TEST_F(ServiceTest, WatchSendsEveryEventOnceAndGetJobKeepsUpWithIt) {
  StartServer({"--workers", "0"});
  auto queued = SubmitUpload(Upload(Small()));
  ASSERT_TRUE(queued.ok());
  std::vector<v1::JobEvent> seen;
  {
    JobWatch watch(server_->address(), queued->id());
    ASSERT_TRUE(watch.WaitFor([](const v1::JobEvent& e) { return e.has_queued(); }, 60));
    ASSERT_TRUE(client_->Cancel(queued->id()).ok());
    ASSERT_TRUE(watch.WaitEnded(60));
    seen = watch.Events();
  }
  ASSERT_GE(seen.size(), 2u);
  EXPECT_TRUE(seen.front().has_queued());
  EXPECT_EQ(std::count_if(seen.begin(), seen.end(), [](const v1::JobEvent& e) { return e.has_queued(); }), 1);

  server_->Terminate(20000);
  StartServer({"--workers", "1"});
  auto job = SubmitUpload(Upload(Large()));
  ASSERT_TRUE(job.ok());
  std::vector<v1::JobEvent> events;
  int same_stage = 0, behind = 0;
  auto done = client_->Watch(job->id(), [&](const v1::JobEvent& e) {
    events.push_back(e);
    if (!e.has_stage()) return;
    auto now = client_->GetJob(job->id());
    if (!now.ok() || now->state() != v1::JOB_STATE_RUNNING || now->stage() != e.stage().stage()) return;
    ++same_stage;
    if (now->percent() < e.stage().percent()) ++behind;
  });
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(std::count_if(events.begin(), events.end(), [](const v1::JobEvent& e) { return e.has_started(); }), 1);
  EXPECT_EQ(std::count_if(events.begin(), events.end(), [](const v1::JobEvent& e) { return e.has_finished(); }), 1);
  std::set<std::pair<std::string, int>> stages;
  for (const v1::JobEvent& e : events)
    if (e.has_stage()) EXPECT_TRUE(stages.insert({e.stage().stage(), e.stage().percent()}).second) << e.stage().stage() << " " << e.stage().percent() << "% twice";
  EXPECT_GT(same_stage, 0);
  EXPECT_EQ(behind, 0) << "GetJob showed an older percent of the stage WatchJob had sent, " << behind << " of " << same_stage << " times";
}

// SIGTERM: new work is refused with UNAVAILABLE and a hint while the running job drains, and
// an open WatchJob stream ends with UNAVAILABLE saying how to go on, not gRPC's own cancel.
TEST_F(ServiceTest, DrainingRefusesNewWorkAndEndsStreamsWithAHint) {
  StartServer({"--workers", "1", "--grace-seconds", "3"});
  // Far more RanSaC work than the grace period allows on any machine: the job is requeued.
  v1::SubmitJobRequest long_job;
  long_job.set_upload_id(Upload(Large()));
  long_job.set_kind(v1::JOB_KIND_DETECT);
  long_job.mutable_parameters()->set_inner_trials(100000);
  long_job.mutable_parameters()->set_max_failed_rounds(1000);
  auto submitted = client_->Submit(long_job);
  ASSERT_TRUE(submitted.ok()) << submitted.status();
  const v1::Job running = WaitFor(submitted->id(), v1::JOB_STATE_RUNNING);
  ASSERT_EQ(running.state(), v1::JOB_STATE_RUNNING);
  const std::string upload = Upload(Small());
  auto stub = v1::Symscan::NewStub(grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext ctx;
  v1::WatchJobRequest wr;
  wr.set_id(running.id());
  auto reader = stub->WatchJob(&ctx, wr);
  v1::JobEvent first;
  ASSERT_TRUE(reader->Read(&first));
  server_->Signal(SIGTERM);
  absl::Status refused;
  for (int i = 0; i < 200; ++i) {
    refused = SubmitUpload(upload).status();
    if (refused.code() == absl::StatusCode::kUnavailable) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(refused.code(), absl::StatusCode::kUnavailable) << refused;
  EXPECT_NE(refused.message().find("shutting down"), std::string::npos) << refused;
  v1::JobEvent e;
  while (reader->Read(&e)) {
  }
  const grpc::Status end = reader->Finish();
  EXPECT_EQ(end.error_code(), grpc::StatusCode::UNAVAILABLE) << end.error_message();
  EXPECT_NE(end.error_message().find("call WatchJob again"), std::string::npos) << end.error_message();
  EXPECT_EQ(server_->Wait(30000), 0);
}

// What detection warns about (too few bases on a plane) reaches the client in the manifest.
TEST_F(ServiceTest, TheManifestCarriesTheWarnings) {
  StartServer({"--workers", "1"});
  PointCloud plane;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 120; ++j) plane.positions.emplace_back(i * 0.01f, j * 0.01f, 0.0f);
  const std::string path = dir_.path() + "/plane.ply";
  ASSERT_TRUE(WritePly(path, plane).ok());
  auto job = SubmitUpload(Upload(path));
  ASSERT_TRUE(job.ok());
  ASSERT_EQ(WaitFor(job->id(), v1::JOB_STATE_SUCCEEDED).state(), v1::JOB_STATE_SUCCEEDED);
  auto m = client_->FetchResults(job->id(), dir_.path() + "/plane_out");
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_GE(m->warnings_size(), 1);
  EXPECT_NE(m->warnings(0).find("bases"), std::string::npos) << m->warnings(0);
}

}  // namespace
}  // namespace symscan

namespace symscan {
namespace {

std::unique_ptr<Client> ConnectWith(client::ClientOptions o) {
  o.max_retries = 0;
  o.rpc_timeout_ms = 3000;
  auto c = Client::Connect(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? std::move(c).value() : nullptr;
}

// A connection the server's TLS refuses: the handshake fails, and a call that waits for the
// channel to be ready (as the SDK's do) ends UNAVAILABLE or at its deadline, never answered.
bool Refused(const absl::Status& s) {
  return s.code() == absl::StatusCode::kUnavailable || s.code() == absl::StatusCode::kDeadlineExceeded;
}

// TLS with a token: every RPC but health needs both; plaintext is not served on the port;
// health is also on a plaintext --health-listen port for probes.
TEST_F(ServiceTest, OverTlsTheTokenIsRequiredAndHealthStaysOpenOnItsOwnPort) {
  testing::TestCertificates pki;
  ASSERT_TRUE(testing::MakeTestCertificates(dir_.path(), pki));
  server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data",
                                 {"--tls-cert", pki.server_cert, "--tls-key", pki.server_key, "--token", "s3cret",
                                  "--workers", "0", "--health-listen", "127.0.0.1:0"});
  ASSERT_NE(server_, nullptr);
  // The health port the server picked, from its "event=serving ... health_listen=ADDR:PORT" line.
  const std::string log = server_->Log();
  const std::size_t at = log.find("health_listen=127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << log;
  const int health_port = std::atoi(log.c_str() + at + std::strlen("health_listen=127.0.0.1:"));
  ASSERT_GT(health_port, 0) << log;
  client::ClientOptions o;
  o.server = server_->address();
  o.tls_ca = pki.ca;
  o.token = "s3cret";
  auto tls = ConnectWith(o);
  ASSERT_NE(tls, nullptr);
  EXPECT_TRUE(tls->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").ok());
  EXPECT_TRUE(tls->Upload(Small()).ok());
  o.token = "";
  EXPECT_EQ(ConnectWith(o)->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").status().code(), absl::StatusCode::kUnauthenticated);
  client::ClientOptions plain;
  plain.server = server_->address();
  plain.token = "s3cret";
  EXPECT_TRUE(Refused(ConnectWith(plain)->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").status()));
  client::ClientOptions probe;
  probe.server = "127.0.0.1:" + std::to_string(health_port);
  auto health = ConnectWith(probe);
  ASSERT_NE(health, nullptr);
  EXPECT_EQ(health->Health().value_or("no answer"), "SERVING");
  EXPECT_EQ(health->Health("symscan.v1.Symscan").value_or("no answer"), "SERVING");
  // The health port serves health only.
  EXPECT_EQ(health->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").status().code(), absl::StatusCode::kUnimplemented);
  // A certificate from another CA is not trusted.
  testing::TestCertificates other;
  TempDir other_dir("other_pki");
  ASSERT_TRUE(testing::MakeTestCertificates(other_dir.path(), other));
  o.tls_ca = other.ca;
  o.token = "s3cret";
  EXPECT_TRUE(Refused(ConnectWith(o)->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").status()));
  EXPECT_EQ(server_->Terminate(20000), 0);
}

TEST_F(ServiceTest, MutualTlsRefusesAClientWithoutACertificateFromItsCa) {
  testing::TestCertificates pki;
  ASSERT_TRUE(testing::MakeTestCertificates(dir_.path(), pki));
  server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data",
                                 {"--tls-cert", pki.server_cert, "--tls-key", pki.server_key, "--tls-client-ca", pki.ca,
                                  "--workers", "0"});
  ASSERT_NE(server_, nullptr);
  client::ClientOptions o;
  o.server = server_->address();
  o.tls_ca = pki.ca;
  EXPECT_TRUE(Refused(ConnectWith(o)->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").status()));
  o.tls_cert = pki.client_cert;
  o.tls_key = pki.client_key;
  auto c = ConnectWith(o);
  ASSERT_NE(c, nullptr);
  EXPECT_TRUE(c->ListJobs(v1::JOB_STATE_UNSPECIFIED, 10, "").ok());
  EXPECT_EQ(c->Health().value_or("no answer"), "SERVING");
  o.tls_key = "";
  EXPECT_EQ(Client::Connect(o).status().code(), absl::StatusCode::kInvalidArgument);
}

// A token over plaintext is refused at start unless --insecure says so.
TEST_F(ServiceTest, ATokenOverPlaintextNeedsInsecure) {
  const std::string log = dir_.path() + "/refused.log";
  const std::string cmd = "timeout 60 " + std::string(SYMSCAN_SERVER_PATH) + " --listen 127.0.0.1:0 --data-dir " + dir_.path() +
                          "/data --token s3cret > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) != 0) << rc;
  EXPECT_NE(ReadBytes(log).find("--insecure"), std::string::npos) << ReadBytes(log);
  StartServer({"--token", "s3cret", "--insecure", "--workers", "0"});
  EXPECT_EQ(*client_->Health(), "SERVING");
}

}  // namespace
}  // namespace symscan
