// The C++ SDK (client/sdk/symscan_client.h) against a real symscan-server process on
// 127.0.0.1 port 0: refused options and unreachable servers give named errors, an upload,
// submit, watch and fetch round trip delivers the job's files, a stopped fetch resumes, and a
// queued job cancels. The service's own behaviour is tested in tests/integration/service_test.cpp.
#include "client/sdk/symscan_client.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/io/ply_writer.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/server_process.h"

namespace symscan::client {
namespace {
namespace fs = std::filesystem;
using testing::ServerProcess;
using testing::TempDir;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ClientOptionsTest, ConnectRefusesABadAddressAndChunkSize) {
  auto no_port = Client::Connect({.server = "localhost"});
  EXPECT_EQ(no_port.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(no_port.status().message().find("ADDR:PORT"), std::string::npos) << no_port.status();
  for (std::size_t chunk : {std::size_t{0}, std::size_t{(1 << 20) + 1}}) {
    auto c = Client::Connect({.server = "127.0.0.1:1", .chunk_bytes = chunk});
    EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument) << chunk;
    EXPECT_NE(c.status().message().find("chunk_bytes"), std::string::npos) << c.status();
  }
}

TEST(ClientSha256Test, KnownVectors) {
  EXPECT_EQ(BytesSha256("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(BytesSha256(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const TempDir dir("sdk_sha");
  std::ofstream(dir.path() + "/abc") << "abc";
  auto sha = FileSha256(dir.path() + "/abc");
  ASSERT_TRUE(sha.ok()) << sha.status();
  EXPECT_EQ(*sha, BytesSha256("abc"));
  EXPECT_EQ(FileSha256(dir.path() + "/missing").status().code(), absl::StatusCode::kNotFound);
}

// A loopback port with nothing listening: a socket bound to it (kept open, never listening)
// so no other process takes it while the test runs.
class ClosedPort {
 public:
  ClosedPort() {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof(a);
    if (fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
        getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0)
      port_ = ntohs(a.sin_port);
  }
  ~ClosedPort() {
    if (fd_ >= 0) close(fd_);
  }
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

TEST(ClientConnectTest, AServerThatIsNotThereFailsTheCallWithAStatusNotACrash) {
  const ClosedPort closed;
  ASSERT_GT(closed.port(), 0);
  // The channel connects lazily: Connect succeeds, the first call fails at its deadline.
  auto c = Client::Connect({.server = "127.0.0.1:" + std::to_string(closed.port()), .rpc_timeout_ms = 300, .max_retries = 0});
  ASSERT_TRUE(c.ok()) << c.status();
  auto job = (*c)->GetJob("no-such-job");
  ASSERT_FALSE(job.ok());
  EXPECT_TRUE(job.status().code() == absl::StatusCode::kDeadlineExceeded ||
              job.status().code() == absl::StatusCode::kUnavailable)
      << job.status();
  auto health = (*c)->Health();
  EXPECT_FALSE(health.ok());
}

TEST(ClientConnectTest, UploadingAMissingFileFailsBeforeAnyCall) {
  const ClosedPort closed;  // nothing would answer: the error must come from the file
  auto c = Client::Connect({.server = "127.0.0.1:" + std::to_string(closed.port()), .rpc_timeout_ms = 300});
  ASSERT_TRUE(c.ok());
  auto up = (*c)->Upload("/nonexistent/scan.ply");
  EXPECT_EQ(up.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(up.status().message().find("/nonexistent/scan.ply"), std::string::npos) << up.status();
}

class ClientServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes_ = new TempDir("sdk_scenes");
    const auto plate = testing::GenerateGlyphPlate({.copies_per_type = 2, .spacing = 0.015, .seed = 3});
    ASSERT_TRUE(WritePly(scenes_->path() + "/plate.ply", plate.cloud).ok());
  }
  static void TearDownTestSuite() {
    delete scenes_;
    scenes_ = nullptr;
  }
  void Start(const std::vector<std::string>& args = {}) {
    server_ = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data", args);
    ASSERT_NE(server_, nullptr);
    auto c = Client::Connect({.server = server_->address(), .retry_backoff_ms = 50, .chunk_bytes = 64 << 10});
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = std::move(c).value();
  }
  static std::string Scene() { return scenes_->path() + "/plate.ply"; }
  absl::StatusOr<v1::Job> SubmitFeatures(const std::string& upload_id) {
    v1::SubmitJobRequest r;
    r.set_upload_id(upload_id);
    r.set_kind(v1::JOB_KIND_FEATURES);
    r.mutable_parameters()->set_seed(2);
    return client_->Submit(r);
  }

  static TempDir* scenes_;
  TempDir dir_{"sdk"};
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
};
TempDir* ClientServerTest::scenes_ = nullptr;

TEST_F(ClientServerTest, UploadSubmitWatchAndFetchRoundTrip) {
  Start();
  auto health = client_->Health();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, "SERVING");
  // Upload in 64 KiB chunks: progress rises to the file's size.
  const std::uint64_t size = fs::file_size(Scene());
  std::vector<std::uint64_t> committed;
  auto up = client_->Upload(Scene(), [&](std::uint64_t done, std::uint64_t total) {
    EXPECT_EQ(total, size);
    committed.push_back(done);
  });
  ASSERT_TRUE(up.ok()) << up.status();
  EXPECT_EQ(up->committed_size(), size);
  EXPECT_EQ(up->sha256(), *FileSha256(Scene()));
  ASSERT_GT(committed.size(), 1u);
  EXPECT_TRUE(std::is_sorted(committed.begin(), committed.end()));
  EXPECT_EQ(committed.back(), size);
  auto query = client_->QueryUpload(up->upload_id());
  ASSERT_TRUE(query.ok()) << query.status();
  EXPECT_TRUE(query->complete());
  EXPECT_EQ(query->committed_offset(), size);

  auto job = SubmitFeatures(up->upload_id());
  ASSERT_TRUE(job.ok()) << job.status();
  std::vector<v1::JobEvent> events;
  auto end = client_->Watch(job->id(), [&](const v1::JobEvent& e) { events.push_back(e); });
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message();
  ASSERT_FALSE(events.empty());
  EXPECT_TRUE(events.back().has_finished());
  EXPECT_EQ(events.back().finished().state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const v1::JobEvent& e) { return e.has_stage(); }));

