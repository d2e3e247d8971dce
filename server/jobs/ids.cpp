#include "server/jobs/ids.h"

#include <cstdio>
#include <mutex>
#include <random>

namespace symscan::server {

std::string NewId(const std::string& prefix) {
  static std::mutex mu;
  static std::mt19937_64 rng{(static_cast<std::uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}()};
  std::uint64_t v = 0;
  {
    std::lock_guard lock(mu);
    v = rng();
  }
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return prefix + buf;
}

}  // namespace symscan::server
