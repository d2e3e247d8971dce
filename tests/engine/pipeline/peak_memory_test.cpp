#include "engine/pipeline/peak_memory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <string>

namespace symscan {
namespace {

// A field of /proc/self/status in KiB ("VmHWM", "VmRSS"), or -1.
double StatusKiB(const std::string& field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1));
  return -1;
}

TEST(PeakMemoryTest, IsTheKernelsHighWaterMarkInMiB) {
  const double before = PeakMemoryMb();
  const double hwm_kib = StatusKiB("VmHWM");
  const double after = PeakMemoryMb();
  ASSERT_GT(hwm_kib, 0);
  EXPECT_GT(before, 0);
  EXPECT_LE(before, after);
  // The peak of this process's resident set, in MiB: between the two readings around VmHWM.
  EXPECT_GE(hwm_kib / 1024.0, before - 1.0);
  EXPECT_LE(hwm_kib / 1024.0, after + 1.0);
}

TEST(PeakMemoryTest, RisesWhenTheResidentSetExceedsTheOldPeak) {
  const double before = PeakMemoryMb();
  const double rss_mib = StatusKiB("VmRSS") / 1024.0;
  ASSERT_GT(rss_mib, 0);
  // Touch enough memory to go 64 MiB past the old peak.
  const std::size_t bytes = static_cast<std::size_t>((std::max(0.0, before - rss_mib) + 64.0) * 1024 * 1024);
  std::unique_ptr<char[]> block(new char[bytes]);
  volatile char* pages = block.get();
  for (std::size_t i = 0; i < bytes; i += 4096) pages[i] = 1;  // one write per page makes it resident
  const double after = PeakMemoryMb();
  EXPECT_GE(after, before + 48.0) << "before " << before << " MiB, touched " << bytes / (1024 * 1024) << " MiB";
  block.reset();
  EXPECT_GE(PeakMemoryMb(), after);  // a peak never falls
}

}  // namespace
}  // namespace symscan
