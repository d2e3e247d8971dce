#include "engine/core/progress.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <thread>
#include <vector>

#include "engine/core/threading.h"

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

TEST(ProgressTest, StopIsSeenByAllThreads) {
  Progress p;
  p.start("work");
  std::atomic<int> stopped{0};
  std::vector<std::thread> ts;
  for (int i = 0; i < 4; ++i)
    ts.emplace_back([&] {
      while (!p.was_interrupted(1)) std::this_thread::yield();
      ++stopped;
    });
  p.RequestStop();
  for (auto& t : ts) t.join();
  EXPECT_EQ(stopped.load(), 4);
}

TEST(ThreadLimitTest, ZeroMeansHardware) {
  ThreadLimit all(0);
  EXPECT_EQ(all.threads(), HardwareThreads());
  ThreadLimit one(1);
  EXPECT_EQ(one.threads(), 1);
}

TEST(ThreadLimitTest, RunConfinesTbbToTheArena) {
  int seen = 0;
  ThreadLimit(1).Run([&] { seen = tbb::this_task_arena::max_concurrency(); });
  EXPECT_EQ(seen, 1);
  // Two limits at once (the server's concurrent jobs) do not constrain each other.
  int outer = 0, inner = 0;
  ThreadLimit(2).Run([&] {
    outer = tbb::this_task_arena::max_concurrency();
    ThreadLimit(1).Run([&] { inner = tbb::this_task_arena::max_concurrency(); });
  });
  EXPECT_EQ(outer, 2);
  EXPECT_EQ(inner, 1);
}

}  // namespace
}  // namespace symscan
