#include "engine/core/threading.h"

#include <algorithm>
#include <thread>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace symscan {

int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

struct ThreadLimit::Impl {
  explicit Impl(int n) : arena(n) {}
  tbb::task_arena arena;
};

ThreadLimit::ThreadLimit(int threads) : threads_(threads <= 0 ? HardwareThreads() : threads) {
  impl_ = std::make_unique<Impl>(threads_);
}

ThreadLimit::~ThreadLimit() = default;

void ThreadLimit::Run(const std::function<void()>& f) {
#ifdef _OPENMP
  // The OpenMP team size is a per-thread setting: restore the caller's afterwards.
  const int previous = omp_get_max_threads();
  omp_set_num_threads(threads_);
  struct Restore {
    int n;
    ~Restore() { omp_set_num_threads(n); }
  } restore{previous};
#endif
  impl_->arena.execute(f);
}

struct GlobalThreadLimit::Impl {
  explicit Impl(int n) : control(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(n)) {}
  tbb::global_control control;
};

GlobalThreadLimit::GlobalThreadLimit(int threads) : threads_(threads <= 0 ? HardwareThreads() : threads) {
  impl_ = std::make_unique<Impl>(threads_);
#ifdef _OPENMP
  omp_set_num_threads(threads_);
#endif
}

GlobalThreadLimit::~GlobalThreadLimit() = default;

}  // namespace symscan
