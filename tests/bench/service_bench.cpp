// symscan-bench service: the service against raw loopback baselines, in one run.
//   1. Upload throughput (SDK -> symscan-server, fsync per 1 MiB chunk) vs a raw loopback TCP
//      copy of the same bytes into a file (with and without fdatasync per MiB).
//   2. Result-stream throughput (FetchResults, FILES view) vs a raw loopback copy of the same bytes.
//   3. N concurrent clients each submitting and fetching a small job: every job must complete
//      exactly once; p50/p99 latency of SubmitJob and GetJob vs a raw loopback TCP round trip.
//   4. The job store's coordination cost, SQLite and PostgreSQL, 1/2/4 replicas
//      (coordination_bench.cpp), against a raw SELECT 1 and a real 1M-point job.
// Peak RSS of the server (VmHWM) and of this process are printed at the end.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "tests/bench/coordination_bench.h"
#include "tests/bench/flags.h"
#include "client/sdk/symscan_client.h"
#include "engine/io/ply_writer.h"
#include "engine/pipeline/peak_memory.h"
#include "tests/support/glyph_plate.h"
#include "tests/support/server_process.h"

namespace symscan::bench {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

double Median(std::vector<double> v) { return Percentile(std::move(v), 0.5); }

int Listen(int& port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::listen(s, 1);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  port = ntohs(a.sin_port);
  return s;
}

int Dial(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  const int one = 1;
  ::setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return s;
}

// Sends `data` over a loopback TCP connection; the receiver writes it to `out_path`
// (fdatasync after every MiB if `sync`). Returns seconds.
double RawCopy(const std::string& data, const std::string& out_path, bool sync) {
  int port = 0;
  const int ls = Listen(port);
  const auto t0 = Clock::now();
  std::thread rx([&] {
    const int c = ::accept(ls, nullptr, nullptr);
    std::FILE* f = std::fopen(out_path.c_str(), "wb");
    std::vector<char> buf(1 << 20);
    std::size_t since_sync = 0;
    for (;;) {
      const ssize_t n = ::recv(c, buf.data(), buf.size(), 0);
      if (n <= 0) break;
      std::fwrite(buf.data(), 1, static_cast<std::size_t>(n), f);
      since_sync += static_cast<std::size_t>(n);
      if (sync && since_sync >= (1u << 20)) {
        std::fflush(f);
        ::fdatasync(::fileno(f));
        since_sync = 0;
      }
    }
    std::fflush(f);
    if (sync) ::fdatasync(::fileno(f));
    std::fclose(f);
    ::close(c);
  });
  const int s = Dial(port);
  for (std::size_t off = 0; off < data.size();) {
    const ssize_t n = ::send(s, data.data() + off, std::min<std::size_t>(1 << 20, data.size() - off), 0);
    if (n <= 0) break;
    off += static_cast<std::size_t>(n);
  }
  ::shutdown(s, SHUT_WR);
  rx.join();
  ::close(s);
  ::close(ls);
  return Since(t0);
}

// Round trips of 64 bytes over loopback TCP, in milliseconds.
std::vector<double> RawRoundTrips(int n) {
  int port = 0;
  const int ls = Listen(port);
  std::thread echo([&] {
    const int c = ::accept(ls, nullptr, nullptr);
    const int one = 1;
    ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    char buf[64];
    for (int i = 0; i < n; ++i) {
      if (::recv(c, buf, sizeof buf, MSG_WAITALL) != 64) break;
      ::send(c, buf, sizeof buf, 0);
    }
    ::close(c);
  });
  const int s = Dial(port);
  std::vector<double> ms;
  char buf[64] = {};
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    ::send(s, buf, sizeof buf, 0);
    ::recv(s, buf, sizeof buf, MSG_WAITALL);
    ms.push_back(1e3 * Since(t0));
  }
  echo.join();
  ::close(s);
  ::close(ls);
  return ms;
}

