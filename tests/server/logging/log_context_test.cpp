// The job context of log lines: lines logged under ScopedLogJob carry "job=<id> ", other
// threads' lines and lines that already name the job do not get it twice.
#include "server/logging/log_context.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <sstream>
#include <thread>

namespace symscan::server {
namespace {

class LogContextTest : public ::testing::Test {
 protected:
  void SetUp() override {
    previous_ = spdlog::default_logger();
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out_);
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("log_context_test", sink));
    InstallLogPattern();
  }
  void TearDown() override { spdlog::set_default_logger(previous_); }
  std::ostringstream out_;
  std::shared_ptr<spdlog::logger> previous_;
};

TEST_F(LogContextTest, LinesOfAJobCarryItsId) {
  spdlog::info("before");
  {
    const ScopedLogJob job("j-1");
    spdlog::info("inside");
    spdlog::info("job=j-1 event=started");
    std::thread other([] { spdlog::info("other thread"); });
    other.join();
  }
  spdlog::info("after");
  const std::string log = out_.str();
  EXPECT_NE(log.find(" info before\n"), std::string::npos) << log;
  EXPECT_NE(log.find(" info job=j-1 inside\n"), std::string::npos) << log;
  EXPECT_NE(log.find(" info job=j-1 event=started\n"), std::string::npos) << log;
  EXPECT_EQ(log.find("job=j-1 job=j-1"), std::string::npos) << log;
  EXPECT_NE(log.find(" info other thread\n"), std::string::npos) << log;
  EXPECT_NE(log.find(" info after\n"), std::string::npos) << log;
}

TEST_F(LogContextTest, LinesStartWithAnIsoTimestamp) {
  spdlog::warn("x");
  const std::string line = out_.str();
  ASSERT_GE(line.size(), 24u);
  EXPECT_EQ(line[4], '-');
  EXPECT_EQ(line[10], 'T');
  EXPECT_EQ(line[19], '.');
  EXPECT_NE(line.find(" warning x"), std::string::npos) << line;
}

}  // namespace
}  // namespace symscan::server
