#include "engine/core/progress.h"

namespace symscan {

void Progress::start(const std::string& stage) {
  std::lock_guard<std::mutex> lock(mu_);
  stage_ = stage;
  last_percent_.store(0, std::memory_order_relaxed);
  if (sink_) sink_(stage_, 0);
}

void Progress::end() {
  std::lock_guard<std::mutex> lock(mu_);
  last_percent_.store(100, std::memory_order_relaxed);
  if (sink_) sink_(stage_, 100);
}

bool Progress::was_interrupted(int percent) {
  if (percent >= 0 && sink_) {
    if (percent > 100) percent = 100;
    int prev = last_percent_.load(std::memory_order_relaxed);
    if (percent > prev && last_percent_.compare_exchange_strong(prev, percent)) {
      std::lock_guard<std::mutex> lock(mu_);
      sink_(stage_, percent);
    }
  }
  return stop_.load(std::memory_order_relaxed);
}

std::string Progress::stage() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stage_;
}

Progress& NullProgress() {
  // Each caller gets a fresh-enough object: the null progress is never stopped because
  // nothing holds a reference that could call RequestStop() meaningfully.
  thread_local Progress progress;
  return progress;
}

}  // namespace symscan
