// Job context for log lines: every line logged by a thread while it runs a job (including
// the engine's own lines) carries "job=<id>", so a job's story can be grepped out of the log.
#pragma once

#include <string>

namespace symscan::server {

// Sets (or, with "", clears) the job of the calling thread's log lines.
void SetLogJob(const std::string& job_id);
// The calling thread's job ("" = none).
const std::string& LogJob();

// Installs the log pattern "<time> <level> [job=<id> ]<message>" on spdlog's default logger.
void InstallLogPattern();

// RAII: the calling thread logs as `job_id` until the scope ends.
class ScopedLogJob {
 public:
  // Nests: a tiled job running one of its tiles logs as the tile, then as itself again.
  explicit ScopedLogJob(const std::string& job_id) : previous_(LogJob()) { SetLogJob(job_id); }
  ~ScopedLogJob() { SetLogJob(previous_); }
  ScopedLogJob(const ScopedLogJob&) = delete;
  ScopedLogJob& operator=(const ScopedLogJob&) = delete;

 private:
  std::string previous_;
};

}  // namespace symscan::server
