#include "tests/bench/tiles_bench_server.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "client/sdk/symscan_client.h"
#include "tests/support/server_process.h"

namespace symscan::bench {
namespace {

// User + system CPU seconds of a live process (/proc/PID/stat fields 14 and 15).
double CpuSeconds(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  double ticks = 0;
  for (int k = 3; k <= 15 && rest >> field; ++k)
    if (k >= 14) ticks += std::stod(field);
  return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

Status FromAbsl(const absl::Status& s) { return s.ok() ? Status::Ok() : InternalError(std::string(s.message())); }

}  // namespace

StatusOr<ServerTiledRun> RunTiledOnServers(const std::string& input, double tile_size, int replicas, const std::string& store_url,
                                           const std::string& work_dir, int threads_per_job) {
  if (replicas > 1 && store_url.rfind("postgresql://", 0) != 0)
    return InvalidArgumentError("--server-replicas > 1 needs --store postgresql://... (SQLite serves one process)");
  std::vector<std::unique_ptr<testing::ServerProcess>> servers;
  for (int k = 0; k < replicas; ++k) {
    std::vector<std::string> args = {"--replica-id", "r" + std::to_string(k), "--workers", "1", "--threads-per-job",
                                     std::to_string(threads_per_job)};
    if (!store_url.empty()) args.insert(args.end(), {"--store", store_url});
    const std::string run = work_dir + "/replica" + std::to_string(k);
    std::error_code ec;
    std::filesystem::create_directories(run, ec);
    auto p = testing::ServerProcess::Start(SYMSCAN_SERVER_PATH, work_dir + "/data", args, run);
    if (!p) return UnavailableError("replica " + std::to_string(k) + " did not start");
    servers.push_back(std::move(p));
  }
  client::ClientOptions co;
  co.server = servers[0]->address();
  auto c = client::Client::Connect(co);
  if (!c.ok()) return FromAbsl(c.status());
  auto up = (*c)->Upload(input);
  if (!up.ok()) return FromAbsl(up.status());
  std::vector<double> cpu0;
  for (auto& s : servers) cpu0.push_back(CpuSeconds(s->pid()));
  v1::SubmitJobRequest req;
  req.set_upload_id(up->upload_id());
  req.set_kind(v1::JOB_KIND_DETECT);
  req.mutable_parameters()->set_tile_size(tile_size);
  const auto t0 = std::chrono::steady_clock::now();
  auto job = (*c)->Submit(req);
  if (!job.ok()) return FromAbsl(job.status());
  auto end = (*c)->Watch(job->id());
  ServerTiledRun out;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!end.ok()) return FromAbsl(end.status());
  if (end->state() != v1::JOB_STATE_SUCCEEDED) return InternalError("the tiled job ended " + v1::JobState_Name(end->state()) + ": " + end->error().message());
  out.result_dir = work_dir + "/tiled-server";
  if (auto m = (*c)->FetchResults(job->id(), out.result_dir); !m.ok()) return FromAbsl(m.status());
  std::ostringstream r;
  for (std::size_t k = 0; k < servers.size(); ++k) {
    const double cpu = CpuSeconds(servers[k]->pid()) - cpu0[k];
    const std::string log = servers[k]->Log();
    r << "  replica r" << k << ": CPU " << cpu << " s, jobs started " << Count(log, "event=started") << " (of which tiles run by a waiting parent "
      << Count(log, "event=tile_run_here") << ")\n";
  }
  out.report = r.str();
  for (auto& s : servers) s->Terminate(30000);
  return out;
}

}  // namespace symscan::bench
