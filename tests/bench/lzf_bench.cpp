// symscan-bench lzf: LZF decompression of PCD binary_compressed payloads, our hand-written
// decoder against Debian's liblzf, side by side on the same bytes. The payloads are a
// generated facade scan written as PCL writes binary_compressed (fields column by column:
// x y z intensity rgb as float32, then one LZF block), and the payload of each FILE.pcd given.
// Each decode runs in a child process of its own (fork), so the child's peak RSS is that
// decoder's peak memory over the same baseline; runs alternate between the two decoders.
#include <lzf.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/io/lzf_decompress.h"
#include "tests/bench/flags.h"
#include "tests/bench/timing.h"
#include "tests/support/facade_scene.h"

namespace symscan::bench {
namespace {

struct Payload {
  std::string name;
  std::string compressed;
  std::size_t size = 0;  // uncompressed bytes
};

using Decoder = std::function<StatusOr<std::vector<char>>(std::string_view, std::size_t)>;

StatusOr<std::vector<char>> DecodeWithLiblzf(std::string_view in, std::size_t size) {
  std::vector<char> out(size);
  const unsigned got = lzf_decompress(in.data(), static_cast<unsigned>(in.size()), out.data(), static_cast<unsigned>(size));
  if (got != size) return DataLossError("liblzf: decompressed " + std::to_string(got) + " of " + std::to_string(size) + " bytes");
  return out;
}

// A facade scan of `points` points in PCD binary_compressed layout (as PCL writes it).
Payload GeneratedPayload(std::size_t points) {
  const testing::FacadeScene scene = testing::GenerateFacadeScene({.points = points, .stations = 2});
  const std::size_t n = scene.cloud.size();
  std::vector<float> columns(5 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = scene.cloud.positions[i];
    for (int a = 0; a < 3; ++a) columns[a * n + i] = p[a];
    // Intensity falls with range as a scanner's does, quantised to 12 bits; colour per element.
    const float range = (p - Eigen::Vector3f(0, -12, 1.7f)).norm();
    columns[3 * n + i] = std::round(4095.0f / (1.0f + 0.02f * range * range));
    const std::uint32_t rgb = scene.label[i] < 0 ? 0xb0a090u : 0x404850u + 0x030201u * static_cast<std::uint32_t>(scene.label[i] % 16);
    std::memcpy(&columns[4 * n + i], &rgb, 4);
  }
  Payload out;
  out.name = "generated facade, " + std::to_string(n) + " points, x y z intensity rgb";
  out.size = columns.size() * sizeof(float);
  out.compressed.resize(out.size + out.size / 16 + 64);
  const unsigned c = lzf_compress(columns.data(), static_cast<unsigned>(out.size), out.compressed.data(),
                                  static_cast<unsigned>(out.compressed.size()));
  out.compressed.resize(c);
  return out;
}

// The LZF block of a binary_compressed PCD file; empty name if it has none.
Payload FilePayload(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string data = ss.str();
  const std::string marker = "DATA binary_compressed";
  const std::size_t at = data.find(marker);
  const std::size_t body = at == std::string::npos ? at : data.find('\n', at);
  if (body == std::string::npos || data.size() < body + 9) return {};
  std::uint32_t csize = 0, usize = 0;
  std::memcpy(&csize, data.data() + body + 1, 4);
  std::memcpy(&usize, data.data() + body + 5, 4);
  if (data.size() < body + 9 + csize) return {};
  return {path, data.substr(body + 9, csize), usize};
}

struct Run {
  double seconds = -1;  // < 0: the decode failed
  double peak_mb = 0;   // the child's peak RSS
};

// Decodes `p` once in a child process; the child reports its time through a pipe.
Run RunInChild(const Payload& p, const Decoder& decode, const std::vector<char>* expected) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::vector<char> out;
    double secs = Seconds([&] {
      auto r = decode(p.compressed, p.size);
      if (r.ok()) out = std::move(r).value();
    });
    if (out.size() != p.size || (expected && out != *expected)) secs = -1;
    (void)!::write(fds[1], &secs, sizeof secs);
    ::_exit(0);
  }
  ::close(fds[1]);
  Run run;
  if (::read(fds[0], &run.seconds, sizeof run.seconds) != sizeof run.seconds) run.seconds = -1;
  ::close(fds[0]);
  int status = 0;
  rusage usage{};
  ::wait4(pid, &status, 0, &usage);
  run.peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  return run;
}

}  // namespace

