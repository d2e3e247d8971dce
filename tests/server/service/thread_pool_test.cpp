// ThreadPool: every posted task runs, one thread runs them in order, and the destructor runs
// what was posted before joining.
#include "server/service/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <vector>

namespace symscan::server {
namespace {

TEST(ThreadPoolTest, OneThreadRunsTasksInOrder) {
  std::vector<int> order;
  {
    ThreadPool pool(1);
    for (int i = 0; i < 100; ++i) pool.Post([&order, i] { order.push_back(i); });
  }
  ASSERT_EQ(order.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(order[i], i);
}

TEST(ThreadPoolTest, DestructorRunsEveryPostedTask) {
  std::atomic<int> ran{0};
  {
    ThreadPool pool(3);
    for (int i = 0; i < 1000; ++i) pool.Post([&] { ++ran; });
  }
  EXPECT_EQ(ran.load(), 1000);
}

TEST(ThreadPoolTest, TasksRunConcurrently) {
  // Two tasks that each wait for the other can only both finish on two threads.
  ThreadPool pool(2);
  std::promise<void> a, b;
  std::future<void> fa = a.get_future(), fb = b.get_future();
  std::promise<bool> done_a, done_b;
  pool.Post([&] {
    a.set_value();
    done_a.set_value(fb.wait_for(std::chrono::seconds(30)) == std::future_status::ready);
  });
  pool.Post([&] {
    b.set_value();
    done_b.set_value(fa.wait_for(std::chrono::seconds(30)) == std::future_status::ready);
  });
  EXPECT_TRUE(done_a.get_future().get());
  EXPECT_TRUE(done_b.get_future().get());
}

TEST(ThreadPoolTest, ZeroThreadsStillRunsTasks) {
  std::promise<void> ran;
  ThreadPool pool(0);
  pool.Post([&] { ran.set_value(); });
  EXPECT_EQ(ran.get_future().wait_for(std::chrono::seconds(30)), std::future_status::ready);
}

}  // namespace
}  // namespace symscan::server