double ServerPeakMb(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

int RunServiceBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"upload-mb", "clients", "fetch-repeat", "server", "postgres", "coordination-points",
                                   "coordination-jobs"}, {});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench service: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const auto upload_mb = flags->GetInt("upload-mb", 1, 65536);
  const auto clients_flag = flags->GetInt("clients", 1, 1000);
  const auto repeat_flag = flags->GetInt("fetch-repeat", 1, 1000);
  if (!upload_mb.ok() || !clients_flag.ok() || !repeat_flag.ok()) {
    std::fprintf(stderr, "symscan-bench service: bad numeric option\n");
    return 2;
  }
  const std::size_t mb = static_cast<std::size_t>(upload_mb->value_or(256));
  const int clients = static_cast<int>(clients_flag->value_or(50));
  const int fetch_repeat = static_cast<int>(repeat_flag->value_or(10));
  const std::string server_bin = flags->Get("server").value_or(SYMSCAN_SERVER_PATH);
  const char* pg_env = std::getenv("SYMSCAN_TEST_POSTGRES");
  const std::string postgres = flags->Get("postgres").value_or(pg_env ? pg_env : "");
  const auto coord_points = flags->GetInt("coordination-points", 1000, 100'000'000);
  const auto coord_jobs = flags->GetInt("coordination-jobs", 10, 100000);
  if (!coord_points.ok() || !coord_jobs.ok()) {
    std::fprintf(stderr, "symscan-bench service: bad numeric option\n");
    return 2;
  }

  testing::TempDir dir("service_bench");
  auto server = testing::ServerProcess::Start(server_bin, dir.path() + "/data", {"--workers", "2", "--threads-per-job", "1"});
  if (!server) return 1;
  client::ClientOptions co;
  co.server = server->address();
  auto c = client::Client::Connect(co);
  if (!c.ok()) return 1;
  client::Client& cl = **c;
  std::printf("== symscan-bench service: server %s, %zu MiB upload, %d concurrent clients\n", co.server.c_str(), mb, clients);

  // 1. Upload throughput.
  std::string blob(mb << 20, '\0');
  std::mt19937_64 rng(1);
  for (std::size_t i = 0; i + 8 <= blob.size(); i += 8) {
    const std::uint64_t v = rng();
    std::memcpy(&blob[i], &v, 8);
  }
  const std::string blob_path = dir.path() + "/blob.ply";  // random bytes: uploads are not parsed
  {
    std::ofstream(blob_path, std::ios::binary) << blob;
  }
  const double raw_s = RawCopy(blob, dir.path() + "/raw_copy.bin", false);
  const double raw_sync_s = RawCopy(blob, dir.path() + "/raw_copy_sync.bin", true);
  auto t0 = Clock::now();
  auto up = cl.Upload(blob_path);
  const double ours_s = Since(t0);
  if (!up.ok()) {
    std::fprintf(stderr, "upload failed: %s\n", std::string(up.status().message()).c_str());
    return 1;
  }
  const double mib = static_cast<double>(mb);
  std::printf("upload %zu MiB (includes client sha256 and server-side verification):\n", mb);
  std::printf("  raw loopback socket -> file             %8.1f MB/s\n", mib / raw_s);
  std::printf("  raw loopback socket -> file, fsync/MiB  %8.1f MB/s\n", mib / raw_sync_s);
  std::printf("  symscan UploadScan (fsync every 8 MiB)  %8.1f MB/s   ours/raw = %.2f, ours/raw+fsync = %.2f\n", mib / ours_s,
              raw_s / ours_s, raw_sync_s / ours_s);
  std::error_code ec;
  fs::remove(dir.path() + "/raw_copy.bin", ec);
  fs::remove(dir.path() + "/raw_copy_sync.bin", ec);
  blob.clear();
  blob.shrink_to_fit();

  // 2. Result-stream throughput: one detect job on the default glyph plate, fetched repeatedly.
  const auto plate = testing::GenerateGlyphPlate({});
  const std::string plate_path = dir.path() + "/plate.ply";
  if (!WritePly(plate_path, plate.cloud).ok()) return 1;
  auto pu = cl.Upload(plate_path);
  v1::SubmitJobRequest req;
  req.set_upload_id(pu->upload_id());
  req.set_kind(v1::JOB_KIND_DETECT);
  req.mutable_parameters()->set_seed(1);
  auto job = cl.Submit(req);
  auto done = cl.Watch(job->id());
  if (!done.ok() || done->state() != v1::JOB_STATE_SUCCEEDED) {
    std::fprintf(stderr, "detect job failed\n");
    return 1;
  }
  std::vector<double> fetch_s;
  std::uint64_t result_bytes = 0;
  for (int r = 0; r < fetch_repeat; ++r) {
    const std::string out = dir.path() + "/fetch" + std::to_string(r);
    t0 = Clock::now();
    auto m = cl.FetchResults(job->id(), out);
    fetch_s.push_back(Since(t0));
    if (!m.ok()) return 1;
    result_bytes = 0;
    for (const auto& f : m->files()) result_bytes += f.size();
    fs::remove_all(out, ec);
  }
  std::string result_blob;
  for (const auto& e : fs::directory_iterator(dir.path() + "/data/results/" + job->id() + "/" + std::to_string(done->attempts()) + "/out")) result_blob += Slurp(e.path());
  std::vector<double> raw_fetch;
  for (int r = 0; r < fetch_repeat; ++r) raw_fetch.push_back(RawCopy(result_blob, dir.path() + "/raw_fetch.bin", false));
  const double rmb = static_cast<double>(result_bytes) / (1 << 20);
  std::printf("result stream %.1f MiB (%d fetches, medians; includes client sha256 checks):\n", rmb, fetch_repeat);
  std::printf("  raw loopback socket -> file             %8.1f MB/s\n", rmb / Median(raw_fetch));
  std::printf("  symscan StreamResults -> FetchResults   %8.1f MB/s   ours/raw = %.2f\n", rmb / Median(fetch_s),
              Median(raw_fetch) / Median(fetch_s));

  // 3. Concurrent clients, each submitting and fetching a small features job.
  const auto small = testing::GenerateGlyphPlate({.copies_per_type = 2, .spacing = 0.02, .seed = 7});
  const std::string small_path = dir.path() + "/small.ply";
  if (!WritePly(small_path, small.cloud).ok()) return 1;
  auto su = cl.Upload(small_path);
  std::mutex mu;
  std::vector<double> submit_ms, get_ms, total_s;
  std::vector<std::string> ids;
  std::atomic<int> failures{0};
  t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int i = 0; i < clients; ++i)
    threads.emplace_back([&, i] {
      auto ci = client::Client::Connect(co);
      v1::SubmitJobRequest r;
      r.set_upload_id(su->upload_id());
      r.set_kind(v1::JOB_KIND_FEATURES);
      r.set_idempotency_key("bench-client-" + std::to_string(i));
      const auto ts = Clock::now();
      auto j = (*ci)->Submit(r);
      const double sms = 1e3 * Since(ts);
      if (!j.ok()) {
        ++failures;
        return;
      }
      std::vector<double> gets;
      v1::Job last;
      for (;;) {
        const auto tg = Clock::now();
        auto g = (*ci)->GetJob(j->id());
        gets.push_back(1e3 * Since(tg));
        if (!g.ok()) {
          ++failures;
          return;
        }
        last = *g;
        if (last.state() >= v1::JOB_STATE_SUCCEEDED) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      const std::string out = dir.path() + "/client" + std::to_string(i);
      const bool fetched = last.state() == v1::JOB_STATE_SUCCEEDED && (*ci)->FetchResults(j->id(), out).ok();
      if (!fetched || last.attempts() != 1) ++failures;
      std::lock_guard lock(mu);
      submit_ms.push_back(sms);
      get_ms.insert(get_ms.end(), gets.begin(), gets.end());
      total_s.push_back(Since(ts));
      ids.push_back(j->id());
    });
  for (auto& t : threads) t.join();
  const double wall = Since(t0);
  const std::set<std::string> unique(ids.begin(), ids.end());
  std::size_t listed = 0;
  std::string token;
  do {
    auto page = cl.ListJobs(v1::JOB_STATE_UNSPECIFIED, 1000, token);
    if (!page.ok()) break;
    for (const auto& j : page->jobs()) listed += j.kind() == v1::JOB_KIND_FEATURES ? 1 : 0;
    token = page->next_page_token();
  } while (!token.empty());
  const auto rtt = RawRoundTrips(2000);
  std::printf("%d concurrent clients, one small features job each (%zu points), %.1f s wall:\n", clients, small.cloud.size(), wall);
  std::printf("  jobs: %zu completed, %zu distinct ids, %zu features jobs in the store, %d failures -> %s\n", ids.size(),
              unique.size(), listed, failures.load(),
              ids.size() == static_cast<std::size_t>(clients) && unique.size() == ids.size() && listed == ids.size() &&
                      failures == 0
                  ? "every job exactly once"
                  : "LOST OR DUPLICATED JOBS");
  std::printf("  raw loopback TCP round trip   p50 %7.3f ms  p99 %7.3f ms\n", Percentile(rtt, 0.5), Percentile(rtt, 0.99));
  std::printf("  SubmitJob                     p50 %7.3f ms  p99 %7.3f ms  (p50 ratio %.0fx)\n", Percentile(submit_ms, 0.5),
              Percentile(submit_ms, 0.99), Percentile(submit_ms, 0.5) / std::max(1e-9, Percentile(rtt, 0.5)));
  std::printf("  GetJob (%zu calls)             p50 %7.3f ms  p99 %7.3f ms  (p50 ratio %.0fx)\n", get_ms.size(),
              Percentile(get_ms, 0.5), Percentile(get_ms, 0.99), Percentile(get_ms, 0.5) / std::max(1e-9, Percentile(rtt, 0.5)));
  std::printf("  submit -> fetched, per client p50 %7.2f s   p99 %7.2f s\n", Percentile(total_s, 0.5), Percentile(total_s, 0.99));
  const double server_peak = ServerPeakMb(server->pid());
  const int rc = server->Terminate(60000);

  // 4. Coordination cost of the job store.
  const int coord_rc = RunCoordinationBench(postgres, dir.path(), static_cast<int>(coord_points->value_or(1'000'000)),
                                            static_cast<int>(coord_jobs->value_or(200)));
  std::printf("peak RSS: server %.0f MiB, bench process %.0f MiB\n", server_peak, PeakMemoryMb());
  return failures == 0 && rc == 0 && coord_rc == 0 ? 0 : 1;
}

}  // namespace symscan::bench
