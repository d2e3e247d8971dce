#include "engine/core/threading.h"

#include <algorithm>
#include <thread>

#include <tbb/global_control.h>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace symscan {

struct ThreadLimit::Impl {
  explicit Impl(int n) : control(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(n)) {}
  tbb::global_control control;
};

int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

ThreadLimit::ThreadLimit(int threads) : threads_(threads <= 0 ? HardwareThreads() : threads) {
  impl_ = std::make_unique<Impl>(threads_);
#ifdef _OPENMP
  omp_set_num_threads(threads_);
#endif
}

ThreadLimit::~ThreadLimit() = default;

}  // namespace symscan
