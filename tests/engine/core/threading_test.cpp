// ThreadLimit: the per-call cap on TBB (and OpenMP) threads, alone and nested.
#include "engine/core/threading.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

namespace symscan {
namespace {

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
