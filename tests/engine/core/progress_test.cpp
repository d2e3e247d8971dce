#include "engine/core/progress.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace symscan {
namespace {

TEST(ProgressTest, ReportsMonotonePercentPerStage) {
  std::vector<std::pair<std::string, int>> seen;
  Progress p([&](const std::string& s, int pct) { seen.emplace_back(s, pct); });
  p.start("a");
  EXPECT_FALSE(p.was_interrupted(10));
  EXPECT_FALSE(p.was_interrupted(5));  // lower percent is not reported again
  EXPECT_FALSE(p.was_interrupted(50));
  p.end();
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[0], std::make_pair(std::string("a"), 0));
  EXPECT_EQ(seen[1].second, 10);
  EXPECT_EQ(seen[2].second, 50);
  EXPECT_EQ(seen[3].second, 100);
}

// Each thread gives up after a deadline, so a stop that is never seen fails the test instead
// of hanging it (core_test also has a short ctest TIMEOUT).
TEST(ProgressTest, StopIsSeenByAllThreads) {
  Progress p;
  p.start("work");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  std::atomic<int> stopped{0};
  std::vector<std::thread> ts;
  for (int i = 0; i < 4; ++i)
    ts.emplace_back([&] {
      while (!p.was_interrupted(1)) {
        if (std::chrono::steady_clock::now() > deadline) return;
        std::this_thread::yield();
      }
      ++stopped;
    });
  p.RequestStop();
  for (auto& t : ts) t.join();
  EXPECT_EQ(stopped.load(), 4);
}

}  // namespace
}  // namespace symscan
