// JobEvents: events reach the listeners of their job only, in publish order, and never after
// Unsubscribe returns, also with publishers on other threads.
#include "server/jobs/job_events.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace symscan::server {
namespace {

v1::JobEvent Stage(int percent) {
  v1::JobEvent e;
  e.mutable_stage()->set_stage("work");
  e.mutable_stage()->set_percent(percent);
  return e;
}

TEST(JobEventsTest, ListenersGetTheirJobsEventsInOrder) {
  JobEvents events;
  std::vector<int> a1, a2, b;
  events.Subscribe("a", [&](const v1::JobEvent& e) { a1.push_back(e.stage().percent()); });
  events.Subscribe("a", [&](const v1::JobEvent& e) { a2.push_back(e.stage().percent()); });
  events.Subscribe("b", [&](const v1::JobEvent& e) { b.push_back(e.stage().percent()); });
  for (int p : {10, 20, 30}) events.Publish("a", Stage(p));
  events.Publish("b", Stage(99));
  events.Publish("nobody", Stage(1));
  EXPECT_EQ(a1, (std::vector<int>{10, 20, 30}));
  EXPECT_EQ(a2, a1);
  EXPECT_EQ(b, (std::vector<int>{99}));
}

TEST(JobEventsTest, UnsubscribeStopsOnlyThatListener) {
  JobEvents events;
  int first = 0, second = 0;
  const std::uint64_t t1 = events.Subscribe("a", [&](const v1::JobEvent&) { ++first; });
  const std::uint64_t t2 = events.Subscribe("a", [&](const v1::JobEvent&) { ++second; });
  EXPECT_NE(t1, t2);
  events.Publish("a", Stage(1));
  events.Unsubscribe(t1);
  events.Unsubscribe(t1);      // twice is harmless
  events.Unsubscribe(123456);  // so is an unknown token
  events.Publish("a", Stage(2));
  EXPECT_EQ(first, 1);
  EXPECT_EQ(second, 2);
}

TEST(JobEventsTest, NoCallAfterUnsubscribeReturnsWhilePublishersRun) {
  JobEvents events;
  std::atomic<bool> subscribed{true}, stop{false};
  std::atomic<int> late{0}, calls{0};
  const std::uint64_t token = events.Subscribe("a", [&](const v1::JobEvent&) {
    ++calls;
    if (!subscribed) ++late;
  });
  std::vector<std::thread> publishers;
  for (int t = 0; t < 3; ++t)
    publishers.emplace_back([&] {
      while (!stop) events.Publish("a", Stage(5));
    });
  while (calls < 1000) std::this_thread::yield();
  events.Unsubscribe(token);
  subscribed = false;
  const int at_unsubscribe = calls;
  for (int i = 0; i < 1000; ++i) events.Publish("a", Stage(6));
  stop = true;
  for (auto& t : publishers) t.join();
  EXPECT_EQ(late.load(), 0);
  EXPECT_EQ(calls.load(), at_unsubscribe);
}

TEST(JobEventsTest, CloseAllReachesEverySubscriberOnceAndNoneAfterUnsubscribe) {
  JobEvents events;
  int closed_a = 0, closed_b = 0, closed_c = 0;
  events.Subscribe("a", [](const v1::JobEvent&) {}, [&] { ++closed_a; });
  events.Subscribe("b", [](const v1::JobEvent&) {}, [&] { ++closed_b; });
  const auto c = events.Subscribe("b", [](const v1::JobEvent&) {}, [&] { ++closed_c; });
  events.Subscribe("d", [](const v1::JobEvent&) {});  // no closer: nothing to call
  events.Unsubscribe(c);
  events.CloseAll();
  EXPECT_EQ(closed_a, 1);
  EXPECT_EQ(closed_b, 1);
  EXPECT_EQ(closed_c, 0);
}

TEST(JobEventsTest, NowIsUnixMilliseconds) {
  const std::int64_t now = NowMs();
  EXPECT_GT(now, 1'600'000'000'000);  // after September 2020
  EXPECT_LT(now, 4'000'000'000'000);
}

}  // namespace
}  // namespace symscan::server
