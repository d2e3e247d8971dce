// Thread-count settings. One number caps TBB and OpenMP (used by PCL) together so the two
// never oversubscribe.
//
// - ThreadLimit: a per-call cap. Run() executes a function inside a tbb::task_arena of
//   `threads` slots and sets the calling thread's OpenMP team size, so several calls (the
//   server's concurrent jobs) each get their own cap without affecting one another.
// - GlobalThreadLimit: a process-wide cap for as long as it lives (tbb::global_control plus
//   omp_set_num_threads), for command-line tools and benchmarks.
#pragma once

#include <functional>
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
  // Runs `f` on the calling thread with TBB work confined to this limit's arena.
  // Exceptions from `f` propagate.
  void Run(const std::function<void()>& f);

 private:
  int threads_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class GlobalThreadLimit {
 public:
  explicit GlobalThreadLimit(int threads);  // 0 = all hardware threads
  ~GlobalThreadLimit();
  GlobalThreadLimit(const GlobalThreadLimit&) = delete;
  GlobalThreadLimit& operator=(const GlobalThreadLimit&) = delete;
  int threads() const { return threads_; }

 private:
  int threads_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Hardware concurrency (>= 1).
int HardwareThreads();

}  // namespace symscan
