// JobEvents: in-process fan-out of job events (queued, started, stage progress, messages,
// finished) from workers to WatchJob streams. Durable state lives in the JobStore; this only
// carries live updates, so a watcher first reads the job from the store, then follows here.
//
// Thread-safe. Listeners run on the publishing thread and must not block (a WatchJob
// reactor queues the event and returns).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "symscan/v1/symscan.pb.h"

namespace symscan::server {

class JobEvents {
 public:
  using Listener = std::function<void(const v1::JobEvent&)>;
  using Closer = std::function<void()>;
  // Returns a token for Unsubscribe. After Unsubscribe returns, `listener` and `closer` are
  // never called again.
  std::uint64_t Subscribe(const std::string& job_id, Listener listener, Closer closer = {});
  void Unsubscribe(std::uint64_t token);
  void Publish(const std::string& job_id, const v1::JobEvent& event);
  // Calls every subscriber's closer (the server is shutting down: streams end with a hint).
  void CloseAll();
  // The jobs that have at least one subscriber (StoreWatcher follows those that run elsewhere).
  std::vector<std::string> WatchedJobs();

 private:
  struct Entry {
    std::string job_id;
    Listener listener;
    Closer closer;
  };
  std::mutex mu_;  // guards next_, listeners_; held while listeners run (they must not block)
  std::uint64_t next_ = 1;
  std::multimap<std::string, std::uint64_t> by_job_;
  std::map<std::uint64_t, Entry> listeners_;
};

std::int64_t NowMs();

}  // namespace symscan::server