int RunLzfBench(const std::vector<std::string>& args) {
  auto flags = Flags::Parse(args, {"points", "repeat"}, {});
  if (!flags.ok()) {
    std::fprintf(stderr, "symscan-bench lzf: %s\n", flags.status().ToString().c_str());
    return 2;
  }
  const auto points_flag = flags->GetInt("points", 1000, 100'000'000);
  const auto repeat_flag = flags->GetInt("repeat", 1, 100);
  if (!points_flag.ok() || !repeat_flag.ok()) {
    std::fprintf(stderr, "symscan-bench lzf: bad numeric option\n");
    return 2;
  }
  const long long points = points_flag->value_or(4'000'000);
  const long long repeat = repeat_flag->value_or(7);
  const std::vector<std::string>& files = flags->positional();
  std::printf("== symscan-bench lzf: PCD binary_compressed payloads, median of %lld runs, one process per decode\n", repeat);
  std::vector<Payload> payloads;
  payloads.push_back(GeneratedPayload(static_cast<std::size_t>(points)));
  for (const std::string& f : files) {
    Payload p = FilePayload(f);
    if (p.name.empty()) {
      std::fprintf(stderr, "symscan-bench lzf: %s has no binary_compressed payload\n", f.c_str());
      return 1;
    }
    payloads.push_back(std::move(p));
  }
  int failures = 0;
  for (const Payload& p : payloads) {
    auto reference = DecodeWithLiblzf(p.compressed, p.size);
    if (!reference.ok()) {
      std::fprintf(stderr, "symscan-bench lzf: %s: %s\n", p.name.c_str(), reference.status().ToString().c_str());
      ++failures;
      continue;
    }
    std::vector<double> ours, lib, ours_mb, lib_mb;
    bool same = true;
    // The baseline: a child that decodes nothing (what every child inherits from this process).
    const Decoder nothing = [](std::string_view, std::size_t) -> StatusOr<std::vector<char>> { return std::vector<char>(); };
    const double baseline_mb = RunInChild({p.name, "", 0}, nothing, nullptr).peak_mb;
    for (long long r = 0; r < repeat; ++r) {
      // Alternate which decoder goes first, so a change in machine load hits both alike.
      Run a, b;
      if (r % 2 == 0) {
        a = RunInChild(p, LzfDecompress, &*reference);
        b = RunInChild(p, DecodeWithLiblzf, &*reference);
      } else {
        b = RunInChild(p, DecodeWithLiblzf, &*reference);
        a = RunInChild(p, LzfDecompress, &*reference);
      }
      same = same && a.seconds >= 0 && b.seconds >= 0;
      ours.push_back(a.seconds);
      lib.push_back(b.seconds);
      ours_mb.push_back(a.peak_mb);
      lib_mb.push_back(b.peak_mb);
    }
    const double mo = Median(ours), ml = Median(lib);
    const double mb = static_cast<double>(p.size) / (1 << 20);
    std::printf("  %s\n    %.1f MiB -> %.1f MiB (%.2fx)\n", p.name.c_str(), static_cast<double>(p.compressed.size()) / (1 << 20), mb,
                static_cast<double>(p.size) / static_cast<double>(p.compressed.size()));
    std::printf("    ours   %.4f s (%.0f MiB/s), peak RSS %.0f MiB (+%.0f over the %.0f MiB baseline)\n", mo, mb / mo,
                Median(ours_mb), Median(ours_mb) - baseline_mb, baseline_mb);
    std::printf("    liblzf %.4f s (%.0f MiB/s), peak RSS %.0f MiB (+%.0f over the %.0f MiB baseline)\n", ml, mb / ml,
                Median(lib_mb), Median(lib_mb) - baseline_mb, baseline_mb);
    std::printf("    liblzf/ours time ratio %.2f, %s\n", ml / mo, same ? "identical output" : "OUTPUT DIFFERS OR FAILED");
    failures += same ? 0 : 1;
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace symscan::bench
