// Timing helpers shared by the symscan-bench commands.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <vector>

namespace symscan::bench {

// Wall-clock seconds that f takes.
inline double Seconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The median (upper median for an even count); v must not be empty.
inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace symscan::bench
