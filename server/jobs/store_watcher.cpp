#include "server/jobs/store_watcher.h"

#include <chrono>
#include <set>

#include "server/store/job_transitions.h"

namespace symscan::server {

StoreWatcher::StoreWatcher(JobStore& store, JobEvents& events, const JobRunner& runner, int interval_ms)
    : store_(store), events_(events), runner_(runner), interval_ms_(interval_ms) {
  thread_ = std::thread([this] { Loop(); });
}

StoreWatcher::~StoreWatcher() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void StoreWatcher::Loop() {
  std::unique_lock lock(mu_);
  while (!stop_) {
    lock.unlock();
    Poll();
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(interval_ms_), [this] { return stop_; });
  }
}

void StoreWatcher::Poll() {
  std::set<std::string> watched;
  for (std::string& id : events_.WatchedJobs()) watched.insert(std::move(id));
  for (auto it = seen_.begin(); it != seen_.end();) it = watched.count(it->first) ? std::next(it) : seen_.erase(it);
  for (const std::string& id : watched) {
    std::string stage;
    int percent = 0;
    if (runner_.LiveProgress(id, stage, percent)) continue;  // runs here: its events are live already
    auto job = store_.GetJob(id);
    if (!job.ok()) continue;
    Seen& seen = seen_[id];
    const std::int64_t now = NowMs();
    v1::JobEvent e;
    if (job->state() != seen.state) {
      seen.state = job->state();
      if (job->state() == v1::JOB_STATE_QUEUED) {
        e.set_queued(v1::JOB_STATE_QUEUED);
      } else if (job->state() == v1::JOB_STATE_RUNNING) {
        e.set_started(v1::JOB_STATE_RUNNING);
      } else if (IsFinishedState(job->state())) {
        e.mutable_finished()->set_state(job->state());
        if (job->has_error()) *e.mutable_finished()->mutable_error() = job->error();
      }
      e.set_time_ms(now);
      // A finished job's last stage goes out before its end.
      if (IsFinishedState(job->state()) && !job->stage().empty() && (job->stage() != seen.stage || job->percent() > seen.percent)) {
        v1::JobEvent s;
        s.set_time_ms(now);
        s.mutable_stage()->set_stage(job->stage());
        s.mutable_stage()->set_percent(job->percent());
        events_.Publish(id, s);
        seen.stage = job->stage();
        seen.percent = job->percent();
      }
      events_.Publish(id, e);
    }
    if (job->state() == v1::JOB_STATE_RUNNING && !job->stage().empty() &&
        (job->stage() != seen.stage || job->percent() > seen.percent)) {
      seen.stage = job->stage();
      seen.percent = job->percent();
      v1::JobEvent s;
      s.set_time_ms(now);
      s.mutable_stage()->set_stage(job->stage());
      s.mutable_stage()->set_percent(job->percent());
      events_.Publish(id, s);
    }
  }
}

}  // namespace symscan::server
