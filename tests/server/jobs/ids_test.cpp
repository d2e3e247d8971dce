// NewId: the prefix, 16 lower-case hex digits, and no repeats across threads.
#include "server/jobs/ids.h"

#include <gtest/gtest.h>

#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace symscan::server {
namespace {

TEST(IdsTest, PrefixThenSixteenHexDigits) {
  for (const char* prefix : {"j-", "u-", ""}) {
    const std::string id = NewId(prefix);
    ASSERT_EQ(id.size(), std::string(prefix).size() + 16) << id;
    EXPECT_EQ(id.rfind(prefix, 0), 0u) << id;
    for (char c : id.substr(std::string(prefix).size())) EXPECT_TRUE((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')) << id;
  }
}

TEST(IdsTest, ConcurrentCallsNeverRepeat) {
  std::mutex mu;
  std::set<std::string> seen;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      std::vector<std::string> mine;
      for (int i = 0; i < 5000; ++i) mine.push_back(NewId("j-"));
      std::lock_guard lock(mu);
      seen.insert(mine.begin(), mine.end());
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(seen.size(), 20000u);
}

}  // namespace
}  // namespace symscan::server
