// Tiled jobs (parameters.tile_size) on real symscan-server processes over loopback: one
// replica with one worker runs a tiled job's tiles itself while the job waits for them;
// three replicas on PostgreSQL share the tiles, and a replica killed in the middle of a tile
// loses nothing; cancelling a tiled job cancels its tiles.
#include <signal.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "client/sdk/symscan_client.h"
#include "engine/io/ply_writer.h"
#include "engine/io/read_scan.h"
#include "tests/support/facade_scene.h"
#include "tests/support/server_process.h"
#include "tests/support/test_postgres.h"

namespace symscan {
namespace {
using client::Client;
using testing::ServerProcess;
using testing::TempDir;

class TiledJobsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes_ = new TempDir("tiled_scenes");
    // 20 m of facade, two floors of eight windows: three 7 m tiles.
    const auto scene = testing::GenerateFacadeScene(
        {.points = 200'000, .floors = 2, .windows_per_floor = 8, .balcony_fraction = 0, .trees = 0, .stations = 3});
    points_ = scene.cloud.size();
    ASSERT_TRUE(WritePly(Facade(), scene.cloud).ok());
  }
  static void TearDownTestSuite() { delete scenes_; }
  static std::string Facade() { return scenes_->path() + "/facade.ply"; }

  static std::unique_ptr<Client> ClientOf(const ServerProcess& p) {
    client::ClientOptions o;
    o.server = p.address();
    o.retry_backoff_ms = 50;
    auto c = Client::Connect(o);
    EXPECT_TRUE(c.ok()) << c.status();
    return c.ok() ? std::move(c).value() : nullptr;
  }
  static v1::Job SubmitTiled(Client& c) {
    auto up = c.Upload(Facade());
    EXPECT_TRUE(up.ok()) << up.status();
    v1::SubmitJobRequest r;
    r.set_upload_id(up.ok() ? up->upload_id() : "");
    r.set_kind(v1::JOB_KIND_DETECT);
    r.mutable_parameters()->set_tile_size(7);
    auto job = c.Submit(r);
    EXPECT_TRUE(job.ok()) << job.status();
    return job.ok() ? *job : v1::Job();
  }
  // The tiles (child jobs) of `parent`.
  static std::vector<v1::Job> Tiles(Client& c, const std::string& parent) {
    std::vector<v1::Job> out;
    auto page = c.ListJobs(v1::JOB_STATE_UNSPECIFIED, 1000, "");
    EXPECT_TRUE(page.ok()) << page.status();
    if (page.ok())
      for (const auto& j : page->jobs())
        if (j.parent_id() == parent) out.push_back(j);
    return out;
  }
  static std::size_t Count(const std::string& log, const std::string& needle) {
    std::size_t n = 0;
    for (auto p = log.find(needle); p != std::string::npos; p = log.find(needle, p + 1)) ++n;
    return n;
  }
  // Checks the fetched result of a tiled job: one result for the whole scan, naming its tiles.
  void ExpectWholeResult(Client& c, const std::string& id, std::size_t tiles) {
    const std::string out = dir_.path() + "/out-" + id;
    auto m = c.FetchResults(id, out);
    ASSERT_TRUE(m.ok()) << m.status();
    std::ifstream in(out + "/result.json");
    std::stringstream text;
    text << in.rdbuf();
    const auto j = nlohmann::json::parse(text.str());
    EXPECT_EQ(j["tiles"]["count"].get<std::size_t>(), tiles);
    EXPECT_GT(j["symmetries"].size(), 0u);
    auto labels = ReadScan(out + "/labels.ply");
    ASSERT_TRUE(labels.ok()) << labels.status().ToString();
    EXPECT_EQ(labels->cloud.size(), points_);  // labels for every input point
  }

  static TempDir* scenes_;
  static std::size_t points_;
  TempDir dir_{"tiled"};
};
TempDir* TiledJobsTest::scenes_ = nullptr;
std::size_t TiledJobsTest::points_ = 0;

TEST_F(TiledJobsTest, OneWorkerRunsTheTilesOfItsTiledJobItself) {
  auto server = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data", {"--workers", "1", "--threads-per-job", "2"});
  ASSERT_TRUE(server);
  auto c = ClientOf(*server);
  const v1::Job job = SubmitTiled(*c);
  bool tiles_stage = false;
  auto end = c->Watch(job.id(), [&](const v1::JobEvent& e) { tiles_stage |= e.has_stage() && e.stage().stage() == "tiles"; });
  ASSERT_TRUE(end.ok()) << end.status() << "\n" << server->Log();
  ASSERT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message() << "\n" << server->Log();
  EXPECT_TRUE(tiles_stage);  // the parent reports its tiles' progress
  const std::vector<v1::Job> tiles = Tiles(*c, job.id());
  ASSERT_EQ(tiles.size(), 3u);
  std::set<int> indices;
  for (const auto& t : tiles) {
    EXPECT_EQ(t.state(), v1::JOB_STATE_SUCCEEDED) << t.id();
    EXPECT_TRUE(t.parameters().has_tile());
    EXPECT_FALSE(t.parameters().has_tile_size());
    EXPECT_TRUE(t.parameters().has_epsilon_res());  // the whole scan's scale
    indices.insert(t.parameters().tile().index());
  }
  EXPECT_EQ(indices, (std::set<int>{0, 1, 2}));
  // A tile is the server's to set; an overlap needs a tile size.
  v1::SubmitJobRequest bad;
  bad.set_upload_id(job.upload_id());
  bad.set_kind(v1::JOB_KIND_DETECT);
  *bad.mutable_parameters()->mutable_tile() = tiles[0].parameters().tile();
  auto refused = c->Submit(bad);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("parameters.tile"), std::string::npos) << refused.status();
  bad.mutable_parameters()->clear_tile();
  bad.mutable_parameters()->set_tile_overlap(2);
  EXPECT_EQ(c->Submit(bad).status().code(), absl::StatusCode::kInvalidArgument);
  // With one worker, the waiting parent ran every tile.
  EXPECT_EQ(Count(server->Log(), "event=tile_run_here"), 3u) << server->Log();
  ExpectWholeResult(*c, job.id(), 3);
}

TEST_F(TiledJobsTest, CancellingATiledJobCancelsItsTiles) {
  auto server = ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/data", {"--workers", "1", "--threads-per-job", "1"});
  ASSERT_TRUE(server);
  auto c = ClientOf(*server);
  const v1::Job job = SubmitTiled(*c);
  // Once a tile runs, cancel the parent.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool running = false;
  while (!running && std::chrono::steady_clock::now() < deadline) {
    for (const auto& t : Tiles(*c, job.id())) running |= t.state() == v1::JOB_STATE_RUNNING;
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(running) << server->Log();
  ASSERT_TRUE(c->Cancel(job.id()).ok());
  auto end = c->Watch(job.id());
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->state(), v1::JOB_STATE_CANCELLED) << end->error().message() << "\n" << server->Log();
  // No tile is left to run: each was cancelled (or had finished before the cancel).
  std::size_t cancelled = 0;
  for (const auto& t : Tiles(*c, job.id())) {
    EXPECT_TRUE(t.state() == v1::JOB_STATE_CANCELLED || t.state() == v1::JOB_STATE_SUCCEEDED) << v1::JobState_Name(t.state());
    cancelled += t.state() == v1::JOB_STATE_CANCELLED ? 1 : 0;
  }
  EXPECT_GE(cancelled, 1u);
}

TEST_F(TiledJobsTest, TilesSpreadOverReplicasAndSurviveAReplicaKilledMidTile) {
  std::string why;
  auto pg = testing::TestPostgres::Create(why);
  if (!pg) {
    if (testing::PostgresRequired()) FAIL() << why;
    GTEST_SKIP() << why;
  }
  std::vector<std::unique_ptr<ServerProcess>> replicas;
  for (int k = 0; k < 3; ++k) {
    const std::string name = "r" + std::to_string(k);
    replicas.push_back(ServerProcess::Start(SYMSCAN_SERVER_PATH, dir_.path() + "/shared",
                                            {"--store", pg->url(), "--replica-id", name, "--workers", "1", "--threads-per-job",
                                             "1", "--lease-seconds", "2"},
                                            dir_.path() + "/" + name));
    ASSERT_TRUE(replicas.back()) << name;
  }
  auto c = ClientOf(*replicas[0]);
  const v1::Job job = SubmitTiled(*c);
  // Kill r2 -9 while it runs a tile.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::string victim_tile;
  while (victim_tile.empty() && std::chrono::steady_clock::now() < deadline) {
    const std::string log = replicas[2]->Log();
    for (const auto& t : Tiles(*c, job.id()))
      if (t.state() == v1::JOB_STATE_RUNNING && Count(log, "job=" + t.id() + " event=started") > 0) victim_tile = t.id();
    if (victim_tile.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(victim_tile.empty()) << "r2 never ran a tile\n" << replicas[2]->Log();
  replicas[2]->Kill();
  auto end = c->Watch(job.id());
  ASSERT_TRUE(end.ok()) << end.status();
  ASSERT_EQ(end->state(), v1::JOB_STATE_SUCCEEDED) << end->error().message() << "\n" << replicas[0]->Log() << replicas[1]->Log();
  const std::vector<v1::Job> tiles = Tiles(*c, job.id());
  ASSERT_EQ(tiles.size(), 3u);
  std::string logs;
  for (const auto& r : replicas) logs += r->Log();
  for (const auto& t : tiles) {
    EXPECT_EQ(t.state(), v1::JOB_STATE_SUCCEEDED) << t.id();
    // Published exactly once, the killed replica's attempt never.
    EXPECT_EQ(Count(logs, "job=" + t.id() + " event=succeeded"), 1u) << t.id();
  }
  // Requeued when r2's lease expired, unless r2 finished it just before the kill.
  const bool finished_before_kill = Count(replicas[2]->Log(), "job=" + victim_tile + " event=succeeded") > 0;
  for (const auto& v : tiles) {
    if (v.id() == victim_tile && !finished_before_kill) {
      EXPECT_GE(v.attempts(), 2);
    }
  }
  ExpectWholeResult(*c, job.id(), 3);
}

}  // namespace
}  // namespace symscan
