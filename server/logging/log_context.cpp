#include "server/logging/log_context.h"

#include <memory>
#include <string_view>

#include <spdlog/pattern_formatter.h>
#include <spdlog/spdlog.h>

namespace symscan::server {
namespace {

thread_local std::string g_job;

// %J: "job=<id> " for lines logged while a job runs, unless the line already names it.
class JobFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    if (g_job.empty()) return;
    const std::string_view payload(msg.payload.data(), msg.payload.size());
    if (payload.rfind("job=", 0) == 0) return;
    const std::string prefix = "job=" + g_job + " ";
    dest.append(prefix.data(), prefix.data() + prefix.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<JobFlag>(); }
};

}  // namespace

void SetLogJob(const std::string& job_id) { g_job = job_id; }
const std::string& LogJob() { return g_job; }

void InstallLogPattern() {
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<JobFlag>('J').set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %J%v");
  spdlog::set_formatter(std::move(formatter));
}

}  // namespace symscan::server
