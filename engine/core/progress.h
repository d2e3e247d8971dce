// Progress: progress reporting and cooperative cancellation for long engine calls,
// modelled on OpenVDB's util::NullInterrupter (start / end / wasInterrupted).
//
// Thread-safe: every method may be called concurrently from worker threads. A stopped call
// returns CANCELLED and leaves its inputs untouched.
#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <string>

namespace symscan {

class Progress {
 public:
  // Receives (stage, percent in [0,100]) whenever the stage or the integer percent changes.
  using Sink = std::function<void(const std::string& stage, int percent)>;

  Progress() = default;
  explicit Progress(Sink sink) : sink_(std::move(sink)) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Begins a named stage (percent resets to 0).
  void start(const std::string& stage);
  // Ends the current stage (reports 100%).
  void end();
  // Reports `percent` of the current stage (ignored if < 0) and returns true once a stop
  // was requested. Cheap enough to call once per work item.
  bool was_interrupted(int percent = -1);
  // Requests a stop; every later was_interrupted() returns true.
  void RequestStop() { stop_.store(true, std::memory_order_relaxed); }
  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }
  std::string stage() const;

 private:
  Sink sink_;
  std::atomic<bool> stop_{false};
  std::atomic<int> last_percent_{-1};
  mutable std::mutex mu_;  // guards stage_ and serialises sink_ calls
  std::string stage_;
};

// A Progress that never reports and is never stopped, for callers that do not care.
Progress& NullProgress();

}  // namespace symscan
