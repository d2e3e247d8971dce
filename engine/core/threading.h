// One thread-count setting for the whole process: caps TBB (tbb::global_control) and
// OpenMP (omp_set_num_threads, used by PCL) together so the two never oversubscribe.
#pragma once

#include <memory>

namespace symscan {

class ThreadLimit {
 public:
  // `threads` = 0 means "all hardware threads".
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;
  int threads() const { return threads_; }

 private:
  int threads_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Hardware concurrency (>= 1).
int HardwareThreads();

}  // namespace symscan
