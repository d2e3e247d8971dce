// StoreWatcher: WatchJob for jobs that run on another replica. With a shared store, the job a
// client watches here may be claimed by any replica; its live events then never reach this
// process's JobEvents. Every `interval_ms` the watcher reads each watched job that does not
// run in this process from the store and publishes what changed (queued, started, stage
// progress, finished) to the local JobEvents, where the WatchJob streams pick it up and drop
// what they have already sent.
//
// Remote progress is as fresh as the store's copy: stage changes within 0.5 s, percents
// within JobRunnerOptions::progress_store_interval_ms, plus one interval.
#pragma once

#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "server/jobs/job_events.h"
#include "server/jobs/job_runner.h"
#include "server/store/job_store.h"

namespace symscan::server {

class StoreWatcher {
 public:
  StoreWatcher(JobStore& store, JobEvents& events, const JobRunner& runner, int interval_ms = 500);
  ~StoreWatcher();  // stops the thread
  // One pass (the thread calls it every interval; tests call it directly).
  void Poll();

 private:
  struct Seen {
    v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
    std::string stage;
    int percent = -1;
  };
  void Loop();

  JobStore& store_;
  JobEvents& events_;
  const JobRunner& runner_;
  const int interval_ms_;
  std::map<std::string, Seen> seen_;  // only touched by Poll (one thread)
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace symscan::server