  const std::string out = dir_.path() + "/out";
  auto manifest = client_->FetchResults(job->id(), out);
  ASSERT_TRUE(manifest.ok()) << manifest.status();
  EXPECT_EQ(manifest->kind(), v1::JOB_KIND_FEATURES);
  EXPECT_FALSE(manifest->stats_json().empty());
  ASSERT_GT(manifest->files_size(), 0);
  for (const v1::ResultFile& f : manifest->files()) {
    const std::string path = out + "/" + f.name();
    ASSERT_TRUE(fs::is_regular_file(path)) << f.name();
    EXPECT_EQ(fs::file_size(path), f.size()) << f.name();
    EXPECT_EQ(*FileSha256(path), f.sha256()) << f.name();
    EXPECT_FALSE(fs::exists(path + ".part")) << f.name();
  }
  EXPECT_EQ(ReadBytes(out + "/stats.json"), manifest->stats_json());
}

// FetchOptions::max_chunks stops a fetch part-way; the next fetch into the same directory
// finishes it with the same files.
TEST_F(ClientServerTest, AStoppedFetchResumesIntoTheSameDirectory) {
  Start();
  auto up = client_->Upload(Scene());
  ASSERT_TRUE(up.ok()) << up.status();
  auto job = SubmitFeatures(up->upload_id());
  ASSERT_TRUE(job.ok()) << job.status();
  auto end = client_->Watch(job->id());
  ASSERT_TRUE(end.ok() && end->state() == v1::JOB_STATE_SUCCEEDED);
  const std::string whole = dir_.path() + "/whole", parts = dir_.path() + "/parts";
  auto reference = client_->FetchResults(job->id(), whole);
  ASSERT_TRUE(reference.ok()) << reference.status();
  auto stopped = client_->FetchResults(job->id(), parts, {.max_chunks = 1});
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kCancelled) << stopped.status();
  auto resumed = client_->FetchResults(job->id(), parts);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  ASSERT_EQ(resumed->files_size(), reference->files_size());
  for (const v1::ResultFile& f : reference->files())
    EXPECT_EQ(ReadBytes(parts + "/" + f.name()), ReadBytes(whole + "/" + f.name())) << f.name();
}

// A server with no workers queues jobs and runs none: a cancelled job ends CANCELLED, its
// results are a named precondition failure, and cancelling it again is refused the same way.
TEST_F(ClientServerTest, CancelAQueuedJob) {
  Start({"--workers", "0"});
  auto up = client_->Upload(Scene());
  ASSERT_TRUE(up.ok()) << up.status();
  auto job = SubmitFeatures(up->upload_id());
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->state(), v1::JOB_STATE_QUEUED);
  auto cancelled = client_->Cancel(job->id());
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  EXPECT_EQ(cancelled->state(), v1::JOB_STATE_CANCELLED);
  auto end = client_->Watch(job->id());
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(client_->Cancel(job->id()).status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(client_->FetchResults(job->id(), dir_.path() + "/none").status().code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(client_->Delete(job->id()).ok());
  EXPECT_EQ(client_->GetJob(job->id()).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace symscan::client
